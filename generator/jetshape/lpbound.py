"""LP bound: the least time on a grid, an independent upper bound on the least time.

For a fixed t_f the rest-to-rest move is linear in the input: with z' = A z + B u
the plant augmented with its frequency sensitivities (certify.augmented_plant)
and u piecewise constant on N equal pieces of [0, t_f],

    z(t_f) = sum_k Phi_k u_k,   Phi_k = exp(A (t_f - t_{k+1})) Gamma,
    Gamma  = integral_0^h exp(A s) ds B           (Van Loan's block exponential)

and the input bounds are box constraints on u_k. Reaching the target at rest
is then a linear program. This module solves

    alpha(t_f) = max alpha  s.t.  sum_k Phi_k u_k = alpha z_target,  u_k in bounds

(HiGHS through scipy.optimize.linprog): the largest multiple of the move the
grid inputs reach in t_f. The start is a rest state and u = 0 is admissible, so
the reachable set grows with t_f and alpha is non-decreasing; the least grid
time is where alpha crosses 1, found by a bracketing root search. Every grid
input is an admissible input, so that time is an upper bound on the true least
time, and it converges to it as N grows.

Nothing here shares code with the switch-time equations the solver solves
(problem.py's edge moments): the LP works on the state-space plant and its
matrix exponentials. The LP's dual at the bound is a costate, whose switching
function shows the switch structure of the least-time input (structure.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from .certify import augmented_plant
from .plant import Plant

DEFAULT_PIECES = 800
ALPHA_TOL = 1e-8  # the bound is a t_f where the LP reaches between 1 and 1 + ALPHA_TOL times the move
TIME_RTOL = 1e-10  # or where the bracket on the grid's least time is this narrow
MAX_LP = 80  # LP solves per bound: the bracket search cannot run away
# HiGHS tolerances: alpha is read to about this accuracy, so t_f to about it over dalpha/dt_f.
# HiGHS's dual simplex with tight tolerances first; its default tolerances and
# its interior-point method when that reports numerical trouble.
TIGHT = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
SOLVERS = (("highs-ds", TIGHT), ("highs-ds", {}), ("highs-ipm", {}))
VERIFY_TOL = 1e-8  # a bound's grid input must reach the move to this (relative to the largest response)


@dataclass(frozen=True)
class GridInput:
    """The LP's optimal input at one t_f: u (pieces, inputs) and the dual costate."""

    tf: float
    alpha: float
    u: np.ndarray  # (pieces, n_inputs), level on each piece
    costate: np.ndarray  # (states,) dual of the terminal constraints, in state units

    @property
    def pieces(self) -> int:
        return int(self.u.shape[0])


@dataclass(frozen=True)
class Bound:
    """The least time on a grid of `pieces` pieces: feasible at `tf`, not at `infeasible_tf`."""

    tf: float
    infeasible_tf: float  # the largest t_f tried that the LP did not show feasible
    pieces: int
    lp_solves: int
    grid_input: GridInput  # the LP solution at tf


class _Plant:
    """The augmented plant and target, fixed while t_f varies."""

    def __init__(self, plant: Plant, modes, orders, bounds):
        self.a, self.b = augmented_plant(plant, modes, orders)
        self.n, self.m = self.b.shape
        self.target = np.zeros(self.n)
        self.target[0] = plant.rigid_target
        self.bounds = list(bounds)

    def responses(self, tf: float, pieces: int) -> np.ndarray:
        """(pieces, states, inputs): Phi_k, the state at t_f per unit level on piece k."""
        h = tf / pieces
        block = np.zeros((self.n + self.m, self.n + self.m))
        block[: self.n, : self.n] = self.a
        block[: self.n, self.n :] = self.b
        e = scipy.linalg.expm(block * h)
        step, gamma = e[: self.n, : self.n], e[: self.n, self.n :]
        phi = np.empty((pieces, self.n, self.m))
        phi[-1] = gamma
        for k in range(pieces - 2, -1, -1):
            phi[k] = step @ phi[k + 1]
        return phi


def _solve_alpha(p: _Plant, tf: float, pieces: int) -> GridInput | None:
    """The LP at one t_f, or None when HiGHS cannot solve it (read as: not shown feasible).

    Far below the least time the reachable set is thin and the LP degenerate;
    HiGHS then reports numerical trouble. Calling such a t_f infeasible can
    only make the bound less tight, never wrong: the bound is a t_f whose LP
    solution verify() accepts.
    """
    phi = p.responses(tf, pieces)
    # Columns input-major: u[0, input 0], u[1, input 0], ..., then input 1.
    a = phi.transpose(1, 2, 0).reshape(p.n, p.m * pieces)
    scale = np.max(np.abs(a), axis=1)
    scale[scale == 0] = 1.0
    a_eq = np.column_stack([a / scale[:, None], -p.target / scale])
    cost = np.zeros(a_eq.shape[1])
    cost[-1] = -1.0
    bounds = [bd for bd in p.bounds for _ in range(pieces)] + [(0.0, None)]
    for method, options in SOLVERS:
        res = scipy.optimize.linprog(cost, A_eq=a_eq, b_eq=np.zeros(p.n), bounds=bounds, method=method, options=options)
        if res.status == 0:
            u = res.x[:-1].reshape(p.m, pieces).T
            return GridInput(tf=tf, alpha=float(res.x[-1]), u=u, costate=np.asarray(res.eqlin.marginals) / scale)
    return None


def verify(p: _Plant, grid: GridInput) -> float:
    """Relative miss of the grid input scaled to reach the move exactly (u / alpha), in state units.

    Checked apart from HiGHS's own tolerances: the input stays in its bounds
    and the exact piecewise-constant response reaches the target.
    """
    if grid.alpha < 1.0 - ALPHA_TOL:
        return np.inf
    u = grid.u / grid.alpha
    for j, (lo, hi) in enumerate(p.bounds):
        if np.any(u[:, j] < lo - 1e-9) or np.any(u[:, j] > hi + 1e-9):
            return np.inf
    z = np.einsum("knm,km->n", p.responses(grid.tf, grid.pieces), np.clip(u, [b[0] for b in p.bounds], [b[1] for b in p.bounds]))
    scale = np.max(np.abs(p.responses(grid.tf, grid.pieces)), axis=(0, 2)) * grid.pieces
    return float(np.max(np.abs(z - p.target) / scale))


class BoundError(RuntimeError):
    """No grid input was shown to reach the move (the LP failed where a solution must exist)."""


def _alpha(grid: GridInput | None) -> float:
    return 0.0 if grid is None else grid.alpha


def least_time(plant: Plant, modes, orders, bounds, bracket, pieces: int = DEFAULT_PIECES) -> Bound:
    """The grid's least time inside `bracket` = (lower, upper guess); the upper end grows until feasible.

    Illinois regula falsi on alpha(t_f) - 1 - ALPHA_TOL / 2: alpha is monotone
    and smooth between the LP's vertex changes, so the bracket closes in a few
    LP solves, never leaves the bracket, and stops on a feasible t_f whose
    alpha is within ALPHA_TOL of 1.
    """
    p = _Plant(plant, modes, orders, bounds)
    aim = 1.0 + 0.5 * ALPHA_TOL
    lo, hi = float(bracket[0]), float(bracket[1])
    f_lo = -aim  # alpha(lower) = 0: nothing moves the rigid body faster than its bang-bang
    best = _solve_alpha(p, hi, pieces)
    solves = 1
    while _alpha(best) < 1.0:
        if solves >= MAX_LP:
            raise BoundError(f"the grid LP reaches only {_alpha(best):.3g} of the move in {hi:.6g} s")
        lo, f_lo = hi, _alpha(best) - aim
        hi *= 1.5
        best = _solve_alpha(p, hi, pieces)
        solves += 1
    f_hi = best.alpha - aim
    side = 0
    while best.alpha - 1.0 > ALPHA_TOL and hi - lo > TIME_RTOL * hi and solves < MAX_LP:
        mid = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        if not lo < mid < hi:
            mid = 0.5 * (lo + hi)
        trial = _solve_alpha(p, mid, pieces)
        solves += 1
        f = _alpha(trial) - aim
        if _alpha(trial) >= 1.0:
            hi, f_hi, best = mid, f, trial
            if side == 1:
                f_lo /= 2
            side = 1
        else:
            lo, f_lo = mid, f
            if side == -1:
                f_hi /= 2
            side = -1
    miss = verify(p, best)
    if not miss <= VERIFY_TOL:
        raise BoundError(f"the grid input at {hi:.6g} s misses the move by {miss:.2g} when simulated")
    return Bound(tf=hi, infeasible_tf=lo, pieces=pieces, lp_solves=solves, grid_input=best)


def switching_function(plant: Plant, modes, orders, grid: GridInput, t: np.ndarray) -> np.ndarray:
    """(len(t), inputs): costate^T exp(A (t_f - t)) B, the LP's reduced cost of a level at time t.

    The LP puts each piece's level at the bound this function favours; its
    zeros are the switch times of the grid's least-time input.
    """
    a, b = augmented_plant(plant, modes, orders)
    t = np.asarray(t, dtype=float)
    out = np.empty((t.size, b.shape[1]))
    # exp(A^T s) costate for s = t_f - t, stepped on the (uniform) sample spacing.
    s = grid.tf - t
    order = np.argsort(s)
    ds = np.diff(s[order], prepend=0.0)
    lam = grid.costate.copy()
    cache: dict[float, np.ndarray] = {}
    for idx, d in zip(order, ds):
        if d > 0:
            key = round(float(d), 15)
            if key not in cache:
                cache[key] = scipy.linalg.expm(a.T * d)
            lam = cache[key] @ lam
        out[idx] = b.T @ lam
    return out
