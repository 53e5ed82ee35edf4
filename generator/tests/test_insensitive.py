"""Specified insensitivity: [robustness] band and max_vibration (docs/spec.md, docs/design.md)."""
import math
import tomllib

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from jetshape import cli
from jetshape.solver import insensitive, shapers, solve
from jetshape.model import spec as spec_mod
from jetshape.model.problem import Structure

from conftest import EXAMPLES

pytestmark = pytest.mark.numerical

V = 0.05


def _doc(band, **extra):
    doc = tomllib.loads((EXAMPLES / "paper_case1.toml").read_text())
    doc["robustness"] = {"band": band, **extra}
    return doc


@pytest.fixture(scope="module")
def order1_band(paper_solutions):
    """The 5 % band of the paper's order-1 robust table (the report's measure)."""
    sol = paper_solutions["paper_case1_robust"]
    s = spec_mod.load(EXAMPLES / "paper_case1_robust.toml")
    band = shapers.insensitivity(s.plant, s.actuator, sol.times, sol.levels, V)
    return band.low, band.high


@pytest.fixture(scope="module")
def si(order1_band):
    s = spec_mod.parse(_doc(list(order1_band)))
    return s, solve.solve(s)


def _ode_amplitude(stiffness, times, levels):
    """Flexible-mode amplitude at t_f of the paper's two-mass chain (unit masses), integrated by solve_ivp.

    One input (case 1) pushes body 1; two (case 2) push body 1 (u1) and body 2 (u2).
    """
    w = math.sqrt(2 * stiffness)

    def rhs(_t, z, u1, u2):
        x1, x2, v1, v2 = z
        f = stiffness * (x2 - x1)
        return [v1, v2, u1 + f, u2 - f]

    z = np.zeros(4)
    for e in range(len(times) - 1):
        u = tuple(map(float, levels[e])) + (0.0,) * (2 - len(levels[e]))
        z = scipy.integrate.solve_ivp(rhs, (times[e], times[e + 1]), z, args=u,
                                      method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
    q, qd = (z[0] - z[1]) / math.sqrt(2), (z[2] - z[3]) / math.sqrt(2)  # the mass-normalised flexible coordinate
    return math.hypot(q, qd / w)


def test_si_table_on_the_order1_band_is_certified_and_shorter(si, paper_solutions):
    s, sol = si
    assert sol.shippable, sol.refusal()
    assert sol.certificate.certified and sol.bound.within
    assert sol.tf < paper_solutions["paper_case1_robust"].tf - 0.1
    assert sol.tf > paper_solutions["paper_case1"].tf  # the time-optimal table does not hold the band


def test_si_table_holds_the_band_by_an_independent_check(si, order1_band):
    """Dense exact response (shapers.vibration_ratio, the report's measure) and the ODE at the worst point."""
    s, sol = si
    lo, hi = order1_band
    scales = np.linspace(lo, hi, 20001)
    v = shapers.vibration_ratio(s.plant, s.actuator, sol.times, sol.levels, scales)
    assert np.max(v) <= V
    assert np.max(v) > V * (1 - 1e-3)  # the constraint is active: the table spends the allowance
    bb = shapers.rigid_bang_bang(s.plant, s.actuator)
    for r in [lo, 1.0, hi, sol.insensitivity.worst_at[1]]:
        stiff = r * r  # frequency scale r of the chain is stiffness scale r^2
        ratio = _ode_amplitude(stiff, sol.times, sol.levels) / _ode_amplitude(stiff, bb.times, bb.levels)
        assert ratio <= V * (1 + 1e-7)


def test_si_reports_the_band_achieved(si, order1_band):
    _, sol = si
    (lo, hi), = sol.insensitivity.achieved
    assert lo <= order1_band[0] + 1e-9 and hi >= order1_band[1] - 1e-9
    text = sol.summary()
    assert "band achieved" in text and "CERTIFIED" in text
    assert '"insensitivity"' in sol.to_json()


def test_refinement_finds_peaks_between_samples(monkeypatch, order1_band):
    """With only the band's ends and 1 sampled, the first solve breaks the band between them."""
    monkeypatch.setattr(insensitive, "SAMPLES", 2)
    s = spec_mod.parse(_doc(list(order1_band)))
    sol = solve.solve(s)
    assert sol.insensitivity.rounds > 1
    scales = np.linspace(*order1_band, 20001)
    assert np.max(shapers.vibration_ratio(s.plant, s.actuator, sol.times, sol.levels, scales)) <= V


def test_kkt_test_rejects_a_feasible_non_optimal_table(si, paper_solutions):
    """The order-1 table meets the band but is not a KKT point of the SI problem."""
    s, _ = si
    robust = paper_solutions["paper_case1_robust"]
    problem = Structure(plant=s.plant, orders=(0,), modes=(), levels=tuple(map(tuple, robust.levels)))
    samples = [(0, float(r)) for r in np.linspace(*s.band[0], 12)]
    cert = insensitive._certify(s, (0,), problem, robust.times[1:], samples)
    assert not cert.certified and "not a KKT point" in cert.reason


def test_lp_bound_closes_its_bracket_in_fewer_lps_than_bisection():
    """The grid least time of the band example's samples (100 pieces, to keep the LPs small), searched from
    a guess below it and from one above: each search ends on a t_f the LP shows feasible and one
    LP_TIME_RTOL below it that it does not, the two brackets overlap, and each took fewer LP solves than
    a bisection of its first bracket (from the rigid time) would."""
    s = spec_mod.parse(_doc([0.87, 1.12]))
    samples = insensitive._initial_samples((0,), s.band)
    rigid = shapers.rigid_bang_bang(s.plant, s.actuator).tf
    found = []
    for guess, first_hi in [(5.0, 10 * 5.0), (7.0, 7.0 * (1 + 1e-3))]:
        lp = insensitive.least_time_bound(s.plant, s.actuator, samples, V, guess, pieces=100)
        assert lp.grid is not None and lp.grid.tf == lp.tf and lp.grid.alpha >= 1.0
        assert lp.infeasible_tf < lp.tf <= lp.infeasible_tf * (1 + insensitive.LP_TIME_RTOL)
        assert lp.solves < math.ceil(math.log2((first_hi - rigid) / (insensitive.LP_TIME_RTOL * lp.tf)))
        found.append(lp)
    assert max(b.infeasible_tf for b in found) < min(b.tf for b in found)


@pytest.mark.slow
def test_damped_si_table(tmp_path):
    doc = _doc([0.85, 1.15])
    doc["plant"]["zeta"] = [0.02]
    s = spec_mod.parse(doc)
    sol = solve.solve(s)
    assert sol.shippable
    v = shapers.vibration_ratio(s.plant, s.actuator, sol.times, sol.levels, np.linspace(0.85, 1.15, 20001))
    assert np.max(v) <= V


def _write(tmp_path, doc):
    import json

    # TOML from a dict without a writer: the keys used here are plain tables, arrays and numbers.
    lines = []
    for section, table in doc.items():
        lines.append(f"[{section}]")
        for k, val in table.items():
            lines.append(f"{k} = {json.dumps(val)}")
    f = tmp_path / "s.toml"
    f.write_text("\n".join(lines) + "\n")
    return f


@pytest.mark.slow
@pytest.mark.parametrize("example", ["paper_case1", "paper_case2"])
def test_no_schedule_meets_the_band_exits_4_naming_the_key(tmp_path, capsys, example):
    doc = tomllib.loads((EXAMPLES / f"{example}.toml").read_text())
    doc["robustness"] = {"band": [0.2, 5.0], "max_vibration": 0.01}
    doc.get("solver", {}).pop("pulses_per_jet", None)
    f = _write(tmp_path, doc)
    assert cli.main(["solve", str(f)]) == 4
    assert "robustness.band" in capsys.readouterr().err


@pytest.mark.parametrize("robustness, key, words", [
    ({"band": [1.05, 1.2]}, "robustness.band", "must contain 1"),
    ({"band": [0.9, 1.1], "max_vibration": 0.0}, "robustness.max_vibration", "> 0 and < 1"),
    ({"band": [0.9, 1.1], "max_vibration": 1.0}, "robustness.max_vibration", "> 0 and < 1"),
    ({"band": [0.9, 1.1], "order": 1}, "robustness.order", "must be 0"),
    ({"max_vibration": 0.1}, "robustness.max_vibration", "only with robustness.band"),
    ({"band": [[0.9, 1.1], [0.9, 1.1]]}, "robustness.band", "one [lo, hi] per flexible mode (1"),
])
@pytest.mark.parametrize("example", ["paper_case1", "paper_case2"])
def test_bad_band_exits_2(tmp_path, capsys, robustness, key, words, example):
    doc = tomllib.loads((EXAMPLES / f"{example}.toml").read_text())
    doc["robustness"] = robustness
    doc.get("solver", {}).pop("pulses_per_jet", None)
    assert cli.main(["solve", str(_write(tmp_path, doc))]) == 2
    err = capsys.readouterr().err
    assert key in err and words in err


def test_band_with_pulses_per_jet_or_onboard_exits_2(tmp_path, capsys):
    doc = tomllib.loads((EXAMPLES / "paper_case2.toml").read_text())
    doc["robustness"] = {"band": [0.9, 1.1]}
    assert cli.main(["solve", str(_write(tmp_path, doc))]) == 2
    assert "solver.pulses_per_jet" in capsys.readouterr().err
    doc = tomllib.loads((EXAMPLES / "paper_case1_robust.toml").read_text())
    doc["robustness"] = {"band": [0.9, 1.1]}
    assert cli.main(["generate", str(_write(tmp_path, doc)), "-o", str(tmp_path / "out")]) == 2
    assert "onboard" in capsys.readouterr().err


@pytest.mark.slow
def test_per_mode_bands_on_a_three_mode_chain():
    """A band per flexible mode: each mode holds its own band (exact response), shorter than order 1 (14.665 s)."""
    doc = tomllib.loads((EXAMPLES / "chain4_robust.toml").read_text())
    doc.pop("onboard", None)
    bands = [[0.9, 1.1], [0.95, 1.05], [0.85, 1.15]]
    doc["robustness"] = {"band": bands}
    s = spec_mod.parse(doc)
    sol = solve.solve(s)
    assert sol.shippable, sol.refusal()
    assert sol.tf < 14.66
    for i, (lo, hi) in enumerate(bands):
        single = insensitive._mode_plant(s.plant, i, 1.0)
        v = shapers.vibration_ratio(single, s.actuator, sol.times, sol.levels, np.linspace(lo, hi, 4001))
        assert np.max(v) <= V, i


@pytest.mark.slow
def test_band_example_generates_its_table(tmp_path):
    import json

    out = tmp_path / "out"
    assert cli.main(["generate", str(EXAMPLES / "paper_case1_band.toml"), "-o", str(out)]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["solution"]["structure"] == "band" and manifest["certified"]


# ------------------------------------------------- case 2: the one-sided jet pair

PAPER_CASE2_TF = 3.1218  # Liu & Wie (1992), case 2 time-optimal
PAPER_CASE2_ROBUST_TF = 4.8818  # ... robust first order


@pytest.fixture(scope="module")
def order1_band_case2(paper_solutions):
    """The 5 % band of the paper's order-1 robust pulse train (the report's measure)."""
    sol = paper_solutions["paper_case2_robust"]
    assert sol.tf == pytest.approx(PAPER_CASE2_ROBUST_TF, abs=1e-4)
    s = spec_mod.load(EXAMPLES / "paper_case2_robust.toml")
    band = shapers.insensitivity(s.plant, s.actuator, sol.times, sol.levels, V)
    return band.low, band.high


@pytest.fixture(scope="module")
def si_case2(order1_band_case2):
    doc = tomllib.loads((EXAMPLES / "paper_case2.toml").read_text())
    doc["robustness"] = {"band": list(order1_band_case2)}
    doc["solver"].pop("pulses_per_jet")
    s = spec_mod.parse(doc)
    return s, solve.solve(s)


@pytest.mark.slow
def test_case2_si_pulse_train_is_certified_and_shorter_than_order1(si_case2):
    s, sol = si_case2
    assert sol.shippable, sol.refusal()
    assert sol.certificate.certified and sol.bound.within
    assert PAPER_CASE2_TF < sol.tf < PAPER_CASE2_ROBUST_TF - 0.1
    # A pulse train of the one-sided pair: u1 in [0, 1], u2 in [-1, 0], listed as pulses.
    assert np.all(sol.levels[:, 0] >= 0) and np.all(sol.levels[:, 1] <= 0)
    assert sol.pulses and {j for j, _, _ in sol.pulses} == {0, 1}
    assert sol.levels[0, 0] == 1.0  # the jet along the move fires first


@pytest.mark.slow
def test_case2_si_holds_the_band_by_an_ode(si_case2, order1_band_case2):
    """Dense exact response, and the ODE against the rigid bang-bang built here (u1 on [0, √2), u2 on [√2, 2√2))."""
    s, sol = si_case2
    lo, hi = order1_band_case2
    v = shapers.vibration_ratio(s.plant, s.actuator, sol.times, sol.levels, np.linspace(lo, hi, 20001))
    assert V * (1 - 1e-3) < np.max(v) <= V
    root2 = math.sqrt(2.0)  # unit masses, unit jets, D = 1: accelerate at 1/2 for √2 s, then decelerate
    bb_times, bb_levels = [0.0, root2, 2 * root2], [(1.0, 0.0), (0.0, -1.0), (0.0, 0.0)]
    for r in [lo, 1.0, hi, sol.insensitivity.worst_at[1]]:
        ratio = _ode_amplitude(r * r, sol.times, sol.levels) / _ode_amplitude(r * r, bb_times, bb_levels)
        assert ratio <= V * (1 + 1e-7), r
    (got_lo, got_hi), = sol.insensitivity.achieved
    assert got_lo <= lo + 1e-9 and got_hi >= hi - 1e-9


@pytest.mark.slow
def test_case2_band_example_generates_its_table(tmp_path):
    """The example ships a certified pulse train (its report: test_report.py)."""
    import json

    out = tmp_path / "out"
    assert cli.main(["generate", str(EXAMPLES / "paper_case2_band.toml"), "-o", str(out)]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["solution"]["structure"] == "band" and manifest["certified"]


# ----------------------------------- structures read off the LP bound, on a hub plant

HUB_M = [[311.3842, 25.4184], [25.4184, 49.5436]]  # a rigid hub with one light appendage (test_structure.py)
HUB_K = [[0.0, 0.0], [0.0, 200.0]]
HUB_G = [[2.0], [0.0]]
HUB_MOVE = 0.1  # rad


def _hub_amplitude(scale, times, levels):
    """Appendage-mode amplitude at t_f of M x'' + scale^2 K x = G u by solve_ivp, the mode from scipy's eigh."""
    m, k, g = np.array(HUB_M), scale**2 * np.array(HUB_K), np.array(HUB_G)[:, 0]
    w2, vecs = scipy.linalg.eigh(k, m)
    w, v = math.sqrt(w2[1]), vecs[:, 1]
    minv = np.linalg.inv(m)

    def rhs(_t, z, u):
        return np.concatenate([z[2:], minv @ (g * u - k @ z[:2])])

    z = np.zeros(4)
    for e in range(len(times) - 1):
        z = scipy.integrate.solve_ivp(rhs, (times[e], times[e + 1]), z, args=(float(levels[e][0]),),
                                      method="DOP853", rtol=1e-12, atol=1e-15).y[:, -1]
    return math.hypot(v @ m @ z[:2], v @ m @ z[2:] / w)


@pytest.mark.parametrize("band, limit, robust_tf", [
    ([0.8, 1.2], 0.01, None),  # no robust root's structure holds this band
    ([0.98, 1.4], 0.05, 8.9685),  # one does, 1.3 % slower than the LP's
])
@pytest.mark.slow
def test_hub_si_takes_the_structure_the_lp_bound_shows(band, limit, robust_tf):
    """Robust orders 0, 1, 2 give 3, 5 and 7 switches; the least time here needs a structure the LP shows."""
    s = spec_mod.parse({"plant": {"form": "matrices", "M": HUB_M, "K": HUB_K, "G": HUB_G},
                        "actuator": {"type": "two-sided"}, "maneuver": {"final_position": [HUB_MOVE, 0.0]},
                        "robustness": {"band": band, "max_vibration": limit}})
    sol = solve.solve(s)
    assert sol.shippable, sol.refusal()
    assert sol.certificate.certified and sol.bound.within
    assert sol.times.size - 2 not in (3, 5, 7)
    if robust_tf is None:
        assert len(sol.roots_tf) == 1
    else:
        assert sol.roots_tf[-1] == pytest.approx(robust_tf, abs=1e-4) and sol.tf < robust_tf - 0.1
    v = shapers.vibration_ratio(s.plant, s.actuator, sol.times, sol.levels, np.linspace(*band, 20001))
    assert np.max(v) <= limit
    # The unshaped rigid bang-bang, built here: hub acceleration 2 / 311.3842 rad/s^2 each way.
    half = math.sqrt(HUB_MOVE * HUB_M[0][0] / HUB_G[0][0])
    bb_times, bb_levels = [0.0, half, 2 * half], [(1.0,), (-1.0,), (0.0,)]
    for r in [band[0], 1.0, band[1], sol.insensitivity.worst_at[1]]:
        ratio = _hub_amplitude(r, sol.times, sol.levels) / _hub_amplitude(r, bb_times, bb_levels)
        assert ratio <= limit * (1 + 1e-6), r
