"""Quantization: rounding rule, delays, minimum on/off times, opposite jets, figures."""
import dataclasses
import math
from fractions import Fraction

import numpy as np
import pytest

from jetshape import quantize, response
from jetshape.spec import SpecError, load

from conftest import EXAMPLES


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


def test_limit_ticks_reads_the_decimal_the_user_wrote():
    assert quantize.limit_ticks(0.02, 1000) == 20  # ceil(0.02 * 1000) on the double could be 21
    assert quantize.limit_ticks(0.0201, 1000) == 21
    assert quantize.limit_ticks(0.0, 1000) == 0
    assert quantize.limit_ticks(0.015, 100) == 2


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
