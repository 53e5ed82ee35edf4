"""A candidate root checked and certified: the independent checks, the certificate, the choice.

A root the multi-start (roots.py) or the LP's structure (structure.py) found
is checked along paths independent of the solver's equations (exact
simulation, the certificate of certify.py) before it may ship.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import certify
from ..model import response
from .roots import Roots, find_roots
from .solution import Checks

SHIP_RESIDUAL = 1e-10  # constraint residual a shipped root may have
SHIP_REST = 1e-9  # exact-simulation error at t_f a shipped root may have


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


def ship_failure(checks: Checks) -> str | None:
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
    return Attempt(source, problem, x, checks, cert, ship_failure(checks))


def choose(attempts: list[Attempt]) -> Attempt | None:
    """The fastest certified attempt, else the fastest one that passed the independent checks."""
    for wanted in (lambda a: a.certified, lambda a: a.failed is None):
        ok = sorted((a for a in attempts if wanted(a)), key=lambda a: a.tf)
        if ok:
            return ok[0]
    return None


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


