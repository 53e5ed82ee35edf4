"""Input-shaping baselines: reference t_f, zero/derivative conditions, insensitivity widths.

Expected numbers come from the reference README (t_f) or from closed forms and
brute-force computations written here, not from shapers.py.
"""
import math

import numpy as np
import pytest
import scipy.optimize

from jetshape.model import response, spec
from jetshape.solver import shapers, solve
from jetshape.model.plant import from_modal

from conftest import EXAMPLES

pytestmark = pytest.mark.numerical

V = 0.05
OMEGA = math.sqrt(2.0)


@pytest.fixture(scope="module")
def case1():
    s = spec.load(EXAMPLES / "paper_case1.toml")
    return s, solve.solve(s)


# ------------------------------------------------------- maneuver times


@pytest.mark.parametrize("kind, tf", [("ZV", 5.0499), ("ZVD", 7.2713), ("EI", 7.2713), ("ZVDD", 9.4928)])
def test_shaped_bang_bang_tf_matches_reference(case1, kind, tf):
    s, _ = case1
    e = shapers.shaped_bang_bang(s.plant, s.actuator, kind)
    assert e.tf == pytest.approx(tf, abs=5e-5)


def test_rigid_bang_bang_is_the_rigidized_time_optimum(case1):
    s, _ = case1
    bb = shapers.rigid_bang_bang(s.plant, s.actuator)
    assert bb.tf == pytest.approx(2.828, abs=5e-4)  # reference README, rigidized plant
    assert bb.times[1] == pytest.approx(bb.tf / 2)


def test_eq41_preshaped_time_optimal(case1):
    s, sol = case1
    e = shapers.preshaped(s.plant, sol.times, sol.levels, "ZV")
    assert e.tf == pytest.approx(6.439, abs=5e-4)
    # Eq. (41): unit jumps at the printed times, half jumps at 0, 2.221, 4.218, 6.439.
    jumps = np.diff(np.concatenate([[0.0], e.levels[:, 0]]))
    printed = [(0, 0.5), (1.003, -1), (2.109, 1), (2.221, 0.5), (3.215, -1), (3.224, -1),
               (4.218, 0.5), (4.330, 1), (5.436, -1), (6.439, 0.5)]
    assert len(e.times) == len(printed)
    for (t, j), t_got, j_got in zip(printed, e.times, jumps):
        assert t_got == pytest.approx(t, abs=1.5e-3)
        assert abs(j_got) == pytest.approx(abs(j))  # the sign convention of the printed jumps is u's
    assert set(np.round(np.abs(e.levels[:, 0]), 12)) <= {0.0, 0.5, 1.0}


# --------------------------------------------------- convolution itself


def _level_at(times, levels, t):
    """Piecewise-constant input at t, looked up directly (0 before 0 and after t_f)."""
    if t < 0 or t >= times[-1]:
        return np.zeros(levels.shape[1])
    return levels[np.searchsorted(times, t, side="right") - 1]


@pytest.mark.parametrize("kind", ["ZV", "ZVD", "EI", "ZVDD"])
def test_convolution_is_the_sum_of_shifted_copies(case1, kind):
    s, _ = case1
    bb = shapers.rigid_bang_bang(s.plant, s.actuator)
    imp = shapers.for_plant(s.plant, kind)
    e = shapers.shaped_bang_bang(s.plant, s.actuator, kind)
    rng = np.random.default_rng(1)
    for t in rng.uniform(-0.5, e.tf + 0.5, 400):
        want = sum(a * _level_at(bb.times, bb.levels, t - tj) for tj, a in zip(imp.times, imp.amplitudes))
        assert _level_at(e.times, e.levels, t) == pytest.approx(want, abs=1e-12)
    pos, vel = response.rigid_error(s.plant, e.times, e.levels)
    assert abs(pos) < 1e-12 and abs(vel) < 1e-12


def test_one_sided_pair_shaped_levels_stay_one_sided():
    s = spec.load(EXAMPLES / "paper_case2.toml")
    for kind in shapers.SHAPERS:
        e = shapers.shaped_bang_bang(s.plant, s.actuator, kind)
        assert np.all((e.levels[:, 0] >= 0) & (e.levels[:, 0] <= 1))
        assert np.all((e.levels[:, 1] <= 0) & (e.levels[:, 1] >= -1))
        assert abs(response.rigid_error(s.plant, e.times, e.levels)[0]) < 1e-12


def test_multi_mode_plant_gets_one_shaper_per_mode():
    s = spec.load(EXAMPLES / "chain4_robust.toml")
    for kind, order in [("ZV", 0), ("ZVD", 1)]:
        e = shapers.shaped_bang_bang(s.plant, s.actuator, kind)
        bb = shapers.rigid_bang_bang(s.plant, s.actuator)
        assert e.tf == pytest.approx(bb.tf + (order + 1) * sum(math.pi / w for w in s.plant.omega))
        assert np.all(response.residual_amplitude(s.plant, e.times, e.levels) < 1e-12)


# ------------------------------------- zero and derivative conditions


def _phasor_derivative(imp, omega, k):
    """d^k/dw^k of sum_j A_j e^{i w t_j}, analytically."""
    return np.sum(imp.amplitudes * (1j * imp.times) ** k * np.exp(1j * omega * imp.times))


@pytest.mark.parametrize("kind, order", [("ZV", 0), ("ZVD", 1), ("ZVDD", 2)])
def test_zv_family_residual_and_derivatives_vanish(kind, order):
    imp = shapers.SHAPERS[kind](OMEGA)
    assert imp.amplitudes.sum() == pytest.approx(1.0)
    scale = imp.times[-1]
    for k in range(order + 1):
        assert abs(_phasor_derivative(imp, OMEGA, k)) < 1e-12 * scale**k
    assert abs(_phasor_derivative(imp, OMEGA, order + 1)) > 1e-3 * scale ** (order + 1)


def test_ei_leaves_the_limit_with_zero_slope_at_nominal():
    imp = shapers.ei(OMEGA)
    mag = lambda w: abs(_phasor_derivative(imp, w, 0))  # noqa: E731
    assert mag(OMEGA) == pytest.approx(V, abs=1e-12)
    h = 1e-5
    assert abs(mag(OMEGA + h) - mag(OMEGA - h)) / (2 * h) < 1e-8


@pytest.mark.parametrize("kind", ["ZV", "ZVD", "ZVDD"])
def test_damped_shapers_cancel_a_damped_mode(kind):
    plant = from_modal([1.0], [2.0], [[0.7]], rigid_target=1.0, zeta=[0.1])
    e = shapers.shaped_bang_bang(plant, "two-sided", kind)
    bb = shapers.rigid_bang_bang(plant, "two-sided")
    assert response.residual_amplitude(plant, e.times, e.levels)[0] < 1e-12 * response.residual_amplitude(plant, bb.times, bb.levels)[0] + 1e-15


def _ei_by_singhose_form(zeta, v):
    """The damped EI of the standard definition, solved here apart from shapers.py (omega = 1).

    Singhose, Seering & Singer's percentage vibration of impulses A_j at t_j,
    V(w) = exp(-zeta w t_3) sqrt(C^2 + S^2) with C, S = sum_j A_j exp(zeta w t_j)
    (cos, sin)(w_d t_j), and the EI conditions: V(1) = v at the top of a hump
    (dV^2/dw = 0 there, by a central difference), V = 0 at a frequency either side.
    Unknowns A_1, A_3, t_2, t_3, w_lo, w_hi (A_2 = 1 - A_1 - A_3); Levenberg-Marquardt
    from the undamped closed form, in damping steps of 0.01 (steps of 0.05 already
    land on the zero-vibration root of ZVD at zeta = 0.1).
    """
    def cs(a, t, w, zeta):
        grow = a * np.exp(zeta * w * t)
        wd = w * math.sqrt(1 - zeta * zeta)
        return np.exp(-zeta * w * t[-1]) * np.array([np.sum(grow * np.cos(wd * t)), np.sum(grow * np.sin(wd * t))])

    def unpack(z):
        return np.array([z[0], 1 - z[0] - z[1], z[1]]), np.array([0.0, z[2], z[3]])

    def equations(z, zeta):
        a, t = unpack(z)
        sq = lambda w: float(np.sum(cs(a, t, w, zeta) ** 2))  # noqa: E731
        h = 1e-5
        return [sq(1.0) - v * v, (sq(1 + h) - sq(1 - h)) / (2 * h) * 1e2, *cs(a, t, z[4], zeta),
                *cs(a, t, z[5], zeta)]

    zero = math.acos(-(1 - v) / (1 + v)) / math.pi
    z = [(1 + v) / 4, (1 + v) / 4, math.pi, 2 * math.pi, zero, 2 - zero]
    for step in np.linspace(0.0, zeta, 1 + math.ceil(zeta / 0.01))[1:]:
        sol = scipy.optimize.least_squares(lambda y: equations(y, step), z, method="lm", xtol=1e-15, ftol=1e-15,
                                           gtol=1e-15)
        z = sol.x
    assert np.max(np.abs(sol.fun)) < 1e-10
    return unpack(z)


@pytest.mark.parametrize("zeta", [0.01, 0.02, 0.05, 0.1])
def test_damped_ei_meets_the_standard_definition_solved_independently(zeta):
    amps, times = _ei_by_singhose_form(zeta, V)
    imp = shapers.ei(OMEGA, zeta)
    assert np.allclose(imp.amplitudes, amps, atol=1e-7)
    # The central difference moves the hump's top by O(h^2): times agree to that.
    assert np.allclose(imp.times * OMEGA, times, atol=1e-6)


@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.1, 0.3])
def test_damped_ei_shaped_bang_bang_has_the_ei_curve_by_the_exact_response(zeta):
    """The shaped rigid bang-bang on the damped plant, read off the exact response (response.py), not the
    shaper's equations: V at the nominal frequency at the top of its hump, a zero either side, and at most V
    over the whole band it covers, which ends where the curve reaches V."""
    plant = from_modal([1.0], [OMEGA], [[0.7]], rigid_target=1.0, zeta=[zeta])
    e = shapers.shaped_bang_bang(plant, "two-sided", "EI")
    ratio = lambda r: shapers.vibration_ratio(plant, "two-sided", e.times, e.levels, np.atleast_1d(r))  # noqa: E731
    assert ratio(1.0)[0] == pytest.approx(V, rel=1e-9)
    lo_zero = scipy.optimize.minimize_scalar(lambda r: ratio(r)[0], bounds=(0.6, 1.0), method="bounded",
                                             options={"xatol": 1e-12})
    hi_zero = scipy.optimize.minimize_scalar(lambda r: ratio(r)[0], bounds=(1.0, 1.4), method="bounded",
                                             options={"xatol": 1e-12})
    assert lo_zero.fun < 1e-6 * V and hi_zero.fun < 1e-6 * V
    top = scipy.optimize.minimize_scalar(lambda r: -ratio(r)[0], bounds=(lo_zero.x, hi_zero.x), method="bounded",
                                         options={"xatol": 1e-12})
    assert top.x == pytest.approx(1.0, abs=1e-4) and -top.fun == pytest.approx(V, rel=1e-7)
    band = shapers.insensitivity(plant, "two-sided", e.times, e.levels, V)
    assert band.low < lo_zero.x and band.high > hi_zero.x
    inside = ratio(np.linspace(band.low, band.high, 20001))
    assert np.max(inside) <= V * (1 + 1e-9)
    assert ratio(band.low)[0] == pytest.approx(V, rel=1e-6) and ratio(band.high)[0] == pytest.approx(V, rel=1e-6)


def test_ei_reaches_no_shaper_near_critical_damping():
    with pytest.raises(ValueError, match="zeta = 0.99"):
        shapers.ei(1.0, 0.99)


# ------------------------------------------------ insensitivity widths


def _closed_form_width(kind):
    """Undamped 5 % widths from |S(r)|: ZV |cos(pi r/2)|, ZVD cos^2, ZVDD |cos^3|,
    EI |((1+V) cos(pi r) + 1 - V) / 2| (outer crossings, where it equals +V)."""
    if kind == "EI":
        return 2 * (1 - math.acos((3 * V - 1) / (1 + V)) / math.pi)
    power = {"ZV": 1, "ZVD": 2, "ZVDD": 3}[kind]
    return 2 * (1 - 2 / math.pi * math.acos(V ** (1 / power)))


@pytest.mark.parametrize("kind", ["ZV", "ZVD", "EI", "ZVDD"])
def test_shaper_widths_match_closed_form(case1, kind):
    s, _ = case1
    e = shapers.shaped_bang_bang(s.plant, s.actuator, kind)
    band = shapers.insensitivity(s.plant, s.actuator, e.times, e.levels)
    assert band.width == pytest.approx(_closed_form_width(kind), abs=1e-7)
    assert band.low + band.high == pytest.approx(2.0, abs=1e-7)  # symmetric in r for undamped shapers


def test_zv_width_known_value():
    assert _closed_form_width("ZV") == pytest.approx(0.0636886, abs=1e-6)


def _bang_bang_ratio(times, levels, bb_times, bb_levels, r):
    """Residual ratio of two inputs to one undamped mode at frequency r w, from their jumps.

    A step of height dL at tau leaves the phasor dL e^{i w tau} (over w^2 times the
    gain, which cancels in the ratio), so the residual is |sum dL e^{i w tau}|.
    """
    def mag(t, lv):
        jumps = np.diff(np.concatenate([[0.0], lv[:, 0]]))
        return abs(np.sum(jumps * np.exp(1j * r * OMEGA * t)))

    return mag(times, levels) / mag(bb_times, bb_levels)


def _bisect_band(f, limit=V):
    """Brute force: walk out from 1 in 1e-4 steps, then bisect the crossing."""
    ends = []
    for d in (-1, 1):
        r = 1.0
        while f(r + d * 1e-4) <= limit:
            r += d * 1e-4
        lo, hi = r, r + d * 1e-4
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if f(mid) <= limit else (lo, mid)
        ends.append(lo)
    return ends


@pytest.mark.parametrize("name", ["paper_case1", "paper_case1_robust"])
def test_solver_solution_width_against_brute_force(name):
    s = spec.load(EXAMPLES / f"{name}.toml")
    sol = solve.solve(s)
    bb = shapers.rigid_bang_bang(s.plant, s.actuator)
    low, high = _bisect_band(lambda r: _bang_bang_ratio(sol.times, sol.levels, bb.times, bb.levels, r))
    band = shapers.insensitivity(s.plant, s.actuator, sol.times, sol.levels)
    assert band.low == pytest.approx(low, abs=1e-7)
    assert band.high == pytest.approx(high, abs=1e-7)
    assert band.width > (0.2 if name.endswith("robust") else 0.04)
