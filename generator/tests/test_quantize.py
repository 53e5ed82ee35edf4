"""Quantization: rounding rule, delays, minimum on/off times, opposite jets, figures."""
import dataclasses
import importlib.util
import math
import re
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest

from jetshape import cli
from jetshape.onboard import envelope
from jetshape.schedule import quantize
from jetshape.model import response
from jetshape.util.errors import QualityError
from jetshape.model.spec import SpecError, load

from conftest import EXAMPLES

pytestmark = pytest.mark.numerical


def spec_with(name, **timing):
    s = load(EXAMPLES / f"{name}.toml")
    return dataclasses.replace(s, timing=dataclasses.replace(s.timing, **timing))


def half_up(q: Fraction) -> int:
    """Round half up on an exact rational: the reference for nearest_tick."""
    return math.floor(q + Fraction(1, 2))


# ------------------------------------------------------------ integer rules


@pytest.mark.parametrize(
    "x, k",
    [(0.0, 0), (2.0, 2), (2.5, 3), (3.5, 4), (2.4999999999999996, 2), (0.49999999999999994, 0), (711.5, 712), (1e9 + 0.5, 1e9 + 1)],
)
def test_nearest_tick_rounds_half_up_on_the_exact_fraction(x, k):
    assert quantize.nearest_tick(x) == k
    assert quantize.nearest_tick(x) == half_up(Fraction(x))


def test_nearest_tick_is_not_floor_of_x_plus_half():
    x = 0.49999999999999994  # x + 0.5 rounds to 1.0 in double
    assert math.floor(x + 0.5) == 1 and quantize.nearest_tick(x) == 0


def test_timing_ticks_read_the_decimal_the_user_wrote():
    t = spec_with("paper_case1", tick_rate=1000, min_on_time=0.02, min_off_time=0.0201).timing
    assert t.ticks_at_least(0.02) == t.min_on_ticks == 20  # ceil(0.02 * 1000) on the double could be 21
    assert t.ticks_at_least(0.0201) == t.min_off_ticks == 21
    assert t.ticks_at_least(0.0) == 0
    assert spec_with("paper_case1", tick_rate=100).timing.ticks_at_least(0.015) == 2


# ---------------------------------------------------------------- nearest


def test_nearest_ticks_follow_the_rule_with_delay_compensation(paper_solutions):
    sol = paper_solutions["paper_case1"]
    s = spec_with("paper_case1", tick_rate=100, open_delay=0.004, close_delay=0.006, quantization="nearest")
    sched = quantize.quantize(s, sol)
    # Reference, built directly from the switch times: pos closes then neg opens
    # at each switch; a closing is commanded close_delay earlier, an opening
    # open_delay earlier, tick 0 being the first command.
    want = [(0, 0b01)]
    times = [float(t) for t in sol.times]
    on = 0b01
    for t in times[1:-1]:
        close = half_up(Fraction(t - 0.002) * 100)
        open_ = half_up(Fraction(t) * 100)
        off_mask = 0
        nxt = 0b10 if on == 0b01 else 0b01
        want += [(close, off_mask)] if close < open_ else []
        want += [(max(open_, close), nxt)]
        on = nxt
    want.append((half_up(Fraction(times[-1] - 0.002) * 100), 0))
    assert list(zip(sched.ticks, sched.masks)) == want


def test_without_delays_a_reversal_is_one_edge(paper_solutions):
    sol = paper_solutions["paper_case1_robust"]
    s = spec_with("paper_case1_robust", tick_rate=1000, open_delay=0.0, close_delay=0.0, quantization="nearest")
    sched = quantize.quantize(s, sol)
    assert list(sched.ticks) == [half_up(Fraction(float(t)) * 1000) for t in sol.times]
    assert list(sched.masks) == [1, 2, 1, 2, 1, 2, 0]


def test_delays_are_compensated_physical_edges_within_half_a_tick(paper_solutions):
    sol = paper_solutions["paper_case2_robust"]
    s = spec_with("paper_case2_robust", tick_rate=1000, open_delay=0.0043, close_delay=0.0121, quantization="nearest")
    sched = quantize.quantize(s, sol)
    # Commanded ticks are earlier than the solution by the delays...
    assert sched.ticks[1] == half_up((Fraction(float(sol.times[1])) + Fraction(0.0043) - Fraction(0.0121)) * 1000)
    # ...so that the physical transitions land on the solution's times.
    assert len(sched.input_times) == len(sol.times)
    assert np.max(np.abs(sched.input_times - sol.times)) <= 0.5e-3 + 1e-12
    np.testing.assert_array_equal(sched.input_levels, sol.levels)


# --------------------------------------------------------- opposite jets


def masks_never_open_opposite(sched, s):
    pos, neg = s.jets.side_mask(1), s.jets.side_mask(-1)
    return all(not (m & pos and m & neg) for m in sched.masks)


@pytest.mark.parametrize("policy", ["nearest", "optimized"])
def test_opening_never_precedes_the_opposite_closing(paper_solutions, policy):
    # open_delay > close_delay would command the opening of the negative jets
    # before the closing of the positive ones; the quantizer holds it back.
    sol = paper_solutions["paper_case1_robust"]
    s = spec_with("paper_case1_robust", open_delay=0.009, close_delay=0.002, quantization=policy)
    sched = quantize.quantize(s, sol)
    assert masks_never_open_opposite(sched, s)
    # Every reversal is a single commanded edge (the closing tick).
    assert list(sched.masks) == [1, 2, 1, 2, 1, 2, 0]


def test_one_sided_pair_may_overlap_by_design(paper_solutions):
    # Case 2 robust fires both jets together for a while (u1 = +1, u2 = -1).
    sched = quantize.quantize(load(EXAMPLES / "paper_case2_robust.toml"), paper_solutions["paper_case2_robust"])
    assert 0b11 in sched.masks


# --------------------------------------------------- minimum on/off times


def test_short_pulse_is_an_error_naming_the_key_pulse_and_shortfall(paper_solutions):
    s = spec_with("paper_case1_robust", min_on_time=0.8)
    with pytest.raises(SpecError) as e:
        quantize.quantize(s, paper_solutions["paper_case1_robust"])
    assert e.value.path == "timing.min_on_time"
    # Pulse 1 of the positive jets is commanded from tick 0 to its closing,
    # close_delay - open_delay = 2 ms before the first switch time.
    close = half_up((Fraction(float(paper_solutions["paper_case1_robust"].times[1])) - Fraction(0.002)) * 1000)
    assert "pulse 1 of the positive jets (thr_pos)" in e.value.message
    assert f"lasts {close} ticks" in e.value.message
    assert f"{800 - close} ticks ({(800 - close) / 1000:.6g} s) short of 0.8 s (800 ticks)" in e.value.message


def test_short_gap_is_an_error_naming_the_key(paper_solutions):
    # u1's pulses are at 0..0.427 and 2.113..2.546 s: a gap of about 1.686 s.
    s = spec_with("paper_case2_robust", min_off_time=2.0)
    with pytest.raises(SpecError) as e:
        quantize.quantize(s, paper_solutions["paper_case2_robust"])
    assert e.value.path == "timing.min_off_time"
    assert "the gap after pulse 1 of the positive jets (thr_body1)" in e.value.message
    assert "short of 2 s (2000 ticks)" in e.value.message


def test_a_pulse_rounded_away_is_an_error_even_without_a_minimum(paper_solutions):
    # At 1 Hz u1's first pulse (0 .. 0.427 s) opens and closes at tick 0.
    s = spec_with("paper_case2_robust", tick_rate=1, min_on_time=0.0, min_off_time=0.0)
    with pytest.raises(SpecError) as e:
        quantize.quantize(s, paper_solutions["paper_case2_robust"])
    assert e.value.path == "timing.tick_rate"
    assert "switch twice in one tick" in e.value.message


# ---------------------------------------------------------- optimized


def test_optimized_never_costs_more_than_nearest_and_stays_on_floor_or_ceiling(paper_solutions):
    for name in ("paper_case1_robust", "paper_case2_robust"):
        for rate in (100, 1000):
            s = spec_with(name, tick_rate=rate, quantization="optimized")
            sol = paper_solutions[name]
            sched = quantize.quantize(s, sol)
            assert sched.after.cost <= sched.nearest.cost
            trans = quantize.transitions(sol.times, sol.levels, s.jets, s.timing)
            for tr in trans:
                # The tick commanding this transition: the edge where its side changes.
                assert any(abs(k - tr.x) < 1 for k in sched.ticks)


def test_optimized_is_deterministic(paper_solutions):
    s = load(EXAMPLES / "paper_case1_robust.toml")
    a = quantize.quantize(s, paper_solutions["paper_case1_robust"])
    b = quantize.quantize(s, paper_solutions["paper_case1_robust"])
    assert (a.ticks, a.masks, a.after) == (b.ticks, b.masks, b.after)


# ------------------------------------------------------------- figures


def physical_input_from_masks(sched, s):
    """Independent path: replay the commanded masks through the valve delays."""
    pos, neg = s.jets.side_mask(1), s.jets.side_mask(-1)
    d_open, d_close = s.timing.open_delay, s.timing.close_delay
    events = []
    prev = 0
    for k, m in zip(sched.ticks, sched.masks):
        for side, bits in ((1, pos), (-1, neg)):
            was, now = bool(prev & bits), bool(m & bits)
            if was != now:
                events.append((k / s.timing.tick_rate - d_open + (d_open if now else d_close), side, now))
        prev = m
    events.sort()
    times, levels, state = [], [], {1: 0.0, -1: 0.0}
    n_in = s.plant.n_inputs
    for tau, side, now in events:
        state[side] = 1.0 if now else 0.0
        u = np.zeros(n_in)
        u[0] += state[1]
        u[n_in - 1] -= state[-1]
        if times and times[-1] == tau:
            levels[-1] = u
        else:
            times.append(tau)
            levels.append(u)
    return np.array(times), np.array(levels)


@pytest.mark.parametrize("name", ["paper_case1_robust", "paper_case2_robust"])
def test_after_figures_are_those_of_the_commanded_masks(paper_solutions, name):
    s = load(EXAMPLES / f"{name}.toml")
    sched = quantize.quantize(s, paper_solutions[name])
    t, u = physical_input_from_masks(sched, s)
    d = abs(s.plant.rigid_target)
    amp = response.residual_amplitude(s.plant, t, u) / d
    pos, vel = response.rigid_error(s.plant, t, u)
    np.testing.assert_allclose(sched.after.vibration, amp, rtol=1e-12)
    assert sched.after.position_error == pytest.approx(pos / d, rel=1e-12, abs=1e-15)
    band = response.sensitivity_curve(s.plant, t, u, np.linspace(0.9, 1.1, 21))
    assert sched.after.band_rms == pytest.approx(math.sqrt(np.mean(np.sum(band**2, axis=1))) / d, rel=1e-12)
    # Before quantization the solution has (numerically) no residual vibration.
    assert max(sched.before.vibration) < 1e-12


# ------------------------------------------------------- figure limits


def test_the_examples_pass_the_default_limits_with_margin(paper_solutions):
    for name, sol in paper_solutions.items():
        s = load(EXAMPLES / f"{name}.toml")
        t, u = physical_input_from_masks(quantize.quantize(s, sol), s)
        d = abs(s.plant.rigid_target)
        vib = response.residual_amplitude(s.plant, t, u) / d
        pos, vel = response.rigid_error(s.plant, t, u)
        assert max(vib) < s.timing.max_residual_vibration / 10, name
        assert abs(pos / d) < s.timing.max_position_error / 5, name
        assert abs(vel * sol.tf / d) < s.timing.max_velocity_error / 2, name


# (example, [timing] changes, the limit that refuses it)
DISTORTED = [
    ("paper_case1_robust", dict(open_delay=0.5, close_delay=0.0), "timing.max_residual_vibration"),
    ("paper_case1_robust", dict(open_delay=0.05, close_delay=0.0), "timing.max_position_error"),
    ("paper_case1", dict(open_delay=0.05, close_delay=0.0), "timing.max_velocity_error"),
    ("paper_case1_robust", dict(tick_rate=1, min_on_time=0.0, min_off_time=0.0), "timing.max_residual_vibration"),
    ("paper_case1", dict(max_position_error=1e-3), "timing.max_position_error"),
    ("paper_case1", dict(max_velocity_error=1e-3), "timing.max_velocity_error"),
]


@pytest.mark.parametrize("name, changes, key", DISTORTED, ids=[f"{d[0]}:{d[2]}:{sorted(d[1])[0]}" for d in DISTORTED])
def test_a_schedule_above_a_limit_is_refused_naming_figure_value_and_limit(paper_solutions, name, changes, key):
    s = spec_with(name, **changes)
    with pytest.raises(QualityError) as e:
        quantize.quantize(s, paper_solutions[name])
    # The figure, independently: the same rounding with every limit out of the way, replayed from its masks.
    loose = dataclasses.replace(s.timing, max_residual_vibration=1e3, max_position_error=1e3, max_velocity_error=1e3)
    sched = quantize.quantize(dataclasses.replace(s, timing=loose), paper_solutions[name])
    t, u = physical_input_from_masks(sched, s)
    d = abs(s.plant.rigid_target)
    pos, vel = response.rigid_error(s.plant, t, u)
    figure = {"timing.max_residual_vibration": max(response.residual_amplitude(s.plant, t, u)) / d,
              "timing.max_position_error": pos / d,
              "timing.max_velocity_error": vel * paper_solutions[name].tf / d}[key]
    limit = getattr(s.timing, key.split(".")[1])
    assert e.value.key == key and e.value.limit == limit
    assert e.value.value == pytest.approx(figure, rel=1e-9) and abs(figure) > limit
    assert f"{key}: " in str(e.value) and f"{figure:.3g} of the move, above the limit {limit:g}" in str(e.value)


def test_a_pulse_shorter_than_the_delay_difference_is_refused(paper_solutions):
    # open_delay - close_delay = 1 s: each reversal holds the opening back to the closing,
    # commanded 1 s late, so pulse 3 (0.944 s commanded) would end before its valve opens.
    s = spec_with("paper_case1_robust", open_delay=1.0, close_delay=0.0)
    with pytest.raises(SpecError) as e:
        quantize.quantize(s, paper_solutions["paper_case1_robust"])
    assert e.value.path == "timing.open_delay" and "the valves would close before they open" in e.value.message
    tau = [float(t) for t in paper_solutions["paper_case1_robust"].times]
    # pulse 3 runs from edge 4 to edge 5; both of its commands are 1 s late (the opening held to a closing)
    commanded = half_up(Fraction(tau[5]) * 1000 + 1000) - half_up(Fraction(tau[4]) * 1000 + 1000)
    assert commanded < 1000 and f"pulse 3 of the positive jets (thr_pos) is commanded for {commanded} ticks" in e.value.message


def test_a_gap_shorter_than_the_delay_difference_is_refused():
    # Coasting 0.1 ms between two positive pulses, 1 kHz, close_delay 2.5 ms: the closing at
    # 10 ms is commanded at x = 10 - 2.5 = 7.5, tick 8, and takes effect at 10.5 ms; the opening
    # at 10.1 ms is commanded at x = 10.1, tick 10, and takes effect at 10 ms, before it.
    s = spec_with("paper_case1", tick_rate=1000, min_on_time=0.0, min_off_time=0.0,
                  open_delay=0.0, close_delay=0.0025, quantization="nearest", max_residual_vibration=1e3,
                  max_position_error=1e3, max_velocity_error=1e3)
    coast = SimpleNamespace(times=np.array([0.0, 0.0100, 0.0101, 0.02]), levels=np.array([[1.0], [0.0], [1.0], [0.0]]))
    with pytest.raises(SpecError) as e:
        quantize.quantize(s, coast)
    assert e.value.path == "timing.close_delay" and "open again before they close" in e.value.message


def test_an_opening_waits_for_the_opposite_closing_across_a_coast():
    # +1, coast 0.2 s, -1: with open_delay 0.5 s the positive closing is commanded at
    # x = 1.5 (tick 2), the negative opening at x = 1.2 (tick 1) at 1 Hz: held to tick 2.
    s = spec_with("paper_case1", tick_rate=1, min_on_time=0.0, min_off_time=0.0,
                  open_delay=0.5, close_delay=0.0, quantization="nearest", max_residual_vibration=1e3,
                  max_position_error=1e3, max_velocity_error=1e3)
    coast = SimpleNamespace(times=np.array([0.0, 1.0, 1.2, 3.2]), levels=np.array([[1.0], [0.0], [-1.0], [0.0]]))
    sched = quantize.quantize(s, coast)
    assert list(zip(sched.ticks, sched.masks)) == [(0, 0b01), (2, 0b10), (4, 0)]


def test_a_figure_that_is_not_a_number_is_above_every_limit():
    timing = load(EXAMPLES / "paper_case1.toml").timing
    nan = quantize.Figures(vibration=(float("nan"),), band_rms=0.0, band_max=0.0, position_error=0.0, velocity_error=0.0)
    with pytest.raises(QualityError) as e:
        quantize.check_figures(nan, timing)
    assert e.value.key == "timing.max_residual_vibration"


IDS = ["--spacecraft-id", "7", "--table-id", "1", "--version", "3", "--thruster-config", "0x22"]


def _spec_file(tmp_path, name, **timing):
    text = (EXAMPLES / f"{name}.toml").read_text()
    for key, value in timing.items():
        text = re.sub(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M)
    p = tmp_path / "spec.toml"
    p.write_text(text)
    return p


def _commands(tmp_path, spec_file):
    out = tmp_path / "out"
    yield "generate", ["generate", str(spec_file), "-o", str(out)]
    yield "uplink", ["uplink", str(spec_file), "-o", str(out), *IDS, "--limits-out", str(tmp_path / "l.json")]
    if importlib.util.find_spec("matplotlib"):
        yield "report", ["report", str(spec_file), "-o", str(out)]


def test_generate_uplink_and_report_exit_3_above_a_limit_and_write_nothing(tmp_path, capsys, monkeypatch):
    def no_check(*args, **kwargs):
        raise AssertionError("the [onboard] envelope was checked for a schedule that is refused")

    monkeypatch.setattr(envelope, "check", no_check)  # the refusal comes first, not after a minute's check
    spec_file = _spec_file(tmp_path, "paper_case1_robust", open_delay="0.5", close_delay="0.0")
    for command, argv in _commands(tmp_path, spec_file):
        assert cli.main(argv) == 3, command
        err = capsys.readouterr().err
        assert "quantized schedule rejected, nothing written: timing.max_residual_vibration: " in err, (command, err)
        assert "above the limit 0.02" in err
        assert [p.name for p in tmp_path.iterdir()] == ["spec.toml"], command


def test_a_band_that_would_underflow_exits_2_in_every_command(tmp_path, capsys):
    spec_file = _spec_file(tmp_path, "paper_case1_robust", rounding_band="[5e-324, 10.0]")
    for command, argv in _commands(tmp_path, spec_file):
        assert cli.main(argv) == 2, command
        assert "timing.rounding_band[0]: must be >= 0.1 and <= 10 (got 5e-324)" in capsys.readouterr().err, command
        assert [p.name for p in tmp_path.iterdir()] == ["spec.toml"], command
