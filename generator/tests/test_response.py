"""Exact response against independent computations: scipy's ODE integrator,
analytic formulas, and the paper's case-1 time-optimal schedule solved here."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from jetshape.model import plant as pl
from jetshape.model.response import (
    ModalState,
    final_state,
    physical_state,
    residual_amplitude,
    rigid_error,
    sensitivity_curve,
    state_at,
    stiffness_sensitivity_curve,
)

pytestmark = pytest.mark.numerical

ODE = dict(method="DOP853", rtol=1e-12, atol=1e-14)
TOL = 1e-9  # absolute, on states of order 1


# ------------------------------------------------------------- ODE references


def _integrate_pieces(rhs, n_state, times, levels, t_query):
    """Integrate rhs(x, u) interval by interval (honouring the jumps in u); state at t_query.

    t_query must lie in [0, times[-1] + tail]; after t_f the input is 0.
    """
    t_query = np.asarray(t_query, dtype=float)
    out = np.full((t_query.shape[0], n_state), np.nan)
    out[t_query <= 0] = 0.0
    x = np.zeros(n_state)
    t_end = max(float(times[-1]), float(np.max(t_query)))
    bounds = list(times) + ([t_end] if t_end > times[-1] else [])
    for e in range(len(bounds) - 1):
        a, b = bounds[e], bounds[e + 1]
        u = levels[e] if e < len(levels) else np.zeros(levels.shape[1])
        inside = (t_query > a) & (t_query <= b)
        sol = solve_ivp(lambda _t, s: rhs(s, u), (a, b), x, t_eval=np.sort(np.unique(np.r_[t_query[inside], b])), **ODE)
        assert sol.success
        for i in np.flatnonzero(inside):
            out[i] = sol.y[:, np.searchsorted(sol.t, t_query[i])]
        x = sol.y[:, -1]
    return out


def modal_ode(plant, times, levels, t_query):
    """[p, p', y (n), y' (n)] from the modal equations, integrated numerically."""
    n = plant.n_flex
    w, z = plant.omega, plant.zeta

    def rhs(s, u):
        y, v = s[2 : 2 + n], s[2 + n :]
        acc = plant.flex_gain @ u - 2 * z * w * v - w**2 * y
        return np.r_[s[1], plant.rigid_gain @ u, v, acc]

    return _integrate_pieces(rhs, 2 + 2 * n, times, np.asarray(levels, float), t_query)


def physical_ode(masses, springs, bodies, times, levels, t_query):
    """[x, x'] of the undamped chain M x'' + K x = G u, integrated numerically."""
    m, k = pl.chain_matrices(masses, springs)
    nb = len(masses)
    g = np.zeros((nb, len(bodies)))
    for col, body in enumerate(bodies):
        g[body, col] = 1.0
    m_inv = np.linalg.inv(m)

    def rhs(s, u):
        return np.r_[s[nb:], m_inv @ (g @ u - k @ s[:nb])]

    return _integrate_pieces(rhs, 2 * nb, times, np.asarray(levels, float), t_query)


def as_vector(st: ModalState):
    return np.column_stack([np.atleast_1d(st.rigid_position), np.atleast_1d(st.rigid_velocity),
                            np.atleast_2d(st.y), np.atleast_2d(st.y_dot)])


def query_times(times, tail=2.0):
    """Times inside intervals, exactly at every edge, and after t_f."""
    mids = 0.5 * (times[1:] + times[:-1])
    return np.unique(np.r_[times, mids, times[-1] + np.linspace(0.1, tail, 4)])


# ------------------------------------------------------------------ fixtures


def paper_plant():
    return pl.from_chain([1.0, 1.0], [1.0], [0], [1.0, 1.0])


def paper_case1_switches():
    """Eq. (27) of the paper solved here: t1, t2 with t3 = 2 t2 - t1, t_f = 2 t2."""
    w = np.sqrt(2.0)

    def eqs(x):
        t1, t2 = x
        return [2 + 2 * t1**2 + t2**2 - 4 * t1 * t2, 1 - 2 * np.cos(w * (t2 - t1)) + np.cos(w * t2)]

    t1, t2 = fsolve(eqs, [1.0, 2.1], xtol=1e-13)
    assert np.max(np.abs(eqs([t1, t2]))) < 1e-13
    return np.array([0.0, t1, t2, 2 * t2 - t1, 2 * t2])


def bang_bang(times):
    return np.array([[1.0], [-1.0], [1.0], [-1.0], [0.0]])


CHAIN4 = dict(masses=[1.0, 2.0, 0.5, 1.5], springs=[1.0, 3.0, 0.7], bodies=[0, 3])
CHAIN4_TIMES = np.array([0.0, 0.4, 1.1, 1.7, 2.6, 3.0, 3.9, 4.5])
CHAIN4_LEVELS = np.array([[1, 0], [0, -1], [1, -1], [0, 0], [1, 0], [0, -1], [1, -1], [0, 0]], float)


def chain4_plant():
    return pl.from_chain(CHAIN4["masses"], CHAIN4["springs"], CHAIN4["bodies"], [1.0] * 4)


def damped_modal_plant():
    return pl.from_modal([0.7, -0.3], [0.9, 2.5], [[0.5, 0.2], [-0.4, 1.1]], 1.0, zeta=[0.02, 0.1])


def random_case(seed):
    rng = np.random.default_rng(seed)
    n_flex, n_in = int(rng.integers(1, 5)), int(rng.integers(1, 3))
    omega = rng.uniform(0.2, 6.0, n_flex)
    zeta = np.where(rng.random(n_flex) < 0.5, 0.0, rng.uniform(0.0, 0.3, n_flex))
    plant = pl.from_modal(rng.normal(size=n_in), omega, rng.normal(size=(n_flex, n_in)), 1.0, zeta=zeta)
    n_edges = int(rng.integers(2, 12))
    times = np.r_[0.0, np.cumsum(rng.uniform(0.05, 1.5, n_edges - 1))]
    levels = rng.uniform(-1, 1, (n_edges, n_in))
    levels[-1] = 0.0
    return plant, times, levels


# ------------------------------------------------------------ ODE agreement


def test_paper_plant_matches_ode():
    p = paper_plant()
    times = paper_case1_switches()
    levels = bang_bang(times)
    tq = query_times(times)
    st = state_at(p, times, levels, tq)
    np.testing.assert_allclose(as_vector(st), modal_ode(p, times, levels, tq), rtol=0, atol=TOL)
    x, xd = physical_state(p, st)
    ref = physical_ode([1.0, 1.0], [1.0], [0], times, levels, tq)
    np.testing.assert_allclose(np.column_stack([x, xd]), ref, rtol=0, atol=TOL)


def test_four_body_chain_two_one_sided_inputs_matches_ode():
    p = chain4_plant()
    assert p.n_flex == 3 and p.n_inputs == 2
    tq = query_times(CHAIN4_TIMES, tail=3.0)
    st = state_at(p, CHAIN4_TIMES, CHAIN4_LEVELS, tq)
    np.testing.assert_allclose(as_vector(st), modal_ode(p, CHAIN4_TIMES, CHAIN4_LEVELS, tq), rtol=0, atol=TOL)
    x, xd = physical_state(p, st)
    ref = physical_ode(**CHAIN4, times=CHAIN4_TIMES, levels=CHAIN4_LEVELS, t_query=tq)
    np.testing.assert_allclose(np.column_stack([x, xd]), ref, rtol=0, atol=TOL)


def test_damped_modal_plant_matches_ode():
    p = damped_modal_plant()
    times = np.array([0.0, 0.8, 1.5, 3.2, 4.0])
    levels = np.array([[1, 0], [0, -1], [1, -1], [-1, 0.5], [0, 0]], float)
    tq = query_times(times, tail=6.0)
    st = state_at(p, times, levels, tq)
    np.testing.assert_allclose(as_vector(st), modal_ode(p, times, levels, tq), rtol=0, atol=TOL)


@pytest.mark.parametrize("seed", range(8))
def test_random_plants_match_ode(seed):
    p, times, levels = random_case(seed)
    tq = query_times(times)
    st = state_at(p, times, levels, tq)
    ref = modal_ode(p, times, levels, tq)
    scale = max(1.0, float(np.max(np.abs(ref))))
    np.testing.assert_allclose(as_vector(st), ref, rtol=0, atol=TOL * scale)


def test_scalar_before_zero_and_vector_forms_agree():
    p = damped_modal_plant()
    times = np.array([0.0, 0.8, 1.5, 4.0])
    levels = np.array([[1, 0], [0, -1], [1, -1], [0, 0]], float)
    tq = np.array([-3.0, -1e-9, 0.0, 0.8, 1.0, 4.0, 9.0])
    vec = state_at(p, times, levels, tq)
    for i, t in enumerate(tq):
        s = state_at(p, times, levels, t)
        assert isinstance(s.rigid_position, float) and s.y.shape == (2,)
        np.testing.assert_array_equal(as_vector(s)[0], as_vector(vec)[i])
    np.testing.assert_array_equal(as_vector(vec)[:3], 0.0)  # at rest until the input starts
    fs = final_state(p, times, levels)
    np.testing.assert_array_equal(as_vector(fs), as_vector(state_at(p, times, levels, 4.0)))


# ------------------------------------------------------------ analytic checks


def test_rigid_mode_under_paper_bang_bang_is_analytic():
    p = paper_plant()
    times = paper_case1_switches()
    np.testing.assert_allclose(times[1:], [1.003, 2.109, 3.215, 4.218], atol=6e-4)
    b = np.array([1.0, -2.0, 2.0, -2.0, 1.0])  # jumps of u at each edge
    phi = 1.0 / np.sqrt(2.0)  # rigid gain of the equal-mass chain, input at body 0
    assert p.rigid_gain[0] == pytest.approx(phi, abs=1e-15)
    tq = np.linspace(-0.5, times[-1] + 1.0, 57)
    lag = np.clip(tq[:, None] - times[None, :], 0.0, None)
    y0 = phi / 2 * np.sum(b * lag**2, axis=1)
    y0_dot = phi * np.sum(b * lag, axis=1)
    st = state_at(p, times, bang_bang(times), tq)
    np.testing.assert_allclose(st.rigid_position, y0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(st.rigid_velocity, y0_dot, rtol=0, atol=1e-12)


def test_paper_case1_ends_at_target_at_rest():
    p = paper_plant()
    times = paper_case1_switches()
    levels = bang_bang(times)
    x, xd = physical_state(p, final_state(p, times, levels))
    np.testing.assert_allclose(x, [1.0, 1.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(xd, [0.0, 0.0], rtol=0, atol=1e-9)
    assert np.all(residual_amplitude(p, times, levels) <= 1e-9)
    pos_err, vel = rigid_error(p, times, levels)
    assert abs(pos_err) <= 1e-9 and abs(vel) <= 1e-9
    # After t_f nothing moves any more.
    x_late, xd_late = physical_state(p, state_at(p, times, levels, times[-1] + 50.0))
    np.testing.assert_allclose(x_late, [1.0, 1.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(xd_late, 0.0, rtol=0, atol=1e-9)


@pytest.mark.parametrize("width", [1e-7, 0.3, 1.0, 2.7])
def test_single_pulse_residual_amplitude(width):
    omega = np.array([0.5, np.sqrt(2.0), 7.0])
    gain = np.array([[0.8], [-1.3], [0.4]])
    p = pl.from_modal([1.0], omega, gain, 1.0)
    amp = residual_amplitude(p, [0.0, width, 5.0], [[1.0], [0.0], [0.0]])
    expected = np.abs(2 * gain[:, 0] / omega**2 * np.sin(omega * width / 2))
    np.testing.assert_allclose(amp, expected, rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("h", [1e-7, 1e-3, 0.9])
def test_short_pulse_position_keeps_full_relative_accuracy(h):
    """y(h) = (b/w^2)(1 - cos w h) from rest; for tiny w h the naive 1 - cos loses every digit."""
    omega = np.array([0.5, 7.0])
    gain = np.array([[0.8], [-1.3]])
    p = pl.from_modal([1.0], omega, gain, 1.0)
    y = state_at(p, [0.0, 2.0], [[1.0], [0.0]], h).y
    expected = gain[:, 0] / omega**2 * 2 * np.sin(omega * h / 2) ** 2
    np.testing.assert_allclose(y, expected, rtol=1e-12, atol=0)
    # ... and it is b h^2 / 2 to leading order (an independent series check).
    if h < 1e-6:
        np.testing.assert_allclose(y, gain[:, 0] * h**2 / 2, rtol=1e-10, atol=0)


def test_undamped_residual_amplitude_is_sqrt_y2_plus_ydot_over_w2():
    p, times, levels = random_case(3)
    p = pl.from_modal(p.rigid_gain, p.omega, p.flex_gain, 1.0)  # undamped copy
    ref = modal_ode(p, times, levels, [times[-1]])[0]
    n = p.n_flex
    expected = np.hypot(ref[2 : 2 + n], ref[2 + n :] / p.omega)
    np.testing.assert_allclose(residual_amplitude(p, times, levels), expected, rtol=0, atol=TOL)


def test_damped_residual_amplitude_is_envelope_of_free_response():
    """A with y(t_f + tau) = A e^{-zeta w tau} cos(wd tau - phase): read it off the ODE
    at tau = 0 and a quarter damped period later."""
    p = damped_modal_plant()
    times = np.array([0.0, 0.8, 1.5, 3.2, 4.0])
    levels = np.array([[1, 0], [0, -1], [1, -1], [-1, 0.5], [0, 0]], float)
    amp = residual_amplitude(p, times, levels)
    for i, (w, z) in enumerate(zip(p.omega, p.zeta)):
        wd = w * np.sqrt(1 - z * z)
        quarter = np.pi / (2 * wd)
        ref = modal_ode(p, times, levels, [times[-1], times[-1] + quarter])
        a_cos = ref[0, 2 + i]
        a_sin = ref[1, 2 + i] * np.exp(z * w * quarter)
        assert amp[i] == pytest.approx(np.hypot(a_cos, a_sin), abs=TOL)


# ---------------------------------------------------------- sensitivity curves


def test_sensitivity_curve_matches_scaled_plants():
    p = chain4_plant()
    scales = np.array([0.5, 0.9, 1.0, 1.1, 1.7])
    curve = sensitivity_curve(p, CHAIN4_TIMES, CHAIN4_LEVELS, scales)
    assert curve.shape == (5, 3)
    np.testing.assert_allclose(curve[2], residual_amplitude(p, CHAIN4_TIMES, CHAIN4_LEVELS), rtol=1e-14, atol=1e-15)
    for row, s in zip(curve, scales):
        direct = residual_amplitude(p.with_frequency_scale(s), CHAIN4_TIMES, CHAIN4_LEVELS)
        np.testing.assert_allclose(row, direct, rtol=1e-13, atol=1e-15)


def test_sensitivity_curve_damped_matches_ode():
    p = damped_modal_plant()
    times = np.array([0.0, 0.8, 1.5, 3.2, 4.0])
    levels = np.array([[1, 0], [0, -1], [1, -1], [-1, 0.5], [0, 0]], float)
    curve = sensitivity_curve(p, times, levels, [0.8, 1.3])
    for row, s in zip(curve, [0.8, 1.3]):
        ps = p.with_frequency_scale(s)
        ref = modal_ode(ps, times, levels, [times[-1]])[0]
        sigma, wd = ps.zeta * ps.omega, ps.omega * np.sqrt(1 - ps.zeta**2)
        expected = np.hypot(ref[2:4], (ref[4:6] + sigma * ref[2:4]) / wd)
        np.testing.assert_allclose(row, expected, rtol=0, atol=TOL)


def test_stiffness_curve_is_frequency_curve_at_sqrt_scale():
    p = paper_plant()
    times = paper_case1_switches()
    levels = bang_bang(times)
    s = np.array([0.5, 1.0, 1.44, 2.0])
    np.testing.assert_allclose(
        stiffness_sensitivity_curve(p, times, levels, s),
        sensitivity_curve(p, times, levels, np.sqrt(s)),
        rtol=1e-14,
        atol=1e-15,
    )
    # Independently: the chain with its spring actually stiffened by 1.44, via its own eigen-analysis.
    stiff = pl.from_chain([1.0, 1.0], [1.44], [0], [1.0, 1.0])
    np.testing.assert_allclose(
        stiffness_sensitivity_curve(p, times, levels, [1.44])[0],
        residual_amplitude(stiff, times, levels),
        rtol=1e-12,
        atol=1e-15,
    )
    # The time-optimal schedule is not robust: off-nominal stiffness leaves vibration.
    assert stiffness_sensitivity_curve(p, times, levels, [0.5])[0, 0] > 1e-2


def test_stiffness_curve_rejects_modal_plant():
    p = damped_modal_plant()
    with pytest.raises(ValueError, match="physical plant"):
        stiffness_sensitivity_curve(p, [0.0, 1.0], [[1.0, 0.0], [0.0, 0.0]], [1.0])
    with pytest.raises(ValueError, match="physical plant"):
        physical_state(p, final_state(p, [0.0, 1.0], [[1.0, 0.0], [0.0, 0.0]]))


# ----------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "times, levels",
    [
        ([0.0, 1.0, 1.0], [[1.0], [0.0], [0.0]]),  # not strictly increasing
        ([0.5, 1.0], [[1.0], [0.0]]),  # does not start at 0
        ([0.0, 1.0], [[1.0], [1.0]]),  # last edge not off
        ([0.0, 1.0], [[1.0, 0.0], [0.0, 0.0]]),  # wrong number of inputs
    ],
)
def test_bad_edges_raise(times, levels):
    with pytest.raises(ValueError):
        residual_amplitude(paper_plant(), times, levels)


def test_overdamped_mode_is_refused_clearly():
    p = pl.from_modal([1.0], [1.0], [[1.0]], 1.0, zeta=[1.0])
    with pytest.raises(NotImplementedError, match="zeta"):
        residual_amplitude(p, [0.0, 1.0], [[1.0], [0.0]])
