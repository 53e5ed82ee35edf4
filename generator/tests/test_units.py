"""[maneuver].unit and [plant].names: a slew in degrees is solved as degrees, and the output says so."""
import json
import math
import re
import tomllib

import numpy as np
import pytest

from jetshape.model import spec as spec_mod
from conftest import EXAMPLES

HUB = tomllib.loads((EXAMPLES / "hub_appendage_robust.toml").read_text())
HUB["plant"].pop("names", None)


def _hub(unit, final_position, **maneuver):
    doc = {**HUB, "maneuver": {"final_position": final_position, **({"unit": unit} if unit else {}), **maneuver}}
    return spec_mod.parse(doc)


def test_a_slew_in_degrees_is_the_same_plant_as_in_radians():
    deg = _hub("deg", [30.0, 0.0])
    rad = _hub("rad", [math.pi / 6, 0.0])
    assert deg.unit == "deg" and rad.unit == "rad"
    assert deg.plant.rigid_target == rad.plant.rigid_target
    # rigid_target = v0^T M x_f with v0 the mass-normalised rigid mode (1, 0) / sqrt(M[0][0]) of a plant
    # whose K acts on the appendage coordinate only: sqrt(311.3842) * pi / 6.
    assert math.isclose(deg.plant.rigid_target, math.sqrt(311.3842) * math.pi / 6, rel_tol=1e-12)


def test_without_a_unit_the_numbers_are_taken_as_given():
    undeclared = _hub(None, [0.1, 0.0])
    assert undeclared.unit is None
    assert undeclared.plant.rigid_target == _hub("rad", [0.1, 0.0]).plant.rigid_target
    # no revolution check when the spec does not say the move is a rotation
    assert _hub(None, [30.0, 0.0]).plant.rigid_target == 300 * undeclared.plant.rigid_target


def test_more_than_a_revolution_when_declared():
    spec = _hub("deg", [720.0, 0.0], allow_multi_revolution=True)
    assert math.isclose(spec.plant.rigid_target, _hub("rad", [4 * math.pi, 0.0], allow_multi_revolution=True).plant.rigid_target)
    assert np.isclose(spec.plant.rigid_target, math.sqrt(311.3842) * 4 * math.pi)


def test_names_are_kept_per_body():
    doc = {**HUB, "plant": {**HUB["plant"], "names": ["hub", "panel"]}}
    assert spec_mod.parse(doc).names == ("hub", "panel")
    assert spec_mod.parse(HUB).names is None


# --- what `solve` says about the plant and the table, checked against the paper and closed forms

PAPER_CASE1 = tomllib.loads((EXAMPLES / "paper_case1.toml").read_text())


def _write(tmp_path, doc, name="spec.toml"):
    from test_spec import _to_toml

    path = tmp_path / name
    path.write_text(_to_toml(doc))
    return str(path)


def _bang_bang_ratio(times, levels, omega, scales):
    """Residual vibration of an undamped mode against the unshaped rigid bang-bang's, from the closed form
    |sum_k du_k exp(i r w t_k)| / (r w)^2 (the modal gain cancels), independent of jetshape's response code.
    The paper's plant: rigid gain 1/sqrt(2), rigid target sqrt(2), so the bang-bang switches at sqrt(2) s."""
    def amplitude(t, u, r):
        du = np.diff(np.concatenate([[0.0], u]))
        return abs(np.sum(du * np.exp(1j * r * omega * np.asarray(t)))) / (r * omega) ** 2

    t_bb = math.sqrt(2.0)
    return np.array([amplitude(times, levels, r) / amplitude([0.0, t_bb, 2 * t_bb], [1.0, -1.0, 0.0], r)
                     for r in scales])


def test_solve_lists_every_mode_and_the_5_percent_band(tmp_path, capsys):
    from jetshape import cli

    assert cli.main(["solve", _write(tmp_path, PAPER_CASE1), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["schema"] == "jetshape.solution/2.1"
    (mode,) = doc["plant"]["modes"]
    # two unit masses, unit spring: w^2 = 2 k / m; mass-normalised mode shape (1, -1) / sqrt(2), jet on body 1
    assert mode["omega"] == pytest.approx(math.sqrt(2.0), rel=1e-12)
    assert mode["frequency_hz"] == pytest.approx(math.sqrt(2.0) / (2 * math.pi), rel=1e-12)
    assert mode["zeta"] == 0.0 and mode["constrained"] is True
    assert abs(mode["gain"][0]) == pytest.approx(1 / math.sqrt(2.0), rel=1e-12)
    assert doc["plant"]["rigid_gain"][0] == pytest.approx(1 / math.sqrt(2.0), rel=1e-12)
    assert doc["plant"]["final_position"] == {"unit": "m or rad", "names": ["x1", "x2"], "values": [1.0, 1.0]}
    band = doc["band_5_percent"]
    times = [e["t"] for e in doc["edges"]]
    levels = [e["u"][0] for e in doc["edges"]]
    at_edges = _bang_bang_ratio(times, levels, math.sqrt(2.0), [band["low"], band["high"]])
    assert at_edges == pytest.approx([0.05, 0.05], abs=1e-6)
    inside = np.linspace(band["low"], band["high"], 41)[1:-1]
    assert np.all(_bang_bang_ratio(times, levels, math.sqrt(2.0), inside) < 0.05)
    assert band["high"] - 1 < 0.05  # the time-optimal table is narrow


def test_a_narrow_band_gets_a_hint_and_a_first_order_table_does_not(tmp_path, capsys):
    from jetshape import cli

    assert cli.main(["solve", _write(tmp_path, PAPER_CASE1)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^5 % band +\[0\.97\d\d, 1\.02\d\d\]", out, re.M), out
    assert re.search(r"^hint .*\[robustness\]\.band.*robustness\.order", out, re.M), out
    assert re.search(r"^  mode 1 +1\.41421 +0\.225079 +0 +[+-]0\.707107", out, re.M), out
    robust = {**PAPER_CASE1, "robustness": {"order": 1}}
    assert cli.main(["solve", _write(tmp_path, robust)]) == 0
    out = capsys.readouterr().out
    low, high = map(float, re.search(r"^5 % band +\[([\d.]+), ([\d.]+)\]", out, re.M).groups())
    assert low < 0.95 and high > 1.05 and "hint" not in out


def test_a_slew_typed_in_degrees_solves_as_degrees(tmp_path, capsys):
    from jetshape import cli

    one_radian = math.degrees(1.0)
    doc = {**PAPER_CASE1, "maneuver": {"final_position": [one_radian, one_radian], "unit": "deg"},
           "plant": {**PAPER_CASE1["plant"], "names": ["hub", "tip"]}}
    assert cli.main(["solve", _write(tmp_path, doc)]) == 0
    out = capsys.readouterr().out
    # the paper's case 1 (a unit move): t_f = 4.218 s
    tf = float(re.search(r"^t_f +([\d.]+) s", out, re.M).group(1))
    assert tf == pytest.approx(4.218, abs=5e-4)
    assert re.search(r"^move +hub 57\.2958, tip 57\.2958 \(deg\), rest to rest", out, re.M), out
    doc["maneuver"]["final_position"] = [400.0, 400.0]
    assert cli.main(["solve", _write(tmp_path, doc)]) == 2
    assert "maneuver.final_position[0]: must be within one revolution" in capsys.readouterr().err


def test_report_axes_use_the_specs_unit_and_names():
    from jetshape.report import report
    from jetshape.solver import shapers

    doc = {**HUB, "plant": {**HUB["plant"], "names": ["hub", "panel"]},
           "maneuver": {"final_position": [30.0, 0.0], "unit": "deg"}}
    spec = spec_mod.parse(doc)
    bb = shapers.rigid_bang_bang(spec.plant, spec.actuator)
    cand = report.Candidate(bb.times, bb.levels, "rigid", "rigid", {})
    t = np.array([0.0, bb.times[-1]])
    x, labels, unit = report._coordinates(spec, 1.0, cand, t)
    assert labels == ["hub", "panel"] and unit == "deg"
    # the same motion as the undeclared spec in radians, shown in degrees
    rad_spec = spec_mod.parse({**HUB, "maneuver": {"final_position": [math.radians(30.0), 0.0]}})
    x_rad, labels_rad, unit_rad = report._coordinates(rad_spec, 1.0, cand, t)
    assert labels_rad == ["x1", "x2"] and unit_rad == "m or rad"
    assert x == pytest.approx(np.degrees(x_rad), rel=1e-12, abs=1e-12)
    assert x[0, 0] == 0.0 and x[-1, 0] > 5.0  # degrees (the radian value is about 0.5)


def test_solve_report_and_montecarlo_normalise_vibration_alike():
    """Residual vibration of the quantized paper case-1 schedule, as quantize, the report and a Monte Carlo
    sample without dispersion give it, against the closed form A / |D| (docs/design.md "Residual vibration")."""
    from jetshape.campaigns import montecarlo
    from jetshape.report import report
    from jetshape.schedule.quantize import quantize
    from jetshape.solver.solve import solve

    nothing = {"thrust_scale": [1, 1], "open_delay_error": [0, 0], "close_delay_error": [0, 0], "jitter": [0, 0],
               "clock_error": [0, 0], "frequency_scale": [1, 1], "damping": [0, 0]}
    spec = spec_mod.parse({**PAPER_CASE1, "dispersion": nothing})
    solution = solve(spec, bound=False)
    schedule = quantize(spec, solution)
    times, levels = schedule.input_times, schedule.input_levels[:, 0]
    # undamped mode, gain 1/sqrt(2), w = sqrt(2): A = g |sum du_k e^{i w t_k}| / w^2; rigid move D = sqrt(2)
    w = math.sqrt(2.0)
    du = np.diff(np.concatenate([[0.0], levels]))
    expected = abs(np.sum(du * np.exp(1j * w * times))) / math.sqrt(2.0) / w**2 / math.sqrt(2.0)
    assert expected > 1e-4  # the ticks leave some vibration to compare
    assert schedule.after.vibration[0] == pytest.approx(expected, rel=1e-9)
    assert report.residual_curve(spec.plant, times, schedule.input_levels, [1.0])[0] == pytest.approx(expected, rel=1e-9)
    sample = montecarlo.evaluate_block(montecarlo.campaign(spec, schedule, solution.tf), 0, 3)
    np.testing.assert_allclose(sample.vibration[:, 0], expected, rtol=1e-9)


def test_the_hub_example_is_a_rotation_in_radians():
    spec = spec_mod.load(EXAMPLES / "hub_appendage_robust.toml")
    assert spec.unit == "rad" and spec.names == ("hub", "appendage") and spec.final_position == (0.1, 0.0)


def test_the_report_lists_the_plant():
    from jetshape.report import report
    from jetshape.solver.solution import PlantInfo

    doc = {**PAPER_CASE1, "plant": {**PAPER_CASE1["plant"], "names": ["hub", "tip"]}}
    page = report.plant_html(PlantInfo.of(spec_mod.parse(doc)))
    # w = sqrt(2) rad/s = 0.225079 Hz, modal gain 1/sqrt(2) at body 1
    assert "<td>mode 1</td><td>1.41421</td><td>0.225079</td><td>0</td><td>+0.707107</td><td>yes</td>" in page
    assert "Move: hub 1, tip 1 (m or rad)" in page and "computed from M and K" in page
