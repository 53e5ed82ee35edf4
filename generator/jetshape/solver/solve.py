"""Solve: find the least-t_f valid root of a Problem, globally.

A single local solve lands on whichever root is nearest its start, and the
constraint systems have many roots (docs/design.md). The search is bracketed:

  lower bound  the rigid-body bang-bang time 2 sqrt(target / phi_0): no input
               moves the rigid body faster;
  upper bound  the rigid bang-bang convolved with r_i + 1 zero-vibration
               shapers per mode, t_rigid + sum (r_i + 1) pi / w_d,i (w_d the
               damped frequency): an admissible input meeting every
               constraint, so the optimum is no slower.

Seeds are drawn deterministically (numpy's PCG64 from the spec's seed) inside
that bracket and refined locally in chunks; solve() ends the search at the
first certified least root (the certificate proves it optimal over every
input), unless solver.all_seeds asks for every distinct valid root. Case 1
is square: damped Newton on a chunk of seeds at once (on a damped plant the
paper's switch count as a Structure, square too, seeded with symmetric
switches). Case 2 minimises t_f: IPOPT from each seed, then the
active constraint set is polished with Newton.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import certify, insensitive, lpbound, shapers, structure
from ..model import response
from ..util.errors import NoSolution
from ..model.plant import Plant
from ..model.problem import Case1, Case2, Structure, constrained_modes
from .solution import BAND_LIMIT, BoundCheck, Checks, InsensitivityInfo, PlantInfo, Solution, StructureInfo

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


def _case1_seeds(n: int, count: int, bracket, rng) -> np.ndarray:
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


def _case1_valid(tau: np.ndarray) -> bool:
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


def _structure_valid(x: np.ndarray) -> bool:
    gaps = np.diff(np.concatenate([[0.0], x]))
    return bool(np.all(np.isfinite(x)) and np.all(gaps > GAP_RTOL * x[-1]))


def _paper_structure_seeds(problem: Structure, count: int, bracket, rng) -> np.ndarray:
    """Symmetric (undamped-like) seeds of the paper's switch count, every switch written out."""
    case1 = Case1(plant=problem.plant, orders=problem.orders, modes=problem.modes)
    tau = _case1_seeds(case1.n_unknowns, count, bracket, rng)
    return np.array([case1.switch_times(tau[:, k])[1:] for k in range(count)], dtype=float).T


# ---------------------------------------------------------------- case 2


def _case2_seeds(problem: Case2, count: int, bracket, rng) -> np.ndarray:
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


def _case2_nlp(problem: Case2):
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
        return ((lambda *a: _case1_seeds(problem.n_unknowns, *a)),
                (lambda x0, p: _newton_roots(problem.functions, _case1_valid, lambda x: 2 * x[-1], x0, p)))
    if isinstance(problem, Structure):
        return ((lambda *a: _paper_structure_seeds(problem, *a)),
                (lambda x0, p: _newton_roots(problem.functions[:2], _structure_valid, lambda x: x[-1], x0, p)))
    nlp = _case2_nlp(problem)
    return (lambda *a: _case2_seeds(problem, *a)), (lambda x0, p: _case2_roots(problem, nlp, x0, p))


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


# ---------------------------------------------------------------- the pipeline stage


# The LP bound (lpbound.py): grid pieces at least this many per period of the
# fastest constrained mode, at most MAX_PIECES; a structure that fails to
# certify is looked for again on a grid REFINEMENTS times 4x finer at most.
PIECES_PER_PERIOD = 32
MAX_PIECES = 16000
REFINEMENTS = 2
# A structure whose certificate fails is grown from that certificate's switching
# function (the pulses it asks for) at most GROW_STEPS times per grid, sampled
# GROW_SAMPLES_PER_PERIOD times per period of the fastest constrained mode.
GROW_STEPS = 3
GROW_SAMPLES_PER_PERIOD = 512
MIN_GROW_SAMPLES = 20000
# A t_f within this fraction above the bound is within it: the LP reads alpha to
# 1e-8 (lpbound.ALPHA_TOL), which moves the grid's least time by less.
BOUND_RTOL = 1e-7

SHIP_RESIDUAL = 1e-10  # constraint residual a shipped root may have
SHIP_REST = 1e-9  # exact-simulation error at t_f a shipped root may have


def bounds_of(actuator: str) -> list[tuple[float, float]]:
    return [(-1.0, 1.0)] if actuator == "two-sided" else [(0.0, 1.0), (-1.0, 0.0)]


def check_root(problem, x: np.ndarray) -> Checks:
    """Checks of a root along paths independent of the solver's equations where possible."""
    plant = problem.plant
    p = problem.params()
    residual = problem.functions[0](x, p)
    times, levels = problem.edges(x)
    pos_err, vel = response.rigid_error(plant, times, levels)
    vibration = response.residual_vibration(plant, times, levels)
    deviation = certify.endpoint_deviation(plant, problem.modes, problem.orders, times, levels)
    return Checks(
        constraint_residual=float(np.max(np.abs(np.array(residual)))),
        position_error=float(pos_err / plant.rigid_target),
        final_velocity=float(vel * times[-1] / plant.rigid_target),
        vibration=tuple(float(v) for v in vibration),
        sensitivity_rest=float(np.max(deviation[2:], initial=0.0)),
    )


def _shippable(checks: Checks) -> str | None:
    if checks.constraint_residual > SHIP_RESIDUAL:
        return f"constraint residual {checks.constraint_residual:.2e} > {SHIP_RESIDUAL:g}"
    worst = max([abs(checks.position_error), abs(checks.final_velocity), checks.sensitivity_rest, *checks.vibration])
    if worst > SHIP_REST:
        return f"exact simulation does not end at rest on target (worst {worst:.2e} > {SHIP_REST:g})"
    return None


@dataclass(frozen=True)
class Attempt:
    """A root of one structure with its independent checks and certificate."""

    source: str  # "paper" (the paper's structure) or "lp" (the structure the LP bound shows)
    problem: object
    x: np.ndarray
    checks: Checks
    certificate: certify.Certificate
    failed: str | None  # why it cannot ship (an independent check failed), or None

    @property
    def tf(self) -> float:
        return float(self.problem.edges(self.x)[0][-1])

    @property
    def certified(self) -> bool:
        return self.failed is None and self.certificate.certified


def attempt(source: str, problem, x: np.ndarray, bounds) -> Attempt:
    """x as a candidate root of `problem`: its independent checks and its optimality certificate."""
    checks = check_root(problem, x)
    times, levels = problem.edges(x)
    cert = certify.certify(problem.plant, problem.modes, problem.orders, times, levels, bounds)
    return Attempt(source, problem, x, checks, cert, _shippable(checks))


def _choose(attempts: list[Attempt]) -> Attempt | None:
    """The fastest certified attempt, else the fastest one that passed the independent checks."""
    for wanted in (lambda a: a.certified, lambda a: a.failed is None):
        ok = sorted((a for a in attempts if wanted(a)), key=lambda a: a.tf)
        if ok:
            return ok[0]
    return None


def _pieces(spec, modes, bracket) -> int:
    """LP pieces: the spec's, but at least PIECES_PER_PERIOD per period of the fastest constrained mode."""
    w = max((float(spec.plant.omega[i]) for i in modes), default=0.0)
    periods = bracket[1] * w / (2 * np.pi)
    return int(min(MAX_PIECES, max(spec.bound_pieces, np.ceil(PIECES_PER_PERIOD * periods))))


def within(tf: float, bound: lpbound.Bound) -> bool:
    """The independent check: no slower than the grid's least time, up to the LP's tolerances."""
    return tf <= bound.tf * (1 + BOUND_RTOL)


def _structure_search(spec, modes, bounds, bracket, best: Attempt | None):
    """LP bounds on finer grids, each with its structure refined, until one certifies within its bound.

    Returns (the finest bound, the attempts). The bracket's upper end is the
    best root known so far, so each LP search starts close to the answer.
    """
    lower, upper = bracket
    if best is not None:
        upper = min(upper, best.tf * (1 + 1e-6))
    pieces = _pieces(spec, modes, bracket)
    bound, attempts = None, []
    for _ in range(REFINEMENTS + 1):
        bound = lpbound.least_time(spec.plant, modes, spec.orders, bounds, (lower, upper), pieces)
        found = structure.search(spec.plant, modes, spec.orders, bounds, bound)
        if found.x is not None:
            attempts.append(attempt("lp", found.problem, found.x, bounds))
            attempts += _grown(spec, modes, bounds, attempts[-1])
            if attempts[-1].certified and within(attempts[-1].tf, bound):
                break
        upper = bound.tf * (1 + 1e-6)
        if pieces >= MAX_PIECES:
            break
        pieces = min(MAX_PIECES, 4 * pieces)
    return bound, attempts


def _grown(spec, modes, bounds, failed: Attempt) -> list[Attempt]:
    """Attempts on the structures that failed certificates' switching functions ask for, in turn."""
    w = max((float(spec.plant.omega[i]) for i in modes), default=0.0)
    grown = []
    for _ in range(GROW_STEPS):
        cert = failed.certificate
        if failed.certified or cert.costate is None:
            break
        count = int(max(MIN_GROW_SAMPLES, np.ceil(failed.tf * w / (2 * np.pi) * GROW_SAMPLES_PER_PERIOD)))
        found = structure.refine_dropping(*structure.from_costate(
            spec.plant, modes, spec.orders, bounds, failed.tf, cert.costate, count))
        if found.x is None:
            break
        failed = attempt("lp", found.problem, found.x, bounds)
        grown.append(failed)
    return grown


def solve(spec, bound: bool | None = None) -> Solution:
    """Spec -> the least-t_f root over switch structures, checked, certified and bounded.

    The paper's structure is tried first (multi-start). The LP bound is
    computed unless `bound` (default: the spec's solver.bound) is off, and
    whenever the paper's root is not certified: then the LP's own structure
    is refined too, on finer grids until it certifies. The result may be
    uncertified (Solution.shippable says so) for the caller to refuse;
    NoSolution only when no root passed the independent checks.
    """
    if spec.band is not None:
        return solve_insensitive(spec)
    bounds = bounds_of(spec.actuator)
    problem = make_problem(spec.plant, spec.actuator, spec.orders, spec.pulses_per_jet)
    roots, paper = paper_roots(spec, problem, bounds)
    attempts = [paper] if paper is not None else []
    bracket = time_bracket(spec.plant, spec.orders, problem.modes)
    lp = None
    if paper is not None and paper.certified and (spec.check_bound if bound is None else bound):
        lp = lpbound.least_time(spec.plant, problem.modes, spec.orders, bounds,
                                (bracket[0], paper.tf * (1 + 1e-6)), _pieces(spec, problem.modes, bracket))
    if paper is None or not paper.certified or (lp is not None and not within(paper.tf, lp)):
        lp, found = _structure_search(spec, problem.modes, bounds, bracket, _choose(attempts))
        attempts += found
    chosen = _choose(attempts)
    if chosen is None:
        raise NoSolution(_no_root(roots, problem, attempts, lp))
    return _solution(spec, chosen, roots, paper, lp)


def paper_roots(spec, problem, bounds) -> tuple[Roots, Attempt | None]:
    """The multi-start on the paper's structure and the attempt of its least root.

    Unless solver.all_seeds, the search ends at the first certified least
    root: the certificate proves that schedule time-optimal over every
    admissible input, so the remaining seeds cannot find a faster one.
    """
    tried = {}

    def certified(x):
        tried[x.tobytes()] = attempt("paper", problem, x, bounds)
        return tried[x.tobytes()].certified

    roots = find_roots(problem, spec.seeds, spec.seed, enough=None if spec.all_seeds else certified)
    if not roots.x:
        return roots, None
    least = roots.x[0]
    return roots, tried.get(least.tobytes()) or attempt("paper", problem, least, bounds)


def solve_insensitive(spec) -> Solution:
    """Spec with [robustness].band -> the least-t_f bang-bang holding the band (insensitive.py)."""
    modes, _ = constrained_modes(spec.plant, spec.orders)
    found = insensitive.solve(spec, modes)
    problem = Structure(plant=spec.plant, orders=tuple(spec.orders), modes=(), levels=tuple(map(tuple, found.levels)))
    checks = check_root(problem, found.x)
    rigid = max(abs(checks.position_error), abs(checks.final_velocity))
    if checks.constraint_residual > SHIP_RESIDUAL or rigid > SHIP_REST:
        raise NoSolution(f"robustness.band: the table t_f = {found.times[-1]:.6f} s failed an independent check "
                         f"(rigid equations {checks.constraint_residual:.2e}, exact simulation {rigid:.2e})")
    cert = found.certificate
    chk = found.check
    return Solution(
        case=spec.case, actuator=spec.actuator, orders=tuple(spec.orders), modes=modes,
        times=found.times, levels=found.levels, x=found.x,
        pulses=pulses_of(found.times, found.levels) if spec.case == 2 else (), roots_tf=found.candidates,
        seeds=spec.seeds, converged=len(found.candidates), checks=checks, certificate=cert,
        spec_sha256=spec.sha256,
        structure=StructureInfo(source="band", edges=int(found.times.size), paper_tf=None, paper_certified=False),
        bound=BoundCheck(tf=cert.lp.tf, infeasible_tf=cert.lp.infeasible_tf, pieces=insensitive.LP_PIECES,
                         lp_solves=cert.lp.solves, within=cert.lp_within, tolerance=insensitive.LP_RTOL),
        insensitivity=InsensitivityInfo(band=spec.band, limit=spec.max_vibration, worst=chk.worst, worst_at=chk.at,
                                        achieved=chk.achieved, samples=len(found.samples), rounds=found.rounds),
        **_described(spec, found.times, found.levels),
    )


def _described(spec, times, levels) -> dict:
    """What every Solution tells the user besides the table: the plant it became, the table's 5 % band."""
    band = None
    if spec.plant.n_flex and spec.plant.excited().any():
        b = shapers.insensitivity(spec.plant, spec.actuator, times, levels, BAND_LIMIT)
        band = (b.low, b.high)
    return {"plant": PlantInfo.of(spec), "band": band}


def _no_root(roots: Roots, problem, attempts: list[Attempt], lp) -> str:
    parts = [f"the paper's structure: {len(roots.x)} valid roots from {roots.seeds} seeds"]
    parts += [f"{a.source} structure root t_f = {a.tf:.6f} s failed an independent check: {a.failed}" for a in attempts]
    if lp is not None:
        parts.append(f"LP bound on the least time {lp.tf:.6f} s ({lp.pieces} pieces)")
    hint = "; try more solver.seeds" + (" or another solver.pulses_per_jet" if isinstance(problem, Case2) else "")
    return "; ".join(parts) + hint


def _solution(spec, chosen: Attempt, roots: Roots, paper: Attempt | None, lp) -> Solution:
    times, levels = chosen.problem.edges(chosen.x)
    if isinstance(chosen.problem, Case2):
        pulses = tuple((j, float(a), float(w)) for j, a, w in chosen.problem.pulse_list(chosen.x))
    elif spec.case == 2:
        pulses = pulses_of(times, levels)
    else:
        pulses = ()
    bound = None
    if lp is not None:
        bound = BoundCheck(tf=lp.tf, infeasible_tf=lp.infeasible_tf, pieces=lp.pieces, lp_solves=lp.lp_solves,
                           within=within(chosen.tf, lp), tolerance=BOUND_RTOL)
    return Solution(
        case=spec.case,
        actuator=spec.actuator,
        orders=tuple(spec.orders),
        modes=chosen.problem.modes,
        times=times,
        levels=levels,
        x=chosen.x,
        pulses=pulses,
        roots_tf=tuple(roots.tf),
        seeds=roots.seeds,
        converged=roots.converged,
        checks=chosen.checks,
        certificate=chosen.certificate,
        spec_sha256=spec.sha256,
        structure=StructureInfo(
            source=chosen.source,
            edges=int(times.size),
            paper_tf=None if paper is None else paper.tf,
            paper_certified=paper is not None and paper.certified,
        ),
        bound=bound,
        **_described(spec, times, levels),
    )


def pulses_of(times: np.ndarray, levels: np.ndarray) -> tuple:
    """((jet, start, width), ...) of every on-interval of each one-sided input, by jet then start."""
    out = []
    for j in range(levels.shape[1]):
        on = levels[:, j] != 0
        starts = [e for e in range(len(on)) if on[e] and (e == 0 or not on[e - 1])]
        for e in starts:
            end = next(k for k in range(e + 1, len(on)) if not on[k])
            out.append((j, float(times[e]), float(times[end] - times[e])))
    return tuple(out)
