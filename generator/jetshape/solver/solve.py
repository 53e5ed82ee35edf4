"""Solve: the least-t_f valid root of a spec, checked, certified and bounded.

solve() orchestrates the solver's stages: the paper's structure by
multi-start (roots.py, attempts.paper_roots), the LP bound on the least time
(lpbound.py) and, when the paper's root does not certify, the LP's own
structure refined on finer grids (structure.py); a spec with
[robustness].band goes to insensitive.py instead. Each candidate is checked
and certified (attempts.py) before it may ship.
"""
from __future__ import annotations

import numpy as np

from . import insensitive, lpbound, shapers, structure
from ..util.errors import NoSolution
from ..model.problem import Case2, Structure, constrained_modes
from .attempts import SHIP_RESIDUAL, SHIP_REST, Attempt, attempt, check_root, choose, paper_roots
from .roots import Roots, bounds_of, make_problem, time_bracket
from .solution import BAND_LIMIT, BoundCheck, InsensitivityInfo, PlantInfo, Solution, StructureInfo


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

def lp_pieces(spec, modes, bracket) -> int:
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
    pieces = lp_pieces(spec, modes, bracket)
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
                                (bracket[0], paper.tf * (1 + 1e-6)), lp_pieces(spec, problem.modes, bracket))
    if paper is None or not paper.certified or (lp is not None and not within(paper.tf, lp)):
        lp, found = _structure_search(spec, problem.modes, bounds, bracket, choose(attempts))
        attempts += found
    chosen = choose(attempts)
    if chosen is None:
        raise NoSolution(_no_root(roots, problem, attempts, lp))
    return _solution(spec, chosen, roots, paper, lp)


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
