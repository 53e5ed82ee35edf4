"""Random plants (jetshape_testing.plants): every one certified, within its LP bound, and on target in an ODE.

Seeded: plant k is random_spec(default_rng(SEED0 + k)), so a failure names a
plant that can be solved again by hand. The ODE integrates the physical
equations M x'' + K x = G u from the spec's own matrices, a path that shares
nothing with the modal form, the solver's equations or the exact response.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from jetshape.model import plant as plant_mod
from jetshape.model import spec as spec_mod
from jetshape.solver.solve import solve
from jetshape_testing.plants import random_spec

pytestmark = [pytest.mark.numerical, pytest.mark.slow]

SEED0 = 1000
COUNT = 200
ODE = dict(method="DOP853", rtol=1e-11, atol=1e-13)
# Relative to the move, or to the largest excursion on the way when that is larger
# (long maneuvers swing the bodies far past the target and back).
ODE_TOL = 1e-7


def _matrices(doc):
    p = doc["plant"]
    if p["form"] == "chain":
        m, k = plant_mod.chain_matrices(p["masses"], p["springs"])
        a = doc["actuator"]
        bodies = [a["body"]] if "body" in a else a["bodies"]
        g = np.zeros((len(p["masses"]), len(bodies)))
        for col, b in enumerate(bodies):
            g[b - 1, col] = 1.0
        return m, k, g
    return (np.asarray(p[key], dtype=float) for key in ("M", "K", "G"))


def ode_end(doc, times, levels):
    """(x(t_f), x'(t_f), largest |x| on the way) of M x'' + K x = G u, integrated interval by interval."""
    m, k, g = _matrices(doc)
    n = m.shape[0]
    m_inv_k, m_inv_g = np.linalg.solve(m, k), np.linalg.solve(m, g)
    state, peak = np.zeros(2 * n), 0.0
    for a, b, u in zip(times[:-1], times[1:], levels[:-1]):
        force = m_inv_g @ u
        sol = solve_ivp(lambda _t, s: np.r_[s[n:], force - m_inv_k @ s[:n]], (a, b), state, **ODE)
        assert sol.success
        state = sol.y[:, -1]
        peak = max(peak, float(np.max(np.abs(sol.y[:n]))))
    return state[:n], state[n:], peak


@pytest.mark.parametrize("k", range(COUNT))
def test_random_plant_is_certified_within_its_bound_and_ends_on_target(k):
    doc = random_spec(np.random.default_rng(SEED0 + k), seeds=8)
    spec = spec_mod.parse(doc)
    sol = solve(spec)
    assert sol.certificate.certified, sol.certificate.reason
    assert sol.bound is not None and sol.bound.within, (sol.tf, sol.bound)
    assert sol.tf <= sol.bound.tf * (1 + 1e-7)
    target = np.asarray(doc["maneuver"]["final_position"], dtype=float)
    x, v, peak = ode_end(doc, sol.times, sol.levels)
    scale = max(float(np.max(np.abs(target))), peak)
    assert np.max(np.abs(x - target)) <= ODE_TOL * scale
    assert np.max(np.abs(v)) * sol.tf <= ODE_TOL * scale
