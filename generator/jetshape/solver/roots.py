"""The multi-start: every distinct valid root of a Problem, found globally.

A single local solve lands on whichever root is nearest its start, and the
constraint systems have many roots (docs/design.md). The search is bracketed:

  lower bound  the rigid-body bang-bang time 2 sqrt(target / phi_0): no input
               moves the rigid body faster;
  upper bound  the rigid bang-bang convolved with r_i + 1 zero-vibration
               shapers per mode, t_rigid + sum (r_i + 1) pi / w_d,i (w_d the
               damped frequency): an admissible input meeting every
               constraint, so the optimum is no slower.

Seeds are drawn deterministically (numpy's PCG64 from the spec's seed) inside
that bracket and refined locally in chunks; find_roots() can end the search
early (attempts.paper_roots ends it at the first certified least root). Case 1
is square: damped Newton on a chunk of seeds at once (on a damped plant the
paper's switch count as a Structure, square too, seeded with symmetric
switches). Case 2 minimises t_f: IPOPT from each seed, then the
active constraint set is polished with Newton.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..model.plant import Plant
from ..model.problem import Case1, Case2, Structure, constrained_modes

NEWTON_ITERATIONS = 80
# Max-norm of the dimensionless residual that counts as a root. The sums of
# 2(n+r)+1 terms weighted by (w s)^m reach a rounding floor near 1e-13 to
# 1e-12 for 13+ unknowns, so a tighter bound throws true roots away; shipping
# still needs <= 1e-10 (SHIP_RESIDUAL).
ROOT_TOL = 1e-11
GAP_RTOL = 1e-6  # switch times closer than this fraction of t_f are merged: not valid
DISTINCT_RTOL = 1e-7


@dataclass
class Roots:
    """Every distinct valid root found, sorted by t_f."""

    x: list[np.ndarray]
    tf: list[float]
    seeds: int
    converged: int  # seeds that converged to any root, valid or not
    notes: list[str] = field(default_factory=list)


def rigid_time(plant: Plant, input_index: int = 0) -> float:
    return 2.0 * float(np.sqrt(abs(plant.rigid_target / plant.rigid_gain[input_index])))


def time_bracket(plant: Plant, orders, modes) -> tuple[float, float]:
    """(rigid bang-bang time, zero-vibration-shaped upper bound); see module docstring."""
    gains = np.abs(plant.rigid_gain)
    lower = 2.0 * float(np.sqrt(abs(plant.rigid_target) / np.sum(gains)))
    wd = plant.omega * np.sqrt(1.0 - plant.zeta * plant.zeta)
    upper = rigid_time(plant, int(np.argmax(gains))) + sum((orders[i] + 1) * np.pi / wd[i] for i in modes)
    return lower, upper


def _distinct(xs, tfs):
    order = np.argsort(tfs, kind="stable")
    kept_x, kept_tf = [], []
    for k in order:
        x = xs[k]
        if all(np.max(np.abs(x - y)) > DISTINCT_RTOL * max(1.0, tfs[k]) for y in kept_x):
            kept_x.append(x)
            kept_tf.append(float(tfs[k]))
    return kept_x, kept_tf


# ---------------------------------------------------------------- case 1


def case1_seeds(n: int, count: int, bracket, rng) -> np.ndarray:
    """Half the seeds near evenly spaced switches, half anywhere.

    Robust time-optimal switches are spread fairly evenly over the move, and
    Newton's basins around them shrink fast with the number of unknowns: with
    13 to 16 unknowns, sorted uniform draws reached the least root from about
    1 seed in 100, jittered even spacing from about 1 in 10 (chain plants of
    bench/offline.py). The uniform half keeps the search open to other roots.
    """
    lo, hi = bracket
    half = rng.uniform(lo, hi, count) / 2
    even = count // 2
    jitter = rng.uniform(0.1, 0.6, (even, 1)) / n
    spaced = np.arange(1, n) / n + rng.uniform(-1.0, 1.0, (even, n - 1)) * jitter
    anywhere = rng.uniform(0.0, 1.0, (count - even, n - 1))
    inner = np.sort(np.clip(np.vstack([spaced, anywhere]), 1e-3, 1 - 1e-3), axis=1) * half[:, None]
    return np.column_stack([inner, half]).T  # (n, count)


def newton_batch(residual, jacobian, x0: np.ndarray, p: np.ndarray, iterations: int = NEWTON_ITERATIONS):
    """Damped Newton on every column of x0 at once; returns (x, max-norm residual).

    A column stops when its residual is below ROOT_TOL / 100 or when a full
    backtracking fails to lower it: from the same point the next step would
    fail the same way. A singular Jacobian reports inf.
    """
    count = x0.shape[1]
    fmap = residual.map(count)
    jmap = jacobian.map(count)
    n = x0.shape[0]
    x = x0.copy()
    pp = np.repeat(p[:, None], count, axis=1)
    f = np.array(fmap(x, pp))
    norm = np.max(np.abs(f), axis=0)
    running = np.isfinite(norm)
    for _ in range(iterations):
        running &= norm > ROOT_TOL * 1e-2
        if not np.any(running):
            break
        jac = np.array(jmap(x, pp)).reshape(n, count, n).transpose(1, 0, 2)
        step = np.zeros_like(x)
        cols = np.flatnonzero(running)
        try:
            step[:, cols] = np.linalg.solve(jac[cols], -f[:, cols].T[..., None])[..., 0].T
        except np.linalg.LinAlgError:  # one singular column spoils the batch: solve them one by one
            for k in cols:
                try:
                    step[:, k] = np.linalg.solve(jac[k], -f[:, k])
                except np.linalg.LinAlgError:
                    running[k] = False
                    norm[k] = np.inf
        # Backtracking: halve the step until the residual decreases (up to 2^-10).
        alpha = np.ones(count)
        for _ in range(11):
            trial = x + alpha * step
            ft = np.array(fmap(trial, pp))
            nt = np.max(np.abs(ft), axis=0)
            better = (nt < norm) | ~running
            if np.all(better):
                break
            alpha = np.where(better, alpha, alpha / 2)
        accept = running & (nt < norm)
        x[:, accept] = trial[:, accept]
        f[:, accept] = ft[:, accept]
        norm[accept] = nt[accept]
        running &= accept
    return x, norm


def case1_valid(tau: np.ndarray) -> bool:
    tf = 2 * tau[-1]
    gaps = np.diff(np.concatenate([[0.0], tau]))
    return bool(np.all(np.isfinite(tau)) and np.all(gaps > GAP_RTOL * tf))


def _newton_roots(functions, valid, tf_of, x0: np.ndarray, p: np.ndarray):
    """Newton on the square system (residual, Jacobian) from each column of x0: (valid roots, their t_f, converged)."""
    x, norm = newton_batch(*functions, x0, p)
    ok = norm <= ROOT_TOL
    keep = [k for k in np.flatnonzero(ok) if valid(x[:, k])]
    return [x[:, k] for k in keep], [tf_of(x[:, k]) for k in keep], int(np.sum(ok))


def paper_structure(case1: Case1) -> Structure:
    """The paper's case-1 switch count with every switch free: a damped optimum is not symmetric."""
    levels = np.cumsum(case1.pattern())
    levels[-1] = 0.0
    return Structure(plant=case1.plant, orders=case1.orders, modes=case1.modes,
                     levels=tuple((float(v),) for v in levels))


def structure_valid(x: np.ndarray) -> bool:
    gaps = np.diff(np.concatenate([[0.0], x]))
    return bool(np.all(np.isfinite(x)) and np.all(gaps > GAP_RTOL * x[-1]))


def _paper_structure_seeds(problem: Structure, count: int, bracket, rng) -> np.ndarray:
    """Symmetric (undamped-like) seeds of the paper's switch count, every switch written out."""
    case1 = Case1(plant=problem.plant, orders=problem.orders, modes=problem.modes)
    tau = case1_seeds(case1.n_unknowns, count, bracket, rng)
    return np.array([case1.switch_times(tau[:, k])[1:] for k in range(count)], dtype=float).T


# ---------------------------------------------------------------- case 2


def case2_seeds(problem: Case2, count: int, bracket, rng) -> np.ndarray:
    lo, hi = bracket
    seeds = []
    for _ in range(count):
        tf = rng.uniform(lo, hi)
        row = []
        for _jet in (0, 1):
            cuts = np.sort(rng.uniform(0.0, tf, 2 * problem.pulses))
            for k in range(problem.pulses):
                row += [cuts[2 * k], cuts[2 * k + 1] - cuts[2 * k]]
        seeds.append(row + [tf])
    return np.array(seeds).T


def case2_nlp(problem: Case2):
    x = ca.SX.sym("x", problem.n_unknowns)
    p = ca.SX.sym("p", problem.n_params)
    g_eq = problem.constraint_expr(x, p)
    g_in = problem.ordering_expr(x)
    nlp = {"x": x, "p": p, "f": x[-1], "g": ca.vertcat(g_eq, g_in)}
    opts = {
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.tol": 1e-12,
        "ipopt.constr_viol_tol": 1e-13,
        "ipopt.max_iter": 300,
        "ipopt.sb": "yes",
    }
    solver = ca.nlpsol("case2", "ipopt", nlp, opts)
    n_eq = g_eq.numel()
    bounds = {
        "lbg": np.zeros(n_eq + g_in.numel()),
        "ubg": np.concatenate([np.zeros(n_eq), np.full(g_in.numel(), np.inf)]),
        "lbx": np.zeros(problem.n_unknowns),
        "ubx": np.full(problem.n_unknowns, np.inf),
    }
    # The constraints are invariant under a time shift once the rigid velocity
    # vanishes; pinning the lead jet's first pulse to t = 0 removes that freedom.
    bounds["ubx"][problem.lead_start_index()] = 0.0
    return solver, bounds


KKT_TOL = 1e-7


def is_local_minimum(problem: Case2, x: np.ndarray, p: np.ndarray) -> bool:
    """First-order (KKT) check of a case-2 point, independent of IPOPT's own verdict.

    The equalities are rank-deficient at symmetric solutions (one of the
    vibration equations follows from the others), which can make IPOPT stop on
    a feasible but non-stationary point. Least squares tolerates the rank
    deficiency: grad t_f must be a combination of the equality gradients and
    of active ordering gradients with non-negative weights.
    """
    _, _, jac_eq, jac_in = problem.functions
    ordering = np.array(problem.functions[1](x, p)).ravel()
    active = ordering <= 1e-9 * x[-1]
    rows = [np.array(jac_eq(x, p)), np.eye(problem.n_unknowns)[[problem.lead_start_index()]]]
    n_free = sum(r.shape[0] for r in rows)
    a = np.vstack(rows + [np.array(jac_in(x, p))[active]])
    grad = np.zeros(problem.n_unknowns)
    grad[-1] = 1.0
    mu, *_ = np.linalg.lstsq(a.T, grad, rcond=1e-10)
    stationary = np.linalg.norm(a.T @ mu - grad) <= KKT_TOL
    return bool(stationary and np.all(mu[n_free:] >= -KKT_TOL))


def polish_case2(problem: Case2, x: np.ndarray, p: np.ndarray, iterations: int = 8) -> np.ndarray:
    """Minimum-norm Gauss-Newton on the equalities and active bounds.

    IPOPT stops at ~1e-11 on the rank-deficient symmetric problems; these
    steps bring the residual to rounding level while moving x as little as
    possible (so t_f changes by the order of the residual removed).
    """
    g_fun, h_fun, jg_fun, jh_fun = problem.functions
    active = np.array(h_fun(x, p)).ravel() <= 1e-9 * x[-1]
    lead = np.eye(problem.n_unknowns)[[problem.lead_start_index()]]
    for _ in range(iterations):
        g = np.concatenate([np.array(g_fun(x, p)).ravel(), lead @ x, np.array(h_fun(x, p)).ravel()[active]])
        if np.max(np.abs(g)) < 1e-15:
            break
        jac = np.vstack([np.array(jg_fun(x, p)), lead, np.array(jh_fun(x, p))[active]])
        x = x - np.linalg.lstsq(jac, g, rcond=1e-12)[0]
    x[problem.lead_start_index()] = 0.0  # exactly, not 1e-30
    return x


def _case2_roots(problem: Case2, nlp, x0: np.ndarray, p: np.ndarray):
    solver, bounds = nlp
    constraints, ordering, _, _ = problem.functions
    xs, tfs = [], []
    converged = 0
    for k in range(x0.shape[1]):
        sol = solver(x0=x0[:, k], p=p, **bounds)
        if not solver.stats()["success"]:
            continue
        x = np.array(sol["x"]).ravel()
        if np.max(np.abs(np.array(constraints(x, p)))) > 1e-9:
            continue
        converged += 1
        x = polish_case2(problem, x, p)
        if not is_local_minimum(problem, x, p):
            continue
        if np.min(np.array(ordering(x, p)).ravel()[problem.inner_slice()]) > GAP_RTOL * x[-1]:
            xs.append(x)
            tfs.append(x[-1])
    return xs, tfs, converged


def make_problem(plant: Plant, actuator: str, orders, pulses: int | None):
    modes, _ = constrained_modes(plant, orders)
    if actuator == "two-sided":
        case1 = Case1(plant=plant, orders=tuple(orders), modes=modes)
        return paper_structure(case1) if np.any(plant.zeta[list(modes)] != 0) else case1
    pulses = pulses or 1 + sum(orders[i] for i in modes)
    return Case2(plant=plant, orders=tuple(orders), modes=modes, pulses=pulses)


# Seeds are refined in chunks: Newton runs a chunk's columns at once, IPOPT
# one seed at a time. After each chunk that lowers the least root, the caller
# may end the search (solve() does once that root is certified).
CHUNK = {Case1: 16, Structure: 16, Case2: 1}


def _search(problem):
    """(draw(count, bracket, rng) -> seed columns, refine(columns, p) -> (xs, t_fs, converged))."""
    if isinstance(problem, Case1):
        return ((lambda *a: case1_seeds(problem.n_unknowns, *a)),
                (lambda x0, p: _newton_roots(problem.functions, case1_valid, lambda x: 2 * x[-1], x0, p)))
    if isinstance(problem, Structure):
        return ((lambda *a: _paper_structure_seeds(problem, *a)),
                (lambda x0, p: _newton_roots(problem.functions[:2], structure_valid, lambda x: x[-1], x0, p)))
    nlp = case2_nlp(problem)
    return (lambda *a: case2_seeds(problem, *a)), (lambda x0, p: _case2_roots(problem, nlp, x0, p))


def find_roots(problem, seeds: int, seed: int, enough=None, p: np.ndarray | None = None) -> Roots:
    """Multi-start over `seeds` deterministic seeds; every distinct valid root, sorted by t_f.

    enough(x), when given, is asked about the least root after each chunk that
    lowered it; True ends the search there (Roots.seeds says how many ran).
    The seeds are drawn all at once, so a seed is the same whether or not the
    search stops early, and refining a chunk does not depend on the others.
    """
    rng = np.random.default_rng(seed)
    p = problem.params() if p is None else p
    draw, refine = _search(problem)
    x0 = draw(seeds, time_bracket(problem.plant, problem.orders, problem.modes), rng)
    chunk = CHUNK[type(problem)]
    xs, tfs, converged, tried = [], [], 0, 0
    for start in range(0, seeds, chunk):
        before = min(tfs, default=np.inf)
        found_x, found_tf, ok = refine(x0[:, start:start + chunk], p)
        xs += found_x
        tfs += found_tf
        converged += ok
        tried = min(seeds, start + chunk)
        if enough is not None and min(tfs, default=np.inf) < before and enough(xs[int(np.argmin(tfs))]):
            break
    xs, tfs = _distinct(xs, tfs)
    return Roots(x=xs, tf=tfs, seeds=tried, converged=converged)


def bounds_of(actuator: str) -> list[tuple[float, float]]:
    return [(-1.0, 1.0)] if actuator == "two-sided" else [(0.0, 1.0), (-1.0, 0.0)]


