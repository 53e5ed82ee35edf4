"""Specified insensitivity: the least-time bang-bang whose residual vibration stays <= V over a band.

The vibration of mode i at frequency scale r is A_i(r) / A_i^bb(r): the
residual amplitude the schedule leaves in the mode with its frequency r w_i,
over the one the unshaped rigid bang-bang of the same move leaves there (the
input-shaping convention of shapers.vibration_ratio, docs/spec.md). Both
amplitudes are |Z| / (w w_d) with Z the order-0 moment of problem.Structure
(sum_e c_e d_e exp(-j w_d s_e)), so the band constraint at a sample r,

    |Z_i(r)|^2 <= V^2 |Z_i^bb(r)|^2,

is smooth in the edge times. "min t_f subject to the rigid rest-to-rest
equations and the band constraint at sample scales" is solved by IPOPT on
switch structures seeded with the robust roots of orders 0, 1 and 2 (the
paper's structures: bang-bang switch counts, or the one-sided pair's pulse
trains), and, when none holds the band or the best is slower than the LP
bound below, on the structure that LP's switching function shows; a pulse
the solve shrinks to nothing is dropped and the smaller structure solved
again.

The continuous band: after each solve the vibration is evaluated with the
exact response (response.py, not the moments) on a dense grid of every band
and maximised between grid points; every local maximum above V joins the
samples and the problem is solved again, until the whole band holds
(MAX_ROUNDS at most). The sampled problem is solved to V (1 - DESIGN_MARGIN)
so the continuous check can be strict.

What is certified, for this inequality-constrained problem:
  KKT       grad t_f + J^T mu = 0 with mu >= 0 on the active band samples
            (least squares, checked apart from IPOPT): a first-order local
            minimum of the sampled problem;
  LP bound  the least time of piecewise-constant inputs on a grid that make
            the move and keep every sample's residual inside a polygon
            inscribed in its disc |w| <= V A^bb (lpbound-style LP on the
            state-space plant, sharing nothing with the moments): an
            upper bound on the least time of the sampled problem. The table
            is no slower than it.
Together: no grid input beats the table, and no small change of its switch
times does; it is not a proof of global optimality over all inputs, which
the sign test of certify.py gives for the rest-to-rest problems only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.optimize

from . import lpbound, shapers, structure
from .attempts import paper_roots
from .roots import bounds_of, make_problem
from ..model import response
from ..util.errors import NoSolution, SpecError
from ..model.plant import Plant, from_modal
from ..model.problem import Structure

SAMPLES = 12  # initial band samples per mode, ends included
DENSE = 400  # points of the exact check per band
MAX_ROUNDS = 8  # sample refinements before giving up
DESIGN_MARGIN = 1e-6  # the sampled problem is solved to V (1 - margin)
ORDERS = (0, 1, 2)  # robust roots whose structures seed the search
KKT_TOL = 1e-7
ACTIVE_RTOL = 1e-6  # a band sample within this of its limit is active
GAP_RTOL = 1e-6
POLYGON = 24  # sides of the polygon inscribed in each sample's disc (LP bound)
LP_PIECES = 800
LP_RTOL = 1e-7  # t_f within this fraction above the LP bound is within it
LP_TIME_RTOL = 1e-9  # the search for the grid's least time stops on a bracket this narrow
ITP_K1 = 0.2  # ITP's pull towards the midpoint, times the first bracket's width (Oliveira & Takahashi 2020)
ITP_N0 = 1  # LP solves ITP may spend beyond bisection's


@dataclass(frozen=True)
class Check:
    """The exact (response.py) vibration of a schedule over the requested band."""

    worst: float  # max over modes and the continuous band of A / A_bb
    at: tuple[int, float]  # (mode, scale) of the worst
    achieved: tuple[tuple[float, float], ...]  # per constrained mode: largest interval around 1 with vibration <= V


@dataclass(frozen=True)
class Certificate:
    """KKT of the sampled problem plus the LP bound (see module docstring)."""

    certified: bool
    stationarity: float  # |grad t_f + J^T mu| at the best multipliers with mu >= 0 (NNLS)
    min_multiplier: float  # least multiplier of an active inequality (>= 0 at a KKT point)
    active: int  # active band samples
    lp: "LPBound"
    lp_within: bool
    reason: str

    def as_dict(self) -> dict:
        return {"kind": "kkt+lp", "certified": self.certified, "stationarity": self.stationarity,
                "min_multiplier": self.min_multiplier, "active": self.active, "lp_tf": self.lp.tf,
                "lp_within": self.lp_within, "reason": self.reason}


def _mode_plant(plant: Plant, mode: int, scale: float) -> Plant:
    return from_modal(plant.rigid_gain, [plant.omega[mode] * scale], [plant.flex_gain[mode]], plant.rigid_target,
                      zeta=[plant.zeta[mode]])


def _moment_sq(plant: Plant, mode: int, scale: float, levels, x):
    """|Z|^2 of one mode at one scale for the Structure `levels` with edge times x (SX or numbers)."""
    single = _mode_plant(plant, mode, scale)
    st = Structure(plant=single, orders=(0,), modes=(0,), levels=levels)
    g = st.constraint_expr(x, st.params())
    return g[2] ** 2 + g[3] ** 2


def _reference_sq(plant: Plant, actuator: str, mode: int, scale: float) -> float:
    bb = shapers.rigid_bang_bang(plant, actuator)
    levels = tuple(tuple(float(v) for v in row) for row in bb.levels)
    return float(_moment_sq(plant, mode, scale, levels, ca.DM(bb.times[1:])))


class _Sampled:
    """The NLP of one structure on one set of band samples [(mode, scale)]."""

    def __init__(self, plant: Plant, actuator: str, levels, samples, limit: float):
        n = len(levels) - 1
        x = ca.SX.sym("x", n)
        rigid = Structure(plant=plant, orders=(0,) * plant.n_flex, modes=(), levels=levels)
        self.g_eq = rigid.constraint_expr(x, rigid.params())
        bound = limit * (1 - DESIGN_MARGIN)
        self.g_in = ca.vertcat(*[_moment_sq(plant, i, r, levels, x) / _reference_sq(plant, actuator, i, r) - bound**2
                                 for i, r in samples])
        gaps = ca.vertcat(x[0], x[1:] - x[:-1])
        self.n = n
        g = ca.vertcat(self.g_eq, self.g_in, gaps)
        self.n_eq, self.n_in = int(self.g_eq.numel()), int(self.g_in.numel())
        self.g_fun = ca.Function("g", [x], [g])
        self.jac_fun = ca.Function("J", [x], [ca.jacobian(g, x)])
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-12,
                "ipopt.max_iter": 500, "ipopt.sb": "yes"}
        self.solver = ca.nlpsol("si", "ipopt", {"x": x, "f": x[n - 1], "g": g}, opts)
        self.lbg = np.concatenate([np.zeros(self.n_eq), np.full(self.n_in, -np.inf), np.zeros(n)])
        self.ubg = np.concatenate([np.zeros(self.n_eq), np.zeros(self.n_in), np.full(n, np.inf)])

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray | None, bool]:
        """(x, collapsed): x None when IPOPT found no feasible point; collapsed when an interval shrank to nothing."""
        sol = self.solver(x0=x0, lbg=self.lbg, ubg=self.ubg)
        x = np.array(sol["x"]).ravel()
        g = np.array(self.g_fun(x)).ravel()
        feasible = np.max(np.abs(g[: self.n_eq])) <= 1e-10 and np.max(g[self.n_eq : self.n_eq + self.n_in]) <= 1e-10
        collapsed = np.min(np.diff(np.concatenate([[0.0], x]))) <= GAP_RTOL * x[-1]
        return (x if feasible else None), bool(collapsed)

    def kkt(self, x: np.ndarray) -> tuple[float, float, int]:
        """(stationarity, least active multiplier, active samples) at x, by NNLS on the active inequalities."""
        g = np.array(self.g_fun(x)).ravel()
        jac = np.array(self.jac_fun(x))
        ineq = g[self.n_eq : self.n_eq + self.n_in]
        active = np.flatnonzero(ineq >= -ACTIVE_RTOL)
        grad = np.zeros(self.n)
        grad[-1] = 1.0
        eq_rows = jac[: self.n_eq]
        in_rows = jac[self.n_eq + active]
        # grad + eq^T lam + in^T mu = 0, mu >= 0: lam free (split into two non-negative parts).
        a = np.vstack([eq_rows, -eq_rows, in_rows]).T
        mu, res = scipy.optimize.nnls(a, -grad)
        return float(res), float(np.min(mu[2 * self.n_eq :], initial=np.inf)), int(active.size)


def ratio(plant: Plant, actuator: str, mode: int, times, levels, scales) -> np.ndarray:
    """Exact vibration A / A_bb of one mode at the given frequency scales (response.py via shapers)."""
    return shapers.vibration_ratio(_mode_plant(plant, mode, 1.0), actuator, times, levels, scales)


def check(plant: Plant, actuator: str, modes, band, limit: float, times, levels
          ) -> tuple[Check, list[tuple[int, float]]]:
    """The worst vibration on the continuous band, and the local maxima above the limit.

    A dense grid finds every hump; each is maximised between its grid
    neighbours (bounded Brent), so a peak between samples is found, not missed.
    """
    worst, at, over, achieved = -np.inf, (modes[0], 1.0), [], []
    for i in modes:
        lo, hi = band[i]
        grid = np.linspace(lo, hi, DENSE + 1)
        v = ratio(plant, actuator, i, times, levels, grid)
        if not np.all(np.isfinite(v)):
            r = float(grid[np.flatnonzero(~np.isfinite(v))[0]])
            raise SpecError(f"robustness.band[{i}]" if len(set(band)) > 1 else "robustness.band",
                            f"the unshaped bang-bang leaves no vibration in flexible mode {i + 1} at scale {r:.4g}, "
                            "where the vibration ratio is undefined: narrow the band")
        peaks = [k for k in range(v.size) if (k == 0 or v[k] >= v[k - 1]) and (k == v.size - 1 or v[k] >= v[k + 1])]
        for k in peaks:
            a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
            res = scipy.optimize.minimize_scalar(lambda r: -ratio(plant, actuator, i, times, levels, [r])[0],
                                                 bounds=(a, b), method="bounded", options={"xatol": 1e-12})
            r, val = (float(res.x), -float(res.fun)) if -res.fun > v[k] else (float(grid[k]), float(v[k]))
            if val > worst:
                worst, at = val, (i, r)
            if val > limit * (1 - DESIGN_MARGIN / 2):
                over.append((i, r))
        b = shapers.insensitivity(_mode_plant(plant, i, 1.0), actuator, times, levels, limit)
        achieved.append((b.low, b.high))
    return Check(float(worst), at, tuple(achieved)), over


def _seeds(spec) -> list[tuple[np.ndarray, tuple]]:
    """(edge times, levels) of the robust roots of orders 0, 1, 2: each seeds its switch structure.

    Two-sided, a bang-bang with the root's switch count; one-sided pair, the
    root's pulse train (both jets' pulses, overlaps included).
    """
    seeds = []
    for r in ORDERS:
        problem = make_problem(spec.plant, spec.actuator, (r,) * spec.plant.n_flex, None)
        roots, _ = paper_roots(spec, problem, bounds_of(spec.actuator))
        if roots.x:
            times, levels = problem.edges(roots.x[0])
            seeds.append((np.asarray(times, dtype=float), tuple(tuple(float(v) for v in row) for row in levels)))
    return seeds


@dataclass(frozen=True)
class Result:
    times: np.ndarray
    levels: np.ndarray
    x: np.ndarray
    samples: tuple[tuple[int, float], ...]
    check: Check
    certificate: Certificate
    rounds: int
    candidates: tuple[float, ...]  # t_f of each seed's final schedule that held the band


def solve(spec, modes) -> Result:
    """The least-t_f schedule meeting the band on the continuous band; NoSolution if none does.

    The robust roots' structures are tried first. When none holds the band, or
    the best is slower than the LP bound at its samples (a grid input is
    faster, so a faster structure exists), the structure the LP's switching
    function shows is refined too, and the faster of the two kept.
    """
    plant, band, limit = spec.plant, spec.band, spec.max_vibration
    best, tfs = None, []

    def keep_faster(seed) -> bool:
        """Refine from seed (edge times, levels); True when that is the fastest table so far."""
        nonlocal best
        found = _refine(plant, spec.actuator, modes, band, limit, *seed)
        if found is None:
            return False
        tfs.append(float(found[1][-1]))
        if best is None or found[1][-1] < best[1][-1]:
            best = found
            return True
        return False

    seeds = _seeds(spec)
    for seed in seeds:
        keep_faster(seed)
    cert = None if best is None else _certify(spec, modes, *best[:3])
    if cert is None or not cert.lp_within:
        if cert is None:
            rigid = float(shapers.rigid_bang_bang(plant, spec.actuator).tf)
            guess = max((float(t[-1]) for t, _ in seeds), default=rigid)
            lp = least_time_bound(plant, spec.actuator, _initial_samples(modes, band), limit, guess)
        else:
            lp = cert.lp
        if lp.grid is not None and keep_faster(lp_seed(plant, spec.actuator, lp)):
            cert = _certify(spec, modes, *best[:3])
    if best is None:
        raise NoSolution(f"robustness.band: no schedule within the search ({len(ORDERS)} robust structures and the "
                         f"LP bound's, {MAX_ROUNDS} band refinements) keeps the vibration <= {limit:g} on the band")
    problem, x, samples, chk, rounds = best
    times, levels = problem.edges(x)
    return Result(times, levels, x, tuple(samples), chk, cert, rounds, tuple(sorted(tfs)))


def lp_seed(plant: Plant, actuator: str, lp: LPBound) -> tuple[np.ndarray, tuple]:
    """(edge times, levels) of the structure the LP bound's switching function shows (structure.from_bound)."""
    sp = _sample_plant(plant, lp.samples)
    k = sp.n_flex
    problem, x = structure.from_bound(sp, tuple(range(k)), (0,) * k, bounds_of(actuator), lp.grid)
    return np.concatenate([[0.0], x]), problem.levels


def _initial_samples(modes, band) -> list[tuple[int, float]]:
    """SAMPLES even scales on each constrained mode's band, ends included, and the nominal frequency."""
    samples = [(i, float(r)) for i in modes for r in np.linspace(band[i][0], band[i][1], SAMPLES)]
    return samples + [(i, 1.0) for i in modes]


def _refine(plant, actuator, modes, band, limit, seed_times, seed_levels):
    """Solve on the samples, check the continuous band, add the peaks over the limit, repeat.

    An interval the solve shrinks to nothing is a pulse the structure should
    not have: it is dropped (structure.without_shortest) and the smaller
    structure solved from there, which does not count as a round.
    """
    problem = Structure(plant=plant, orders=(0,) * plant.n_flex, modes=(), levels=seed_levels)
    samples = _initial_samples(modes, band)
    x, rounds = seed_times[1:], 0
    while rounds < MAX_ROUNDS:
        x, collapsed = _Sampled(plant, actuator, problem.levels, samples, limit).solve(x)
        if x is None:
            return None
        if collapsed:
            smaller = structure.without_shortest(problem, x)
            if smaller is None:
                return None
            problem, x = smaller
            continue
        rounds += 1
        times, lv = problem.edges(x)
        chk, over = check(plant, actuator, modes, band, limit, times, lv)
        if chk.worst <= limit:
            return problem, x, samples, chk, rounds
        samples += over
    return None


def _certify(spec, modes, problem, x, samples) -> Certificate:
    times, _ = problem.edges(x)
    nlp = _Sampled(spec.plant, spec.actuator, problem.levels, samples, spec.max_vibration)
    stationarity, min_mu, active = nlp.kkt(x)
    lp = least_time_bound(spec.plant, spec.actuator, samples, spec.max_vibration, float(times[-1]))
    within = float(times[-1]) <= lp.tf * (1 + LP_RTOL)
    kkt_ok = stationarity <= KKT_TOL and min_mu >= -KKT_TOL
    ok = kkt_ok and within
    if ok:
        reason = (f"KKT point of the sampled problem ({active} active band samples, multipliers >= 0) and no "
                  f"slower than the LP bound; the band holds on the continuous band (exact response)")
    elif not kkt_ok:
        reason = f"not a KKT point of the sampled problem (stationarity {stationarity:.2e}, least multiplier {min_mu:.2e})"
    else:
        reason = f"a grid input is faster: LP bound {lp.tf:.6f} s"
    return Certificate(ok, stationarity, min_mu, active, lp, within, reason)


# ------------------------------------------------------------------ LP bound


def _sample_plant(plant: Plant, samples) -> Plant:
    """One modal plant whose flexible modes are the sampled (mode, scale) copies."""
    return from_modal(plant.rigid_gain, [plant.omega[i] * r for i, r in samples],
                      [plant.flex_gain[i] for i, _ in samples], plant.rigid_target,
                      zeta=[plant.zeta[i] for i, _ in samples])


def _lp_solve(sp: Plant, bounds, refs, limit: float, tf: float, pieces: int) -> lpbound.GridInput | None:
    """max alpha: a grid input reaches alpha times the move at rest, each sample's |w| in alpha V A_bb's polygon.

    The unknowns are every input's level on every piece (piece-major), each in
    its input's bounds, and alpha. Every constraint is a functional c of the
    state at t_f, so the LP's duals combine into one costate sum_r y_r c_r
    whose switching function shows the structure of the grid's least-time
    input (structure.from_bound). None when HiGHS solves nothing.
    """
    k = sp.n_flex
    phi = lpbound.piece_responses(sp, tuple(range(k)), (0,) * k, tf, pieces)  # (pieces, states, inputs)
    a = phi.transpose(1, 0, 2).reshape(phi.shape[1], -1)  # (states, pieces * inputs)
    n = a.shape[0]
    sigma = sp.zeta * sp.omega
    wd = sp.omega * np.sqrt(1 - sp.zeta**2)
    theta = 2 * np.pi * np.arange(POLYGON) / POLYGON
    funcs, caps = [], []
    for j in range(k):
        # w = y + i q, q = (v + sigma y) / w_d: the free response's complex amplitude.
        y, q = np.zeros(n), np.zeros(n)
        y[2 + 2 * j] = 1.0
        q[2 + 2 * j], q[3 + 2 * j] = sigma[j] / wd[j], 1.0 / wd[j]
        scale = max(float(np.max(np.abs(y @ a))), float(np.max(np.abs(q @ a))), 1e-300)
        for th in theta:
            funcs.append((np.cos(th) * y + np.sin(th) * q) / scale)
            caps.append(limit * refs[j] * np.cos(np.pi / POLYGON) / scale)
    target = sp.rigid_target
    c_in = np.array(funcs)
    c_eq = np.zeros((2, n))
    c_eq[0, 0], c_eq[1, 1] = 1 / abs(target), tf / abs(target)
    a_ub = np.hstack([c_in @ a, -np.array(caps)[:, None]])
    a_eq = np.hstack([c_eq @ a, np.array([[-np.sign(target)], [0.0]])])
    cost = np.zeros(a.shape[1] + 1)
    cost[-1] = -1.0
    res = scipy.optimize.linprog(cost, A_ub=a_ub, b_ub=np.zeros(len(caps)), A_eq=a_eq, b_eq=np.zeros(2),
                                 bounds=list(bounds) * pieces + [(0.0, None)], method="highs")
    if res.status != 0:
        return None
    costate = c_eq.T @ res.eqlin.marginals + c_in.T @ res.ineqlin.marginals
    return lpbound.GridInput(tf=tf, alpha=float(res.x[-1]), u=res.x[:-1].reshape(pieces, -1), costate=costate)


@dataclass(frozen=True)
class LPBound:
    tf: float  # the least grid time found feasible
    infeasible_tf: float  # the largest grid time found infeasible
    solves: int
    samples: tuple[tuple[int, float], ...]  # the band samples (mode, scale) it constrains
    grid: lpbound.GridInput | None  # the LP's solution at tf (None: none found feasible)


def least_time_bound(plant: Plant, actuator: str, samples, limit: float, guess: float,
                     pieces: int = LP_PIECES) -> LPBound:
    """The least grid time with the band constraints at the samples, to a bracket LP_TIME_RTOL wide.

    Below the rigid bang-bang time no input makes the move, so the search
    starts between it and a grid time found feasible above `guess` (none up
    to 10 guess: no bound). It closes on alpha(t_f) = 1 by ITP steps (_itp_time): regula falsi where
    alpha is smooth, never more LP solves than bisection plus one.
    """
    sp = _sample_plant(plant, samples)
    bounds = bounds_of(actuator)
    bb = shapers.rigid_bang_bang(sp, actuator)
    refs = response.residual_amplitude(sp, bb.times, bb.levels)

    def shortfall(tf):
        """(grid, alpha - 1): feasible when >= 0; HiGHS solving nothing counts as alpha 0."""
        grid = _lp_solve(sp, bounds, refs, limit, tf, pieces)
        return grid, (-1.0 if grid is None else grid.alpha - 1.0)

    tries = [guess * (1 + 1e-3)]  # upper ends tried, 5 % apart, up to 10 guess
    while tries[-1] * 1.05 <= 10 * guess:
        tries.append(tries[-1] * 1.05)
    best, f_hi = shortfall(tries[0])
    lo, f_lo, hi, solves = float(bb.tf), None, tries[0], 1  # the rigid time's alpha is not solved for
    if f_hi < 0:
        # alpha grows with t_f: infeasible at the last try, it is at every one; else bisect on the tries
        f_lo, low, high = f_hi, 0, len(tries) - 1
        best, f_hi = shortfall(tries[high])
        solves += 1
        if f_hi < 0:
            return LPBound(np.inf, tries[high], solves, tuple(samples), None)
        while high - low > 1:
            mid = (low + high) // 2
            grid, f = shortfall(tries[mid])
            low, f_lo, high, f_hi, best = (low, f_lo, mid, f, grid) if f >= 0 else (mid, f, high, f_hi, best)
            solves += 1
        lo, hi = tries[low], tries[high]
    eps = 0.5 * LP_TIME_RTOL * lo
    n_max = math.ceil(math.log2(max((hi - lo) / (2 * eps), 1.0))) + ITP_N0
    k1, step = ITP_K1 / (hi - lo), 0
    while hi - lo > LP_TIME_RTOL * hi:
        radius = eps * 2.0 ** (n_max - step) - 0.5 * (hi - lo)
        mid = _itp_time(lo, hi, f_lo, f_hi, radius, k1)
        grid, f = shortfall(mid)
        lo, f_lo, hi, f_hi, best = (lo, f_lo, mid, f, grid) if f >= 0 else (mid, f, hi, f_hi, best)
        solves, step = solves + 1, step + 1
    return LPBound(hi, lo, solves, tuple(samples), best)


def _itp_time(lo: float, hi: float, f_lo: float | None, f_hi: float, radius: float, k1: float) -> float:
    """The next t_f of the ITP method (Oliveira & Takahashi 2020) on f_lo < 0 <= f_hi.

    The regula falsi point, moved towards the midpoint by k1 (hi - lo)^2 so
    the bracket closes from both sides, and kept within `radius` of the
    midpoint so the bracket shrinks at least as fast as bisection's would
    over the whole search. The midpoint while f_lo is unknown.
    """
    mid = 0.5 * (lo + hi)
    if f_lo is None:
        return mid
    falsi = (hi * f_lo - lo * f_hi) / (f_lo - f_hi)
    sign = math.copysign(1.0, mid - falsi)
    delta = k1 * (hi - lo) ** 2
    pulled = falsi + sign * delta if delta <= abs(mid - falsi) else mid
    return pulled if abs(pulled - mid) <= radius else mid - sign * radius
