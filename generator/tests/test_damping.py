"""Damped modes: solved, certified, bounded; checked against an ODE integrator and closed forms.

The physical chain M x'' + C x' + K x = G u is integrated by scipy's solve_ivp
with C built here from the test's own eigen-decomposition (modal damping
C = M V diag(2 zeta w) V^T M), so nothing of jetshape's modal form is reused.
"""
import dataclasses
import json
import math
import tomllib

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from jetshape import cli
from jetshape.onboard import resolve_system
from jetshape.solver import solve
from jetshape.model import spec as spec_mod
from jetshape.model.problem import Structure

from conftest import EXAMPLES

pytestmark = pytest.mark.numerical

ZETA = 0.02
PAPER = ["paper_case1", "paper_case1_robust", "paper_case2", "paper_case2_robust"]


def _damped_doc(name, zeta=ZETA):
    doc = tomllib.loads((EXAMPLES / f"{name}.toml").read_text())
    doc["plant"]["zeta"] = [zeta] * (len(doc["plant"]["masses"]) - 1)
    return doc


@pytest.fixture(scope="module")
def damped():
    """Every paper case with zeta = 0.02 on its mode, solved once."""
    out = {}
    for name in PAPER:
        s = spec_mod.parse(_damped_doc(name))
        out[name] = (s, solve.solve(s))
    return out


def _chain(doc, stiffness_scale=1.0):
    """(M, C, K, G, x_f) of a chain spec, C the modal damping of zeta at the scaled frequencies."""
    masses = np.array(doc["plant"]["masses"], dtype=float)
    springs = np.array(doc["plant"]["springs"], dtype=float) * stiffness_scale
    n = masses.size
    m = np.diag(masses)
    k = np.zeros((n, n))
    for i, s in enumerate(springs):
        k[i : i + 2, i : i + 2] += s * np.array([[1.0, -1.0], [-1.0, 1.0]])
    lam, v = scipy.linalg.eigh(k, m)
    w = np.sqrt(np.clip(lam, 0.0, None))
    zeta = np.array([0.0] + list(doc["plant"]["zeta"]))
    c = m @ v @ np.diag(2 * zeta * w) @ v.T @ m
    act = doc["actuator"]
    bodies = [act["body"]] if "body" in act else act["bodies"]
    g = np.zeros((n, len(bodies)))
    for col, b in enumerate(bodies):
        g[b - 1, col] = 1.0
    return m, c, k, g, np.array(doc["maneuver"]["final_position"], dtype=float), v


def _ode_final(doc, times, levels, stiffness_scale=1.0):
    """(x(t_f), x'(t_f), modal eigenvectors) by solve_ivp, interval by interval."""
    m, c, k, g, _, v = _chain(doc, stiffness_scale)
    n = m.shape[0]
    minv = np.linalg.inv(m)
    state = np.zeros(2 * n)
    for e in range(len(times) - 1):
        force = g @ levels[e]

        def rhs(_t, z, force=force):
            x, xd = z[:n], z[n:]
            return np.concatenate([xd, minv @ (force - c @ xd - k @ x)])

        sol = scipy.integrate.solve_ivp(rhs, (times[e], times[e + 1]), state, method="DOP853", rtol=1e-12, atol=1e-14)
        state = sol.y[:, -1]
    return state[:n], state[n:], v


@pytest.mark.parametrize("name", PAPER)
def test_damped_paper_case_is_certified_within_its_bound_and_rests_on_target_by_ode(damped, name):
    s, sol = damped[name]
    assert sol.certificate.certified, sol.certificate.reason
    assert sol.bound is not None and sol.bound.within
    doc = _damped_doc(name)
    x, xd, _ = _ode_final(doc, sol.times, sol.levels)
    x_f = np.array(doc["maneuver"]["final_position"])
    assert np.max(np.abs(x - x_f)) < 1e-8
    assert np.max(np.abs(xd)) * sol.times[-1] < 1e-8


@pytest.mark.parametrize("name", PAPER)
def test_damping_changes_the_schedule(damped, paper_solutions, name):
    """The damped optimum is not the undamped one (which leaves vibration on the damped plant)."""
    _, sol = damped[name]
    undamped = paper_solutions[name]
    assert abs(sol.times[-1] - undamped.times[-1]) > 1e-5
    doc = _damped_doc(name)
    x, xd, _ = _ode_final(doc, undamped.times, undamped.levels)
    assert np.max(np.abs(x - np.array(doc["maneuver"]["final_position"]))) > 1e-5


def test_damped_case1_is_not_symmetric(damped):
    s, sol = damped["paper_case1_robust"]
    widths = np.diff(sol.times)
    assert np.max(np.abs(widths - widths[::-1])) > 1e-4


def _vibration(doc, times, levels, scale):
    """Flexible modal amplitude sqrt(q^2 + (q'/w)^2) at t_f (ODE), relative to the move, at stiffness scale."""
    x, xd, v = _ode_final(doc, times, levels, scale)
    m = np.diag(np.array(doc["plant"]["masses"], dtype=float))
    q, qd = v.T @ m @ x, v.T @ m @ xd
    w = math.sqrt(scale * 2.0)  # the paper's flexible frequency is sqrt(2) at unit stiffness
    return math.hypot(q[1], qd[1] / w) / abs(np.sqrt(2.0))


@pytest.mark.parametrize("name, order", [("paper_case1", 0), ("paper_case1_robust", 1), ("paper_case2_robust", 1)])
def test_damped_robustness_order_by_ode(damped, name, order):
    """Residual vibration grows like delta^(r+1) in the frequency error delta, zeta held fixed (ODE)."""
    _, sol = damped[name]
    doc = _damped_doc(name)
    small, large = (_vibration(doc, sol.times, sol.levels, (1 + d) ** 2) for d in (0.01, 0.02))
    assert large / small == pytest.approx(2.0 ** (order + 1), rel=0.1)


# Edge times (float.hex) of the undamped examples as computed before damped modes were solved,
# on one machine. Another BLAS kernel rounds the residual's sums differently and Newton stops
# elsewhere on their rounding floor: over OpenBLAS's SkylakeX, Haswell, Sandybridge, Nehalem and
# Katmai kernels hub_appendage_robust's times moved by up to 2.1e-16 t_f (4 units in the last
# place), the paper cases' not at all. The tolerance is that floor with room for other machines,
# and still 1e5 times finer than what tells two roots apart (roots.DISTINCT_RTOL = 1e-7).
SAME_ROOT_RTOL = 1e-12
BEFORE = {
    "paper_case1": ["0x0.0p+0", "0x1.00af889ae0f0ap+0", "0x1.0df1866051f3ep+1", "0x1.9b8b4873336f7p+1", "0x1.0df1866051f3ep+2"],
    "paper_case1_robust": ["0x0.0p+0", "0x1.6cbf83797a78fp-1", "0x1.a8063c0f4f151p+0", "0x1.776bdcf1d0eeep+1", "0x1.0d6a4dedfd29ap+2", "0x1.49d3ec82a19fcp+2", "0x1.776bdcf1d0eeep+2"],
    "paper_case2": ["0x0.0p+0", "0x1.ccf6429be661ep-1", "0x1.1c5831add62e4p+1", "0x1.8f95c254cfc6bp+1"],
    "paper_case2_robust": ["0x0.0p+0", "0x1.b59f1762a3dbfp-2", "0x1.0e7daa28f579ep+1", "0x1.2af97334ceeb2p+1", "0x1.45e5e0305f385p+1", "0x1.6261a93c38a99p+1", "0x1.1d15b83c6cd40p+2", "0x1.386fa9b29711bp+2"],
    "hub_appendage_robust": ["0x0.0p+0", "0x1.07c1339a1343bp+0", "0x1.24ea94f7b05a3p+0", "0x1.c6bb01aa18ebep+1", "0x1.0f0926ca5901ap+2", "0x1.3ab4ccbfa58d8p+2", "0x1.d4d7a856c5ecep+2", "0x1.dc2200ae2d327p+2", "0x1.0f0926ca5901bp+3"],
}


@pytest.mark.parametrize("all_seeds", [pytest.param(True, id="every seed", marks=pytest.mark.slow),
                                       pytest.param(False, id="ends at certified")])
@pytest.mark.parametrize("name", list(BEFORE))
def test_undamped_results_are_unchanged(paper_solutions, name, all_seeds):
    """With every seed refined, as the search then did, and with the default search, which ends at a certified root."""
    s = spec_mod.load(EXAMPLES / f"{name}.toml")
    sol = paper_solutions.get(name) if not all_seeds else None
    sol = sol or solve.solve(dataclasses.replace(s, all_seeds=all_seeds))
    before = np.array([float.fromhex(t) for t in BEFORE[name]])
    assert sol.certificate.certified
    assert sol.times.shape == before.shape and np.max(np.abs(sol.times - before)) <= SAME_ROOT_RTOL * before[-1]


# ------------------------------------------------ closed forms


def _zv_family_shaped_bang_bang(omega, zeta, n, target, gain):
    """Rigid bang-bang convolved with ZV^n of a damped mode (Singer & Seering), as levels and times."""
    k = math.exp(-zeta * math.pi / math.sqrt(1 - zeta * zeta))
    half = math.pi / (omega * math.sqrt(1 - zeta * zeta))
    amps = np.array([math.comb(n, j) * k**j for j in range(n + 1)])
    amps /= amps.sum()
    tb = math.sqrt(target / gain)  # half of the rigid bang-bang
    steps = [(0.0, 1.0), (tb, -2.0), (2 * tb, 1.0)]
    jumps = {}
    for j, a in enumerate(amps):
        for t, d in steps:
            key = round(t + j * half, 12)
            jumps[key] = jumps.get(key, 0.0) + a * d
    times = np.array(sorted(jumps))
    levels = np.cumsum([jumps[t] for t in times])
    levels[-1] = 0.0
    return times, levels


@pytest.mark.parametrize("n, order", [(1, 0), (2, 1)])
def test_damped_moment_equations_vanish_on_closed_form_zv_shaped_moves(n, order):
    """The ZV (ZVD) shaped bang-bang leaves no vibration (and no first-order sensitivity) in a damped mode."""
    from jetshape.model.plant import from_modal

    omega, zeta, gain, target = 1.3, 0.08, 0.5, 2.0
    times, levels = _zv_family_shaped_bang_bang(omega, zeta, n, target, gain)
    plant = from_modal([gain], [omega], [[0.7]], target, zeta=[zeta])
    problem = Structure(plant=plant, orders=(order,), modes=(0,), levels=tuple((float(v),) for v in levels))
    g = np.array(problem.functions[0](times[1:], problem.params())).ravel()
    assert np.max(np.abs(g)) < 1e-12
    undamped = Structure(plant=from_modal([gain], [omega], [[0.7]], target), orders=(order,), modes=(0,),
                         levels=problem.levels)
    assert np.max(np.abs(np.array(undamped.functions[0](times[1:], undamped.params())))) > 1e-3


# ------------------------------------------------ on board


@pytest.mark.slow
def test_onboard_resolver_follows_the_damped_ground_solution(damped):
    """The on-board square system (zeta fixed) at a new frequency lands on the ground solve of that plant."""
    import dataclasses

    s, sol = damped["paper_case1_robust"]
    system = resolve_system.square_system(s, sol)
    assert np.max(np.abs(np.array(system.residual(system.z0, system.p0)))) < 1e-11
    p = system.p0.copy()
    p[:-1] *= 1.05
    z = system.z0
    for _ in range(30):
        f = np.array(system.residual(z, p)).ravel()
        if np.max(np.abs(f)) < 1e-13:
            break
        z = z - np.linalg.solve(np.array(system.jacobian(z, p)), f)
    moved = solve.solve(dataclasses.replace(s, plant=s.plant.with_frequency_scale(1.05)), bound=False)
    assert np.allclose(z[: system.n_x], moved.times[1:], rtol=0, atol=1e-9)


@pytest.mark.slow
def test_damped_example_generates_with_its_onboard_resolver(tmp_path):
    out = tmp_path / "out"
    assert cli.main(["generate", str(EXAMPLES / "paper_case1_robust_damped.toml"), "-o", str(out)]) == 0
    assert (out / "pc1d_resolve_casadi.c").exists()
    assert json.loads((out / "manifest.json").read_text())["plant"]["zeta"] == [0.02]
