"""jetshape fly: the quantized table in Basilisk against the exact response (docs/fly.md)."""
import importlib.util
import json

import numpy as np
import pytest

from jetshape import cli
from jetshape.campaigns import fly
from jetshape.schedule import quantize
from jetshape.solver import solve
from jetshape.model import spec

from conftest import EXAMPLES

needs_basilisk = pytest.mark.skipif(importlib.util.find_spec("Basilisk") is None,
                                    reason="bsk (jetshape[basilisk]) is not installed")
# Basilisk's RK4 with a fixed step h on which every valve event falls: its
# global error on a mode of frequency w over a flight of T seconds is about
# T w^5 h^4 / 120 of the amplitude, 5e-12 for the fastest of these plants
# (w = 2.1 rad/s, T = 15 s, h = 1 ms); rounding over 15000 steps adds some
# 1e-13. The tolerance leaves a factor of 100 over both; a table one tick
# off (1 ms of thrust) moves these figures by about 1e-3.
STEP = 1e-3
TOLERANCE = 1e-9
FIGURES = ("position_error", "velocity_error", "vibration")


def _receptance(m, k, g, lam):
    """g^T (K - lam M)^-1 g: the collocated response of an input at frequency^2 lam."""
    return float(g @ np.linalg.solve(np.asarray(k) - lam * np.asarray(m), g))


def test_a_chain_of_two_masses_is_its_own_realization():
    real = fly.realize(spec.load(EXAMPLES / "paper_case2_robust.toml").plant)
    np.testing.assert_allclose([real.hub_mass, *real.masses, *real.stiffness], [1.0, 1.0, 1.0], rtol=1e-12)
    assert real.stations == (0, 1)  # the negative jet pushes the second body
    np.testing.assert_allclose(real.forces, [1.0, 1.0], rtol=1e-12)


def test_the_hub_plant_realization_has_the_spec_matrices_receptance():
    doc = spec.read(EXAMPLES / "hub_appendage_robust.toml")["plant"]
    real = fly.realize(spec.load(EXAMPLES / "hub_appendage_robust.toml").plant)
    k_star = np.diag([0.0, *real.stiffness])
    hub_force = np.array([1.0, 0.0])  # one unit of input is a unit force on the realized hub
    for lam in (0.3, 2.0, 7.5, 40.0):
        assert _receptance(real.mass_matrix, k_star, hub_force, lam) == pytest.approx(
            _receptance(doc["M"], doc["K"], np.asarray(doc["G"])[:, 0], lam), rel=1e-9)


def test_pulses_follow_the_mask_bits_and_the_valve_delays():
    s = spec.load(EXAMPLES / "paper_case1_robust.toml")
    schedule = quantize.quantize(s, solve.solve(s))
    rate, opening, closing = s.timing.tick_rate, s.timing.open_delay, s.timing.close_delay
    flown = fly.pulses(schedule)
    # every mask change of a jet's bit is one edge of one of its pulses
    edges = sum(1 for m0, m1 in zip(schedule.masks, schedule.masks[1:]) for j in s.jets.jets
                if (m0 ^ m1) >> j.bit & 1) + sum(1 for j in s.jets.jets if schedule.masks[0] >> j.bit & 1)
    assert 2 * len(flown) == edges
    first = flown[0]
    assert first.start == 0.0  # the first thrust is time 0
    off_tick = next(k for k, m in zip(schedule.ticks, schedule.masks) if not m >> s.jets.jets[first.jet].bit & 1)
    assert first.end == pytest.approx(off_tick / rate - opening + closing, abs=1e-12)


def test_without_basilisk_fly_exits_2_in_one_line(monkeypatch, capsys):
    real_find = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "Basilisk" else real_find(name, *a))
    assert cli.main(["fly", str(EXAMPLES / "paper_case1_robust.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "jetshape[basilisk]" in err


@pytest.mark.parametrize("scale", ["0", "-1", "11", "nan", "x"])
def test_a_frequency_scale_out_of_range_exits_2(scale, capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["fly", str(EXAMPLES / "paper_case1_robust.toml"), "--frequency-scale", scale])
    assert e.value.code == 2 and "--frequency-scale: must be a number 0.1 .. 10" in capsys.readouterr().err


@needs_basilisk
def test_the_plot_and_the_result_must_be_two_files(tmp_path, capsys):
    same = tmp_path / "out"
    assert cli.main(["fly", str(EXAMPLES / "paper_case1_robust.toml"), "-o", str(same), "--plot", str(same)]) == 2
    assert "is also the result file (-o)" in capsys.readouterr().err and not same.exists()


def _flown(s, schedule, tf, step, scale=1.0):
    return fly.as_dict(s, schedule, fly.fly(s, schedule, scale, step), tf)


@needs_basilisk
@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_case1_robust", "paper_case2_robust", "hub_appendage_robust"])
def test_basilisk_ends_where_the_exact_response_does(name):
    s = spec.load(EXAMPLES / f"{name}.toml")
    solution = solve.solve(s)
    schedule = quantize.quantize(s, solution)
    result = _flown(s, schedule, solution.tf, STEP)
    assert result["integration_step_s"] == STEP
    for key in FIGURES:
        difference = np.atleast_1d(result["difference"][key])
        assert np.all(np.abs(difference) <= TOLERANCE), (key, difference)
    # the exact figures are the quantized table's own (quantize.Figures)
    assert result["exact"]["position_error"] == pytest.approx(schedule.after.position_error, abs=1e-9)
    np.testing.assert_allclose(result["exact"]["vibration"], schedule.after.vibration, atol=1e-9)


def _hub_spec(tmp_path, order: int):
    """The hub + appendage plant with a table of robustness order `order`."""
    text = (EXAMPLES / "hub_appendage_robust.toml").read_text()
    text = text.replace("order = 1", f"order = {order}").replace('prefix = "hub1r"', f'prefix = "o{order}"')
    path = tmp_path / f"order{order}.toml"
    path.write_text(text)
    return spec.load(path)


@needs_basilisk
@pytest.mark.slow
def test_the_robust_table_leaves_a_tenth_of_the_time_optimal_ones_vibration_at_minus_20_percent(tmp_path):
    vibration = {}
    for order in (0, 2):
        s = _hub_spec(tmp_path, order)
        assert s.orders == (order,)
        solution = solve.solve(s)
        result = _flown(s, quantize.quantize(s, solution), solution.tf, STEP, scale=0.8)
        assert abs(result["difference"]["vibration"][0]) <= TOLERANCE
        vibration[order] = result["basilisk"]["vibration"][0]
    assert vibration[0] >= 10 * vibration[2], vibration


@needs_basilisk
@pytest.mark.slow
def test_the_command_flies_the_hub_plant_with_json_and_plot(tmp_path, capsys):
    plot = tmp_path / "flight.png"
    assert cli.main(["fly", str(EXAMPLES / "hub_appendage_robust.toml"), "--json", "--plot", str(plot)]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["schema"] == "jetshape.fly/1" and result["frequency_scale"] == 1.0
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [b["mode"] for b in result["realization"]["bodies"]] == [1]
    assert abs(result["difference"]["position_error"]) <= TOLERANCE
