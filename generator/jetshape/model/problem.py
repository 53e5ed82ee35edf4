"""Problem: the switch structure and its constraints, as CasADi expressions.

Both cases write the input as edges: at time t_e the input levels change by
du_e. For the rest-to-rest move every constraint is a moment of those edges
(docs/design.md "The mathematics"; paper Eqs. 9, 14, 31, 35, 45-56):

    rigid velocity   sum_e (phi_0 . du_e) (t_f - t_e)          = 0
    rigid position   sum_e (phi_0 . du_e) (t_f - t_e)^2 / 2    = target
    mode i, order m  sum_e (phi_i . du_e) s_e^m exp(-j w_d s_e) d_e = 0,  s_e = t_e - t_f/2

with w_d = w_i sqrt(1 - zeta_i^2) and d_e = exp(-zeta_i w_i (t_f - t_e)), the
decay of a damped mode's ring from t_e to t_f (undamped: w_d = w, d_e = 1).
The summand is exp(-zeta w t_f / 2) exp(w kappa s_e), kappa = zeta - j w_d / w:
the common factor does not move the zeros, and with zeta held fixed the m-th
frequency derivative of exp(w kappa s_e) is (kappa s_e)^m times it, so the
order-m line is the m-th frequency derivative of the residual vibration once
the lower orders vanish. Residuals are made dimensionless: positions relative
to the target, velocities times t_f / target, and the order-m sum with
(w_i s_e)^m.

Case 1 (one two-sided input) on an undamped plant is symmetric about t_f/2,
so the velocity, the imaginary part of even orders and the real part of odd
orders vanish identically and the remaining system is square (Eq. 35).
Damping breaks that symmetry: a damped case 1 is the paper's switch count as
a general Structure (roots.make_problem), whose full system is square too.
Case 2 (two one-sided inputs) keeps every real and imaginary part and
minimises t_f.
"""
from __future__ import annotations

import functools
import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .plant import Plant


def _moment(times, coeffs, omega, center, order, unit=None, zeta=0.0):
    """Complex moment sum_e c_e (a s_e)^m exp(-j w_d s_e) d_e, as (real, imag); a = unit, or w by default.

    zeta = 0 builds exactly the undamped expression (no decay factor at all).
    Built on the vector of edge times: one CasADi call per operation, not per
    edge and operation, which made building the expressions of a long
    structure take longer than solving them.
    """
    t = ca.vertcat(*times)
    c = ca.DM(coeffs)
    ws = omega * (t - center)
    weight = c * (ws if unit is None else unit * (t - center)) ** order if order else c
    if zeta:
        # In the damped frequency w_d = w sqrt(1 - zeta^2): ws is w_d s_e and the
        # decay exp(-zeta w (t_f - t_e)) = exp(-zeta w (2 center - t)).
        ws = ws * (1.0 - zeta * zeta) ** 0.5
        weight = weight * ca.exp(-zeta * omega * (2 * center - t))
    return ca.sum1(weight * ca.cos(ws)), -ca.sum1(weight * ca.sin(ws))


def _rigid(times, coeffs, tf):
    lever = tf - ca.vertcat(*times)
    c = ca.DM(coeffs)
    return ca.sum1(c * lever), ca.sum1(c * lever**2 / 2)


@dataclass(frozen=True)
class ProblemBase:
    plant: Plant
    orders: tuple[int, ...]  # per flexible mode of the plant
    modes: tuple[int, ...]  # flexible modes that are constrained (excited ones)

    @property
    def n_params(self) -> int:
        return len(self.modes) + 1

    def params(self, plant: Plant | None = None) -> np.ndarray:
        """Parameter vector p = (w of each constrained mode, rigid target)."""
        p = plant or self.plant
        return np.concatenate([p.omega[list(self.modes)], [p.rigid_target]])

    def _param_symbols(self):
        p = ca.SX.sym("p", self.n_params)
        return p, [p[k] for k in range(len(self.modes))], p[len(self.modes)]

    def zeta(self, mode) -> float:
        """The mode's damping ratio, fixed (the parameters vary only frequencies and the move)."""
        return float(self.plant.zeta[mode])

    def _mode_coeffs(self, mode, deltas):
        gain = self.plant.flex_gain[mode]
        scale = float(np.max(np.abs(gain)))
        return [float(gain @ d) / scale for d in deltas]


def constrained_modes(plant: Plant, orders) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Flexible modes the inputs excite, and their robustness orders."""
    excited = plant.excited()
    modes = tuple(int(i) for i in np.flatnonzero(excited))
    return modes, tuple(int(orders[i]) for i in modes)


@dataclass(frozen=True)
class Case1(ProblemBase):
    """Symmetric bang-bang: unknowns tau_1 < ... < tau_N = t_f / 2."""

    @property
    def n_unknowns(self) -> int:
        return 1 + len(self.modes) + sum(self.orders[i] for i in self.modes)

    @property
    def sign(self) -> float:
        return float(np.sign(self.plant.rigid_gain[0] * self.plant.rigid_target))

    def switch_times(self, tau):
        """Full switch list t_0 = 0, t_1 .. t_{2N-1}, t_2N = t_f (works on numbers and SX)."""
        n = len(tau) if not isinstance(tau, ca.SX) else tau.numel()
        half = [tau[k] for k in range(n)]
        tf = 2 * half[-1]
        return [0] + half + [tf - half[k] for k in range(n - 2, -1, -1)] + [tf]

    def pattern(self) -> list[float]:
        """B = {1, -2, 2, ..., -2, 1} times the direction of the move."""
        n = self.n_unknowns
        return [self.sign * b for b in [1.0] + [2.0 * (-1) ** j for j in range(1, 2 * n)] + [1.0]]

    def residual_expr(self, tau, p):
        omegas, target = p[: len(self.modes)], p[len(self.modes)]
        times = self.switch_times(tau)
        pattern = self.pattern()
        tf = times[-1]
        phi0 = float(self.plant.rigid_gain[0])
        _, pos = _rigid(times, [phi0 * b for b in pattern], tf)
        out = [pos / target - 1]
        for k, mode in enumerate(self.modes):
            for m in range(self.orders[mode] + 1):
                re, im = _moment(times, pattern, omegas[k], tf / 2, m)
                out.append(re if m % 2 == 0 else im)
        return ca.vertcat(*out)

    @functools.cached_property
    def functions(self):
        """CasADi (residual, jacobian) of (tau, p)."""
        tau = ca.SX.sym("tau", self.n_unknowns)
        p = ca.SX.sym("p", self.n_params)
        f = self.residual_expr(tau, p)
        return (
            ca.Function("residual", [tau, p], [f], ["tau", "p"], ["r"]),
            ca.Function("jacobian", [tau, p], [ca.jacobian(f, tau)], ["tau", "p"], ["J"]),
        )

    def edges(self, tau) -> tuple[np.ndarray, np.ndarray]:
        times = np.asarray(self.switch_times(np.asarray(tau, dtype=float)), dtype=float)
        levels = np.cumsum(self.pattern())
        levels[-1] = 0.0  # exactly off, not a rounding residue
        return times, levels.reshape(-1, 1)


@dataclass(frozen=True)
class Case2(ProblemBase):
    """One-sided pulse trains: u1 in [0, 1], u2 in [-1, 0], `pulses` pulses each.

    Decision x = (a_1, w_1, ..., a_P, w_P, b_1, v_1, ..., b_P, v_P, t_f): jet 1
    pulse k is on over [a_k, a_k + w_k), jet 2 pulse k over [b_k, b_k + v_k).
    """

    pulses: int = 1

    @property
    def n_unknowns(self) -> int:
        return 4 * self.pulses + 1

    def pulse_list(self, x):
        """[(jet, start, width)] in decision order."""
        p = self.pulses
        return [(0, x[2 * k], x[2 * k + 1]) for k in range(p)] + [
            (1, x[2 * p + 2 * k], x[2 * p + 2 * k + 1]) for k in range(p)
        ]

    def _edge_list(self, x):
        """(times, du vectors) of every pulse edge."""
        level = (1.0, -1.0)
        times, deltas = [], []
        for jet, start, width in self.pulse_list(x):
            d = np.zeros(2)
            d[jet] = level[jet]
            times += [start, start + width]
            deltas += [d, -d]
        return times, deltas

    def constraint_expr(self, x, p):
        omegas, target = p[: len(self.modes)], p[len(self.modes)]
        tf = x[4 * self.pulses]
        times, deltas = self._edge_list(x)
        rigid = [float(self.plant.rigid_gain @ d) for d in deltas]
        vel, pos = _rigid(times, rigid, tf)
        out = [vel * tf / target, pos / target - 1]
        for k, mode in enumerate(self.modes):
            coeffs = self._mode_coeffs(mode, deltas)
            for m in range(self.orders[mode] + 1):
                out += list(_moment(times, coeffs, omegas[k], tf / 2, m, zeta=self.zeta(mode)))
        return ca.vertcat(*out)

    def ordering_expr(self, x):
        """Each >= 0 for an admissible schedule: first starts, then widths and gaps, then end gaps."""
        tf = x[4 * self.pulses]
        firsts, inner, ends = [], [], []
        for jet in (0, 1):
            pulses = [q for q in self.pulse_list(x) if q[0] == jet]
            firsts.append(pulses[0][1])
            for (_, a, w), (_, a_next, _) in zip(pulses, pulses[1:]):
                inner += [w, a_next - (a + w)]
            inner.append(pulses[-1][2])
            ends.append(tf - (pulses[-1][1] + pulses[-1][2]))
        return ca.vertcat(*firsts, *inner, *ends)

    def lead_jet(self) -> int:
        """The jet whose thrust points along the move: it fires first."""
        push = self.plant.rigid_gain * np.array([1.0, -1.0]) * self.plant.rigid_target
        return 0 if push[0] > 0 else 1

    def lead_start_index(self) -> int:
        return 2 * self.pulses * self.lead_jet()

    def inner_slice(self) -> slice:
        """The widths and gaps in ordering_expr: these must stay strictly positive."""
        return slice(2, 2 + 2 * (2 * self.pulses - 1))

    @functools.cached_property
    def functions(self):
        """CasADi (constraints, ordering, their Jacobians) of (x, p)."""
        x = ca.SX.sym("x", self.n_unknowns)
        p = ca.SX.sym("p", self.n_params)
        g = self.constraint_expr(x, p)
        h = self.ordering_expr(x)
        return (
            ca.Function("constraints", [x, p], [g]),
            ca.Function("ordering", [x, p], [h]),
            ca.Function("constraints_jac", [x, p], [ca.jacobian(g, x)]),
            ca.Function("ordering_jac", [x, p], [ca.jacobian(h, x)]),
        )

    def edges(self, x) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        times, deltas = self._edge_list(x)
        times = np.asarray(times)
        deltas = np.asarray(deltas)
        tf = float(x[-1])
        # The last pulse ends at t_f, and a pulse pinned at the start starts at 0, up to
        # rounding (a root's -5e-31 is 0): snap them so each is one edge.
        times = np.where(np.abs(times - tf) <= 1e-12 * tf, tf, times)
        times = np.where(np.abs(times) <= 1e-12 * tf, 0.0, times)
        order = np.argsort(times, kind="stable")
        t_sorted = times[order]
        levels = np.cumsum(deltas[order], axis=0)
        # Edges at the same instant (a jet closing as the other opens) merge into one.
        keep = np.append(np.diff(t_sorted) > 0, True)
        t_out, lv = t_sorted[keep], levels[keep]
        if t_out[-1] < tf:
            t_out = np.append(t_out, tf)
            lv = np.vstack([lv, np.zeros(2)])
        lv[np.abs(lv) < 0.5] = 0.0
        return t_out, lv


@dataclass(frozen=True)
class Structure(ProblemBase):
    """Any switch structure: the input levels in force from each edge, the edge times free.

    `levels` (E, inputs): levels[e] holds from edge e to edge e + 1; the last
    row is all 0 (the input is off from t_f on). Edge 0 is at t = 0; the
    unknowns are x = (t_1, ..., t_{E-1}), the last being t_f. Neither symmetry
    nor a switch count is assumed: the constraints are every rest-to-rest and
    robustness equation (rigid velocity and position, the real and imaginary
    part of every mode's moment of every order), and the least t_f is the
    solution of the KKT system of "min t_f subject to them". With more edges
    than equations the structure has freedom only optimality fixes; with the
    symmetric structures of undamped plants some equations repeat others, so
    the KKT system is solved in the least-squares sense (solve.refine_structure).
    """

    levels: tuple[tuple[float, ...], ...] = ()

    @property
    def n_unknowns(self) -> int:
        return len(self.levels) - 1

    @property
    def n_constraints(self) -> int:
        return 2 + 2 * sum(self.orders[i] + 1 for i in self.modes)

    def deltas(self) -> list[np.ndarray]:
        lv = np.vstack([np.zeros((1, self.plant.n_inputs)), np.asarray(self.levels, dtype=float)])
        return list(np.diff(lv, axis=0))

    def edge_times(self, x):
        return [0] + [x[k] for k in range(self.n_unknowns)]

    def constraint_expr(self, x, p):
        """Every equation divided by the size of its terms, so each is O(1) whatever t_f and w t_f.

        Rigid velocity and position by |phi_0| t_f and |phi_0| t_f^2 / 2, and the
        order-m moment weighted by (2 s_e / t_f)^m, not (w s_e)^m: a long
        maneuver (t_f far above the rigid bang-bang time, w t_f large) keeps
        residuals and multipliers of order one.
        """
        omegas, target = p[: len(self.modes)], p[len(self.modes)]
        times = self.edge_times(x)
        tf = times[-1]
        deltas = self.deltas()
        phi0 = float(np.max(np.abs(self.plant.rigid_gain)))
        vel, pos = _rigid(times, [float(self.plant.rigid_gain @ d) for d in deltas], tf)
        out = [vel / (phi0 * tf), (pos - target) / (phi0 * tf * tf / 2)]
        for k, mode in enumerate(self.modes):
            coeffs = self._mode_coeffs(mode, deltas)
            for m in range(self.orders[mode] + 1):
                out += list(_moment(times, coeffs, omegas[k], tf / 2, m, 2 / tf, self.zeta(mode)))
        return ca.vertcat(*out)

    @functools.cached_property
    def functions(self):
        """CasADi (constraints g(x, p), KKT residual F(x, mu, p), dF/d(x, mu)); see _built."""
        return _built(self)

    def _build(self):
        x = ca.SX.sym("x", self.n_unknowns)
        mu = ca.SX.sym("mu", self.n_constraints)
        p = ca.SX.sym("p", self.n_params)
        g = self.constraint_expr(x, p)
        jac = ca.jacobian(g, x)
        grad = ca.DM.zeros(self.n_unknowns)
        grad[self.n_unknowns - 1] = 1.0
        kkt = ca.vertcat(grad + ca.mtimes(jac.T, mu), g)
        z = ca.vertcat(x, mu)
        # dF/dz = [[H, J^T], [J, 0]], H the Hessian of mu . g: written in blocks, as
        # CasADi's Jacobian of J^T mu took ten times longer to build and its
        # expression is half as large again.
        hess = ca.hessian(ca.dot(mu, g), x)[0]
        kkt_jac = ca.blockcat([[hess, jac.T], [jac, ca.SX.zeros(self.n_constraints, self.n_constraints)]])
        return (
            ca.Function("constraints", [x, p], [g]),
            ca.Function("constraints_jac", [x, p], [jac]),
            ca.Function("kkt", [z, p], [kkt]),
            ca.Function("kkt_jac", [z, p], [ca.densify(kkt_jac)]),
        )

    def edges(self, x) -> tuple[np.ndarray, np.ndarray]:
        times = np.asarray(self.edge_times(np.asarray(x, dtype=float)), dtype=float)
        return times, np.asarray(self.levels, dtype=float)


# Structure functions by plant object, then (orders, modes, levels). The
# structure search refines the same structure again from other first guesses
# (each grid, each grown certificate), and building its KKT system costs more
# than refining it. Entries live as long as their plant object.
_BUILT: dict[int, tuple[weakref.ref, dict]] = {}


def _built(problem: Structure):
    entry = _BUILT.get(id(problem.plant))
    if entry is None or entry[0]() is not problem.plant:
        entry = (weakref.ref(problem.plant), {})
        _BUILT[id(problem.plant)] = entry
        weakref.finalize(problem.plant, _BUILT.pop, id(problem.plant), None)
    key = (problem.orders, problem.modes, problem.levels)
    if key not in entry[1]:
        entry[1][key] = problem._build()
    return entry[1][key]
