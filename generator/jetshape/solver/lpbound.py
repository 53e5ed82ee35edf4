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

from .certify import augmented_plant, state_scale
from ..model.plant import Plant

DEFAULT_PIECES = 800
ALPHA_TOL = 1e-8  # the bound is a t_f where the LP reaches between 1 and 1 + ALPHA_TOL times the move
TIME_RTOL = 1e-10  # or where the bracket on the grid's least time is this narrow
MAX_LP = 80  # LP solves per bound: the bracket search cannot run away
# HiGHS tolerances: alpha is read to about this accuracy, so t_f to about it over dalpha/dt_f.
# HiGHS's dual simplex with tight tolerances first; its default tolerances and
# its interior-point method when that reports numerical trouble.
# Each capped in iterations: the dual simplex can cycle for minutes on the
# degenerate LPs of a thin reachable set (a few hundred iterations do otherwise).
# No presolve: the rows are few, dense and orthonormal (_solve_alpha), so it
# removes nothing and took two thirds of each solve.
TIGHT = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10, "maxiter": 4000,
         "presolve": False}
SOLVERS = (("highs-ds", TIGHT), ("highs-ds", {"maxiter": 4000}), ("highs-ipm", {"maxiter": 400}))
STEP_DOWN = 0.85  # the search for an infeasible t_f below a feasible one steps down by this factor
# An infeasible upper guess (usually the certified least time: the grid's is a
# little above it) grows by these fractions in turn, then by 1 / STEP_DOWN:
# a bracket as narrow as the grid's gap takes one or two regula falsi solves.
GROW = (1e-5, 1e-4, 1e-3, 1e-2, 0.1)
# A bound's grid input must end this close to the target at rest, in every
# state (certify.endpoint_deviation's units: relative to the move).
VERIFY_TOL = 1e-8
RANK_RTOL = 1e-14  # an LP whose terminal equations have a pivot below this (relative) is not solved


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
        self.plant, self.modes, self.orders = plant, tuple(modes), tuple(orders)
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


def piece_responses(plant: Plant, modes, orders, tf: float, pieces: int) -> np.ndarray:
    """(pieces, states, inputs): the augmented state at t_f per unit level on each of `pieces` equal pieces."""
    return _Plant(plant, modes, orders, [(-1.0, 1.0)] * plant.n_inputs).responses(tf, pieces)


def _solve_alpha(p: _Plant, tf: float, pieces: int) -> GridInput | None:
    """The LP at one t_f, or None when it is not solved to VERIFY_TOL (read as: not shown feasible).

    The terminal equations are given to HiGHS with orthonormal rows: with
    A^T = Q R, A u = alpha z  <=>  Q^T u = alpha R^-T z, the same feasible set.
    Close frequencies with robustness make the rows of A nearly dependent
    (the sensitivities of two modes 1 % apart almost coincide), which HiGHS
    cannot pivot on; Q^T has condition number 1. Far below the least time the
    reachable set is thin and the LP degenerate, and HiGHS may still fail:
    calling such a t_f infeasible can only make the bound less tight, never
    wrong, since the bound is a t_f whose grid input verify() accepts.
    """
    phi = p.responses(tf, pieces)
    # Columns input-major: u[0, input 0], u[1, input 0], ..., then input 1.
    a = phi.transpose(1, 2, 0).reshape(p.n, p.m * pieces)
    scale = np.max(np.abs(a), axis=1)
    scale[scale == 0] = 1.0
    q, r = np.linalg.qr((a / scale[:, None]).T)
    if np.min(np.abs(np.diag(r))) <= RANK_RTOL * np.max(np.abs(np.diag(r))):
        return None  # a direction of the state no grid input moves: nothing is shown feasible
    target = scipy.linalg.solve_triangular(r.T, p.target / scale, lower=True)
    a_eq = np.column_stack([q.T, -target])
    cost = np.zeros(a_eq.shape[1])
    cost[-1] = -1.0
    bounds = [bd for bd in p.bounds for _ in range(pieces)] + [(0.0, None)]
    for method, options in SOLVERS:
        res = scipy.optimize.linprog(cost, A_eq=a_eq, b_eq=np.zeros(p.n), bounds=bounds, method=method, options=options)
        if res.status == 0:
            u = res.x[:-1].reshape(p.m, pieces).T
            costate = scipy.linalg.solve_triangular(r, np.asarray(res.eqlin.marginals)) / scale
            grid = GridInput(tf=tf, alpha=float(res.x[-1]), u=u, costate=costate)
            return grid if grid.alpha < 1.0 or verify(p, grid, phi) <= VERIFY_TOL else None
    return None


def verify(p: _Plant, grid: GridInput, phi: np.ndarray | None = None) -> float:
    """Largest scaled miss of the target (certify.endpoint_deviation's units) by the grid input u / alpha.

    Checked apart from HiGHS and its tolerances: the input is clipped into its
    bounds and its piecewise-constant response summed afresh.
    """
    if grid.alpha < 1.0 - ALPHA_TOL:
        return np.inf
    lo = np.array([b[0] for b in p.bounds])
    hi = np.array([b[1] for b in p.bounds])
    u = grid.u / grid.alpha
    if np.any(u < lo - 1e-9) or np.any(u > hi + 1e-9):
        return np.inf
    phi = p.responses(grid.tf, grid.pieces) if phi is None else phi
    z = np.einsum("knm,km->n", phi, np.clip(u, lo, hi))
    return float(np.max(np.abs(z - p.target) * state_scale(p.plant, p.modes, p.orders, grid.tf)))


class BoundError(RuntimeError):
    """No grid input was shown to reach the move (the LP failed where a solution must exist)."""


def _alpha(grid: GridInput | None) -> float:
    return 0.0 if grid is None else grid.alpha


def least_time(plant: Plant, modes, orders, bounds, bracket, pieces: int = DEFAULT_PIECES) -> Bound:
    """The grid's least time inside `bracket` = (lower, upper guess).

    From the upper end t_f steps down (by STEP_DOWN, or less when alpha is
    close to 1) until the LP is infeasible (or, when the upper end is
    infeasible, grows by GROW until it is feasible), so no LP is solved far
    below the least time,
    where the reachable set is thin and the LP degenerate. Then Illinois
    regula falsi on alpha(t_f) - 1 - ALPHA_TOL / 2 closes the bracket: alpha
    is monotone and smooth between the LP's vertex changes, so it takes a
    few LP solves, never leaves the bracket, and stops on a feasible t_f whose
    alpha is within ALPHA_TOL of 1.
    """
    p = _Plant(plant, modes, orders, bounds)
    aim = 1.0 + 0.5 * ALPHA_TOL
    floor, hi = float(bracket[0]), float(bracket[1])
    best = _solve_alpha(p, hi, pieces)
    solves = 1
    lo, f_lo = None, None
    while _alpha(best) < 1.0:
        if solves >= MAX_LP:
            raise BoundError(f"the grid LP reaches only {_alpha(best):.3g} of the move in {hi:.6g} s")
        lo, f_lo = hi, _alpha(best) - aim
        hi *= 1.0 + GROW[solves - 1] if solves <= len(GROW) else 1.0 / STEP_DOWN
        best = _solve_alpha(p, hi, pieces)
        solves += 1
    while lo is None:
        # alpha grows at least linearly in t_f near the least time, so a t_f 2 (alpha - 1) lower is
        # just below it: a refined grid's guess (the coarser bound) steps down by its own small gap.
        trial_tf = max(floor, hi * (1.0 - min(1.0 - STEP_DOWN, max(2.0 * (best.alpha - 1.0), ALPHA_TOL))))
        trial = _solve_alpha(p, trial_tf, pieces) if trial_tf > floor else None
        solves += 1
        if _alpha(trial) >= 1.0 and solves < MAX_LP:
            hi, best = trial_tf, trial
        else:
            lo, f_lo = trial_tf, _alpha(trial) - aim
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
