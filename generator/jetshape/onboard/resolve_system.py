"""Resolve system: the square system the on-board re-solver solves for one switch structure (docs/resolve.md).

The square system (SquareSystem) keeps the structure of a certified solution:

  case 1  z = tau (the half switch times); F = the Case1 residual (Eq. 35),
          already square.
  case 2  z = (x, lambda): the KKT system of "min t_f s.t. equalities, lead
          start = 0, active ordering bounds", the active set of the
          solution held fixed. F = (e_tf + J_c(x)^T lambda, c(x)), where c
          stacks the equality constraints, the lead-start pin and the active
          ordering entries (for the paper's case 2: the negative jet's last
          pulse ends at t_f). The equalities alone leave one degree of freedom
          (8 constraints, 9 unknowns); stationarity closes the system.
  LP      a structure the LP bound showed (and a damped case 1): the KKT
          system of "min t_f subject to its equations", cut to an
          independent set.

The check h(z) must stay > 0: the gaps of case 1; for case 2 the inactive
ordering entries (widths, gaps, first starts, end gaps) and the active bounds'
multipliers, sign-adjusted, so a change of active set is caught.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from ..schedule import quantize as quantize_mod
from ..model.problem import Case1, Case2, Structure
from ..solver.roots import make_problem

ACTIVE_RTOL = 1e-9  # an ordering entry <= this * t_f at the nominal solution is active
RANK_RTOL = 1e-9  # a pivot of the equations' QR below this fraction of the first drops the equation
MAX_CONDITION = 1e12  # a KKT system worse conditioned than this is not shipped to the spacecraft


@dataclass(frozen=True)
class TimeFormula:
    """t = c1 * x[i1] + c2 * x[i2] (i1 = -1: t = 0); c1 in {1, 2}, c2 in {-1, 0, 1}."""

    i1: int
    c1: int
    i2: int
    c2: int
    snap: bool = False  # case 2 pulse end: snapped to t_f when within SNAP_RTOL


@dataclass(frozen=True)
class OnboardTransition:
    time: TimeFormula
    side: int  # +1 positive jets, -1 negative jets
    opens: bool
    edge: int  # Solution edge it belongs to (two-sided opening rule)


@dataclass
class SquareSystem:
    key: tuple  # the switch structure: two systems with the same key solve the same equations
    modes: tuple  # the constrained flexible modes: p = (their omegas, rigid target)
    case: int
    n_x: int  # the leading n_x entries of z are the Solution unknowns (seconds)
    z0: np.ndarray
    p0: np.ndarray
    residual: ca.Function  # (z, p) -> F
    jacobian: ca.Function  # (z, p) -> dF/dz, dense
    check: ca.Function  # (z) -> h, every entry must stay > 0
    transitions: list  # [OnboardTransition]
    note: str  # how the system was formed, for the generated comment
    condition: float  # 2-norm condition number of dF/dz at the nominal solution
    solution: object = None  # the certified Solution it was formed at (problem_of needs its structure)

    @property
    def n_z(self) -> int:
        return int(self.z0.size)

    @property
    def n_p(self) -> int:
        return int(self.p0.size)

    @property
    def n_check(self) -> int:
        return int(self.check.size1_out(0))

    def root_from(self, x, p) -> np.ndarray:
        """The root at p nearest a solution x of this structure (its multipliers by least squares, then Newton)."""
        n = self.n_x
        z = np.concatenate([np.asarray(x, dtype=float), np.zeros(self.n_z - n)])
        if self.n_z > n:
            r = np.array(self.residual(z, p)).ravel()
            j = np.array(self.jacobian(z, p))[:, n:]  # F is linear in the multipliers
            z[n:] = np.linalg.lstsq(j, -r, rcond=None)[0]
        return newton_root(self, z, p)


def params(problem, spec, freq_scale, disp_scale) -> np.ndarray:
    """p for the given scales (freq_scale: one per flexible mode of the plant)."""
    plant = problem.plant
    omegas = [plant.omega[m] * freq_scale[m] for m in problem.modes]
    return np.array(omegas + [plant.rigid_target * disp_scale], dtype=float)


def _case1_system(problem: Case1, solution, spec) -> SquareSystem:
    residual, jacobian = problem.functions
    z = ca.SX.sym("z", problem.n_unknowns)
    p = ca.SX.sym("p", problem.n_params)
    f = residual(z, p)
    gaps = ca.vertcat(z[0], z[1:] - z[:-1])
    n = problem.n_unknowns
    formulas = [TimeFormula(-1, 0, 0, 0)] + [TimeFormula(k, 1, 0, 0) for k in range(n)]
    formulas += [TimeFormula(n - 1, 2, k, -1) for k in range(n - 2, -1, -1)] + [TimeFormula(n - 1, 2, 0, 0)]
    times, levels = problem.edges(solution.x)
    trans = [
        OnboardTransition(formulas[t.edge], t.side, t.opens, t.edge)
        for t in quantize_mod.transitions(times, levels, spec.jets, spec.timing)
    ]
    jf = ca.Function("J", [z, p], [ca.densify(ca.jacobian(f, z))])
    z0 = np.array(solution.x, dtype=float)
    p0 = problem.params()
    cond = float(np.linalg.cond(np.array(jf(z0, p0))))
    return SquareSystem(
        key=("case 1",), modes=tuple(problem.modes), case=1, n_x=n, z0=z0, p0=p0,
        residual=ca.Function("F", [z, p], [f]), jacobian=jf,
        check=ca.Function("h", [z], [gaps]),
        transitions=trans,
        note=f"case 1: z = tau (half switch times), F = Eq. (35) residual, {n} x {n}",
        condition=cond,
    )


def _constraints(problem, solution):
    """(n, x, p, x0, p0, g): the unknowns and parameters as symbols, their values at the solution, the equations."""
    n = problem.n_unknowns
    x = ca.SX.sym("x", n)
    p = ca.SX.sym("p", problem.n_params)
    return n, x, p, np.array(solution.x, dtype=float), problem.params(), problem.constraint_expr(x, p)


def _case2_system(problem: Case2, solution, spec) -> SquareSystem:
    n, x, p, x0, p0, g = _constraints(problem, solution)
    h = problem.ordering_expr(x)
    h0 = np.array(ca.Function("h", [x], [h])(x0)).ravel()
    lead = problem.lead_start_index()
    # ordering entry lead_jet() is the lead start itself, already pinned.
    active = [int(i) for i in np.flatnonzero(h0 <= ACTIVE_RTOL * x0[-1]) if i != problem.lead_jet()]
    inactive = [int(i) for i in range(h.numel()) if i not in active and i != problem.lead_jet()]
    c = ca.vertcat(g, x[lead], h[active]) if active else ca.vertcat(g, x[lead])
    m = c.numel()
    jc = ca.jacobian(c, x)
    lam = ca.SX.sym("lam", m)
    grad = ca.DM.zeros(n)
    grad[n - 1] = 1.0
    f = ca.vertcat(grad + ca.mtimes(jc.T, lam), c)
    z = ca.vertcat(x, lam)
    a0 = np.array(ca.Function("A", [x, p], [jc])(x0, p0))
    if np.linalg.matrix_rank(a0) < m:
        raise ValueError("case 2: the constraint gradients at the nominal solution are dependent; no square KKT system")
    lam0 = np.linalg.lstsq(a0.T, -np.eye(n)[n - 1], rcond=None)[0]
    z0 = np.concatenate([x0, lam0])
    jf = ca.Function("J", [z, p], [ca.densify(ca.jacobian(f, z))])
    cond = float(np.linalg.cond(np.array(jf(z0, p0))))
    # Multipliers of the active bounds keep their nominal sign.
    k0 = g.numel() + 1
    signs = [float(np.sign(lam0[k0 + j])) for j in range(len(active))]
    if any(s == 0 for s in signs):
        raise ValueError("case 2: an active bound has a zero multiplier at the nominal solution (no strict complementarity)")
    checks = [h[i] for i in inactive] + [signs[j] * lam[k0 + j] for j in range(len(active))]
    # Transitions: every pulse opens at its start and closes at start + width.
    trans = []
    side_of = {0: 1, 1: -1}
    for q, (jet, _, _) in enumerate(problem.pulse_list(x0)):
        ia, iw = 2 * q, 2 * q + 1
        trans.append(OnboardTransition(TimeFormula(ia, 1, 0, 0), side_of[jet], True, 2 * q))
        trans.append(OnboardTransition(TimeFormula(ia, 1, iw, 1, snap=True), side_of[jet], False, 2 * q + 1))
    names = ["lead start pinned"] + [f"ordering[{i}] = 0" for i in active]
    return SquareSystem(
        key=("case 2", tuple(active)), modes=tuple(problem.modes), case=2, n_x=n, z0=z0, p0=p0,
        residual=ca.Function("F", [z, p], [f]), jacobian=jf,
        check=ca.Function("h", [z], [ca.vertcat(*checks)]),
        transitions=trans,
        note=(f"case 2: KKT of min t_f with the nominal active set fixed ({g.numel()} equalities, "
              f"{', '.join(names)}); z = (x[{n}], lambda[{m}]), {n + m} x {n + m}"),
        condition=cond,
    )


def _structure_system(problem: Structure, solution, spec) -> SquareSystem:
    """KKT of "min t_f subject to the structure's equations", the equations cut to an independent set.

    A symmetric structure (an undamped plant, and for a one-sided pair equal
    jets) repeats some equations at every frequency and move, not only at the
    nominal ones, so the rows a pivoted QR of the nominal Jacobian leaves out
    stay implied on board too; the rest give a nonsingular square system.
    """
    n, x, p, x0, p0, g = _constraints(problem, solution)
    jac0 = np.array(ca.Function("J", [x, p], [ca.jacobian(g, x)])(x0, p0))
    _, r, pivots = scipy.linalg.qr(jac0.T, pivoting=True, mode="economic")
    rank = int(np.sum(np.abs(np.diag(r)) > RANK_RTOL * abs(r[0, 0])))
    rows = sorted(int(i) for i in pivots[:rank])
    c = ca.vertcat(*[g[i] for i in rows])
    lam = ca.SX.sym("lam", rank)
    grad = ca.DM.zeros(n)
    grad[n - 1] = 1.0
    f = ca.vertcat(grad + ca.mtimes(ca.jacobian(c, x).T, lam), c)
    z = ca.vertcat(x, lam)
    lam0 = np.linalg.lstsq(jac0[rows].T, -np.eye(n)[n - 1], rcond=None)[0]
    z0 = np.concatenate([x0, lam0])
    jf = ca.Function("J", [z, p], [ca.densify(ca.jacobian(f, z))])
    cond = float(np.linalg.cond(np.array(jf(z0, p0))))
    if not np.isfinite(cond) or cond > MAX_CONDITION:
        raise ValueError(f"the structure's KKT system is singular at the nominal solution (condition {cond:.3g})")
    gaps = ca.vertcat(x[0], x[1:] - x[:-1])
    times, levels = problem.edges(x0)
    trans = [
        OnboardTransition(TimeFormula(t.edge - 1, 1, 0, 0) if t.edge else TimeFormula(-1, 0, 0, 0), t.side, t.opens, t.edge)
        for t in quantize_mod.transitions(times, levels, spec.jets, spec.timing)
    ]
    return SquareSystem(
        key=("structure", problem.levels), modes=tuple(problem.modes), case=spec.case, n_x=n, z0=z0, p0=p0,
        residual=ca.Function("F", [z, p], [f]), jacobian=jf,
        check=ca.Function("h", [z], [gaps]),
        transitions=trans,
        note=(f"the structure the LP bound shows ({n + 1} edges): KKT of min t_f with {rank} independent of its "
              f"{g.numel()} equations; z = (edge times[{n}], lambda[{rank}]), {n + rank} x {n + rank}"),
        condition=cond,
    )


def problem_of(spec, solution):
    """The problem whose unknowns solution.x are: the paper's structure or the one the LP bound showed."""
    if solution.structure.source == "paper":
        return make_problem(spec.plant, spec.actuator, spec.orders, spec.pulses_per_jet)
    levels = tuple(tuple(float(v) for v in row) for row in solution.levels)
    return Structure(plant=spec.plant, orders=tuple(spec.orders), modes=tuple(solution.modes), levels=levels)


def square_system(spec, solution) -> SquareSystem:
    problem = problem_of(spec, solution)
    if isinstance(problem, Structure):
        system = _structure_system(problem, solution, spec)
    elif isinstance(problem, Case1):
        system = _case1_system(problem, solution, spec)
    else:
        system = _case2_system(problem, solution, spec)
    system.solution = solution
    return system


NEWTON_ITERATIONS = 8
NEWTON_TOL = 1e-13


def newton_root(system: SquareSystem, z, p) -> np.ndarray:
    """Newton in double on the square system from z (a float root gains its digits)."""
    z = np.array(z, dtype=float)
    for _ in range(NEWTON_ITERATIONS):
        r = np.array(system.residual(z, p)).ravel()
        if not np.all(np.isfinite(r)) or np.max(np.abs(r)) <= NEWTON_TOL:
            break
        z = z - np.linalg.solve(np.array(system.jacobian(z, p)), r)
    return z

