"""Input-shaping baselines: reference t_f, zero/derivative conditions, insensitivity widths.

Expected numbers come from the reference README (t_f) or from closed forms and
brute-force computations written here, not from shapers.py.
"""
import math

import numpy as np
import pytest

from jetshape import response, shapers, solve, spec
from jetshape.plant import from_modal

from conftest import EXAMPLES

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


def _ei_curve_fit(zeta, v):
    """Singhose, Seering & Singer's published curve fit of the damped EI shaper (T the period)."""
    a1 = 0.24968 + 0.24961 * v + 0.80008 * zeta + 1.23328 * v * zeta + 0.49599 * zeta**2 + 3.17316 * v * zeta**2
    a3 = 0.25149 + 0.21474 * v - 0.83249 * zeta + 1.41498 * v * zeta + 0.85181 * zeta**2 - 4.90094 * v * zeta**2
    t2 = 0.49990 + 0.46159 * v * zeta + 4.26169 * v * zeta**2 + 1.75345 * v**2 * zeta + 8.57843 * v**2 * zeta**2
    return np.array([a1, 1 - a1 - a3, a3]), np.array([0.0, t2, 1.0])


@pytest.mark.parametrize("zeta", [0.01, 0.02, 0.05, 0.1])
def test_damped_ei_matches_the_published_curve_fit(zeta):
    amps, times = _ei_curve_fit(zeta, 0.05)
    imp = shapers.ei(OMEGA, zeta)
    period = 2 * np.pi / OMEGA
    assert np.allclose(imp.amplitudes, amps, atol=2e-3)
    assert np.allclose(imp.times / period, times, atol=3e-3)


@pytest.mark.parametrize("zeta", [0.02, 0.1, 0.3])
def test_damped_ei_leaves_v_at_the_nominal_frequency_as_a_hump_on_the_damped_plant(zeta):
    """Read off the exact response of the shaped bang-bang, not the shaper's equations."""
    def ratio(w):
        plant = from_modal([1.0], [w], [[0.7]], rigid_target=1.0, zeta=[zeta])
        bb = shapers.rigid_bang_bang(plant, "two-sided")
        e = shapers.convolve(bb.times, bb.levels, shaper)
        return response.residual_amplitude(plant, e.times, e.levels)[0] / response.residual_amplitude(plant, bb.times, bb.levels)[0]

    shaper = shapers.ei(OMEGA, zeta)
    assert ratio(OMEGA) == pytest.approx(V, rel=1e-9)
    assert ratio(OMEGA * 1.01) < V and ratio(OMEGA * 0.99) < V
    dense = [ratio(OMEGA * r) for r in np.linspace(0.7, 1.3, 121)]
    assert min(dense) < 1e-2 * V  # the two zeros either side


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
