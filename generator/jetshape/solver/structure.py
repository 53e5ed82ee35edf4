"""Structure search: the switch structure of the least-time input, read off the LP bound.

The paper's switch count is optimal for its plant, not for every plant. The
grid LP of lpbound.py knows no structure: its dual costate gives a switching
function whose zeros are the switches of the grid's least-time input. Those
zeros, with the levels between them, are a Structure (problem.py) and a first
guess of its edge times; the exact times are the root of the structure's KKT
system, found here by least-squares Newton (the system is rank-deficient
where the plant's symmetry makes some equations repeat others). A pulse
shorter than an LP piece can be missing from that structure; the switching
function of the failed certificate shows it (from_costate).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import lpbound
from .certify import augmented_plant, switching_rows
from ..model.plant import Plant
from ..model.problem import Structure

SAMPLES_PER_PIECE = 8  # switching-function samples per LP piece when looking for its zeros
MERGE_RTOL = 1e-6  # zeros of two inputs closer than this * t_f are one edge (GAP_RTOL: no valid root has closer edges)
KKT_ITERATIONS = 60
LINE_SEARCH = 30
CONSTRAINT_TOL = 1e-12  # max |g| of a refined root; each equation's terms are O(1) (problem.Structure)
# max |grad t_f + J^T mu| of a refined root, relative to the largest |J^T| |mu|: stationarity
# only steers toward the optimum; the certificate is what proves it one.
STATIONARITY_RTOL = 1e-7
COLLAPSE_RTOL = 1e-3  # an interval that refining shrank below this * t_f is a pulse the structure should not have
GAP_RTOL = 1e-6  # edges closer than this * t_f are not a valid root (as solve.GAP_RTOL)


@dataclass(frozen=True)
class Candidate:
    """A structure and its refined edge times (x), or the reason it failed."""

    problem: Structure
    x: np.ndarray | None
    reason: str = ""
    last: np.ndarray | None = None  # the last iterate of a refinement that failed


def switching_samples(plant: Plant, modes, orders, grid: lpbound.GridInput, count: int) -> tuple[np.ndarray, np.ndarray]:
    """(t, sigma): the LP's switching function B^T exp(A^T (t_f - t)) costate at count + 1 even samples.

    Evaluated as (exp(A s) B)^T costate at s = t_f - t by certify.switching_rows, so the
    structure read off it does not hang on the rounding of a long recurrence.
    """
    a, b = augmented_plant(plant, modes, orders)
    t = np.linspace(0.0, grid.tf, count + 1)
    return t, switching_rows(-a, b, grid.tf, -grid.tf / count, count + 1) @ grid.costate


def _orient(grid: lpbound.GridInput, t, sigma, bounds) -> np.ndarray:
    """+1 or -1 per input: the sign of sigma where the LP put the level at its upper bound.

    Read from the LP's own primal solution, so no sign convention of the
    solver's duals is assumed.
    """
    centers = (np.arange(grid.pieces) + 0.5) * grid.tf / grid.pieces
    signs = np.empty(len(bounds))
    for j, (lo, hi) in enumerate(bounds):
        s = np.interp(centers, t, sigma[:, j])
        up = grid.u[:, j] - 0.5 * (lo + hi)
        signs[j] = 1.0 if float(np.sum(np.sign(s) * np.sign(up))) >= 0 else -1.0
    return signs


def _zeros(t, s) -> list[float]:
    """Sign changes of s (sampled at t), each located by linear interpolation."""
    idx = np.flatnonzero(np.sign(s[1:]) * np.sign(s[:-1]) < 0)
    return [float(t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])) for i in idx]


def from_bound(plant: Plant, modes, orders, bounds, grid: lpbound.GridInput) -> tuple[Structure, np.ndarray]:
    """The structure the LP's switching function shows, and its edge times as a first guess."""
    t, sigma = switching_samples(plant, modes, orders, grid, SAMPLES_PER_PIECE * grid.pieces)
    return _structure_of(plant, modes, orders, bounds, t, sigma * _orient(grid, t, sigma, bounds))


def from_costate(plant: Plant, modes, orders, bounds, tf: float, costate: np.ndarray,
                 count: int) -> tuple[Structure, np.ndarray]:
    """The structure a certificate's switching function (certify.py's lambda_0) asks for.

    A failed certificate's sigma has the wrong sign where the schedule lacks a
    pulse; the bang-bang law read off that sigma has the pulse.
    """
    a, b = augmented_plant(plant, modes, orders)
    t = np.linspace(0.0, tf, count + 1)
    sigma = switching_rows(a, b, 0.0, tf / count, count + 1) @ costate
    return _structure_of(plant, modes, orders, bounds, t, -sigma)  # the level is at its upper bound where sigma < 0


def _structure_of(plant: Plant, modes, orders, bounds, t, oriented) -> tuple[Structure, np.ndarray]:
    """Edges at the zeros of `oriented` (sampled at t), each input at its upper bound where it is > 0."""
    tf = float(t[-1])
    zeros = sorted(z for j in range(len(bounds)) for z in _zeros(t[1:-1], oriented[1:-1, j]))
    edges = [0.0]
    for z in zeros:
        if z - edges[-1] > MERGE_RTOL * tf:
            edges.append(z)
    edges.append(tf)
    mids = 0.5 * (np.array(edges[:-1]) + np.array(edges[1:]))
    levels = []
    for m in mids:
        s = [np.interp(m, t, oriented[:, j]) for j in range(len(bounds))]
        levels.append(tuple(float(hi if sj > 0 else lo) for sj, (lo, hi) in zip(s, bounds)))
    levels.append(tuple(0.0 for _ in bounds))
    # Drop edges that change nothing (a zero of sigma where the level stays at a bound).
    keep = [0] + [e for e in range(1, len(levels)) if levels[e] != levels[e - 1]]
    times = np.array([edges[e] for e in keep])
    problem = Structure(plant=plant, orders=tuple(orders), modes=tuple(modes), levels=tuple(levels[e] for e in keep))
    return problem, times[1:]


def _gauss_newton(residual, jacobian, z, keep_ordered, n_x, iterations):
    """Least-squares Newton on residual(z) = 0 with a 2-norm backtracking line search.

    Every least-squares step is a descent direction of |F|^2, so the search
    always makes progress where the Jacobian is right; steps that would put
    the edge times (z[:n_x]) out of order are shortened too.
    """
    f = residual(z)
    norm = float(np.linalg.norm(f))
    for _ in range(iterations):
        step = np.linalg.lstsq(jacobian(z), -f, rcond=1e-14)[0]
        alpha = 1.0
        for _ in range(LINE_SEARCH):
            trial = z + alpha * step
            if keep_ordered(trial[:n_x]):
                ft = residual(trial)
                nt = float(np.linalg.norm(ft))
                if nt < norm:
                    break
            alpha /= 2
        else:
            return z, f
        z, f, norm = trial, ft, nt
    return z, f


def refine(problem: Structure, x0: np.ndarray, p: np.ndarray | None = None) -> Candidate:
    """The least-t_f root of the structure's equations near x0 (edge times t_1 .. t_f).

    Three least-squares Newton phases: the equations alone (the minimum-norm
    step toward them); the KKT system of "min t_f subject to them", which
    fixes the freedom a structure with more edges than equations has; and the
    equations alone once more, from the KKT point, because near-dependent
    equations (close frequencies with robustness) leave the KKT matrix too ill
    conditioned to meet them to rounding, while the minimum-norm polish moves
    t_f only by the order of the residual it removes. Rows are scaled to unit
    gradient at x0, the multipliers with them; least squares copes with the
    equations a symmetric structure repeats.
    """
    p = problem.params() if p is None else p
    g_fun, jg_fun, kkt, kkt_jac = problem.functions
    n = problem.n_unknowns
    x0 = np.asarray(x0, dtype=float)
    if n < 1 or not _ordered(x0):
        return Candidate(problem, None, "edge times out of order")
    w = 1.0 / np.maximum(np.linalg.norm(np.array(jg_fun(x0, p)), axis=1), 1e-300)

    def feasible(x):
        return _gauss_newton(lambda x: w * np.array(g_fun(x, p)).ravel(),
                             lambda x: w[:, None] * np.array(jg_fun(x, p)), x, _ordered, n, KKT_ITERATIONS)[0]

    x = feasible(x0)
    d = np.concatenate([np.ones(n), w])  # z = (x, mu / w): F and dF/dz scaled on both sides by d
    z, _ = _gauss_newton(
        lambda z: d * np.array(kkt(np.concatenate([z[:n], w * z[n:]]), p)).ravel(),
        lambda z: d[:, None] * np.array(kkt_jac(np.concatenate([z[:n], w * z[n:]]), p)) * d[None, :],
        np.concatenate([x, _multipliers(jg_fun, x, p, w)]), _ordered, n, KKT_ITERATIONS,
    )
    x = feasible(z[:n])
    mu = w * _multipliers(jg_fun, x, p, w)
    f = np.array(kkt(np.concatenate([x, mu]), p)).ravel()
    size = np.abs(np.array(jg_fun(x, p))).T @ np.abs(mu)  # |J^T| |mu|
    if not _converged(f, n, float(np.max(size, initial=1.0))):
        return Candidate(problem, None, f"KKT Newton stalled (constraints {np.max(np.abs(f[n:])):.1e}, "
                                        f"stationarity {np.max(np.abs(f[:n])):.1e})", last=x)
    if np.min(np.diff(np.concatenate([[0.0], x]))) <= GAP_RTOL * x[-1]:
        return Candidate(problem, None, "two edges merged", last=x)
    return Candidate(problem, x)


def _multipliers(jg_fun, x, p, w) -> np.ndarray:
    """Least-squares multipliers (of the rows scaled by w) that make grad t_f + J^T mu smallest."""
    grad = np.zeros(x.size)
    grad[-1] = 1.0
    return np.linalg.lstsq((w[:, None] * np.array(jg_fun(x, p))).T, -grad, rcond=None)[0]


def without_shortest(problem: Structure, x: np.ndarray) -> tuple[Structure, np.ndarray] | None:
    """The structure less its shortest interval: a pulse the LP's switching function only grazed.

    Removing interval [t_e, t_e+1) joins its neighbours; when they hold the same
    level both edges go, else the interval's level is dropped and one edge goes.
    """
    times = np.concatenate([[0.0], x])
    levels = list(problem.levels)
    if len(levels) <= 2:
        return None
    e = int(np.argmin(np.diff(times)))
    if e == 0:  # the first interval: the next level starts at 0
        del levels[0]
        keep = np.delete(times, 1)
    elif e + 1 < len(levels) - 1 and levels[e - 1] == levels[e + 1]:
        del levels[e : e + 2]
        keep = np.delete(times, [e, e + 1])
    else:
        del levels[e]
        keep = np.delete(times, e if e + 1 < len(times) - 1 else e + 1)
    if len(levels) < 2 or any(a == b for a, b in zip(levels, levels[1:])):
        return None
    reduced = Structure(plant=problem.plant, orders=problem.orders, modes=problem.modes, levels=tuple(levels))
    return reduced, keep[1:]


def search(plant: Plant, modes, orders, bounds, bound: lpbound.Bound) -> Candidate:
    """Refine the structure the bound shows; while refining collapses an interval, drop it and retry."""
    return refine_dropping(*from_bound(plant, modes, orders, bounds, bound.grid_input))


def refine_dropping(problem: Structure, x0: np.ndarray) -> Candidate:
    """refine(); while refining collapses an interval, drop it and refine again."""
    tried = refine(problem, x0)
    while tried.x is None and tried.last is not None and _collapsed(tried.last):
        smaller = without_shortest(problem, tried.last)
        if smaller is None:
            break
        problem, x0 = smaller
        tried = refine(problem, x0)
    return tried


def _collapsed(x: np.ndarray) -> bool:
    return bool(np.min(np.diff(np.concatenate([[0.0], x]))) < COLLAPSE_RTOL * x[-1])


def _ordered(x) -> bool:
    return bool(np.all(np.isfinite(x)) and x[0] > 0 and np.all(np.diff(x) > 0))


def _converged(f, n, size: float = 1.0) -> bool:
    return bool(np.max(np.abs(f[n:])) <= CONSTRAINT_TOL and np.max(np.abs(f[:n])) <= STATIONARITY_RTOL * max(size, 1.0))
