"""Property tests of quantization: generated [timing] and [jets] for the paper's solutions
and for generated bang-bang inputs. Every schedule keeps the rules, checked here from its
masks alone (ticks strictly increasing from 0, each side's jets together, opposing jets
never open together, every jet off at the end, every pulse and gap at least its minimum,
no pulse lost); a schedule that cannot keep them is a SpecError naming the key, one whose
figures break a limit a QualityError naming the limit."""
import math
import re
import tomllib
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from jetshape.schedule import quantize
from jetshape.model import spec as spec_mod
from jetshape.util.errors import QualityError, SpecError
from conftest import EXAMPLES

PROPERTY = settings(max_examples=120, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
SPEC_ERRORS = {"timing.tick_rate", "timing.min_on_time", "timing.min_off_time", "timing.open_delay", "timing.close_delay"}
LIMITS = {"timing.max_residual_vibration", "timing.max_position_error", "timing.max_velocity_error"}
PAPER = ["paper_case1", "paper_case1_robust", "paper_case2", "paper_case2_robust"]
SCHEDULER_MAX_TICK = 2**30 - 1  # JET_MAX_TICK, docs/table-format.md

# ------------------------------------------------------------------ strategies

seconds = st.sampled_from([0.0, 0.001, 0.004, 0.006, 0.02, 0.1]) | st.floats(0.0, 0.3)


@st.composite
def timings(draw) -> dict:
    lo = draw(st.sampled_from([0.9, 1.0]) | st.floats(0.5, 1.5))
    hi = lo + draw(st.sampled_from([0.0, 0.2]) | st.floats(0.0, 0.5))
    return {
        "tick_rate": draw(st.sampled_from([1, 3, 10, 100, 1000, 4096, 10**6]) | st.integers(1, 10**6)),
        "min_on_time": draw(seconds),
        "min_off_time": draw(seconds),
        "open_delay": draw(seconds | st.sampled_from([0.5, 1.0])),
        "close_delay": draw(seconds | st.sampled_from([0.5, 1.0])),
        "quantization": draw(st.sampled_from(["nearest", "optimized"])),
        "rounding_band": [lo, hi],
        "rounding_band_points": 1 if lo == hi else draw(st.integers(2, 9)),
    }


@st.composite
def jet_sets(draw) -> dict:
    n_pos, n_neg = draw(st.integers(1, 3)), draw(st.integers(1, 3))
    bits = draw(st.permutations(range(32)))[: n_pos + n_neg]
    return {"positive": [f"p{i}" for i in range(n_pos)], "negative": [f"n{i}" for i in range(n_neg)],
            "positive_bits": bits[:n_pos], "negative_bits": bits[n_pos:]}


def make_spec(name: str, timing: dict, jets: dict, loose: bool):
    doc = tomllib.loads((EXAMPLES / f"{name}.toml").read_text())
    doc.pop("onboard", None)
    doc["timing"], doc["jets"] = dict(timing), jets
    if loose:  # a generated input is no solution: its figures are large, the rules are what is tested
        doc["timing"].update(max_residual_vibration=1000, max_position_error=1000, max_velocity_error=1000)
    return spec_mod.parse(doc)


@st.composite
def bang_bang(draw, two_sided: bool):
    """Edge times and levels of a generated input: every level held 1 ms to 3 s, the last edge all off."""
    choices = [(1.0,), (-1.0,), (0.0,)] if two_sided else [(a, b) for a in (0.0, 1.0) for b in (0.0, -1.0)]
    levels = [draw(st.sampled_from([c for c in choices if any(c)]))]
    for _ in range(draw(st.integers(0, 7))):
        levels.append(draw(st.sampled_from([c for c in choices if c != levels[-1]])))
    if not any(levels[-1]):
        levels.pop()
    durations = draw(st.lists(st.floats(1e-3, 3.0), min_size=len(levels), max_size=len(levels)))
    times = np.concatenate([[0.0], np.cumsum(durations)])
    return SimpleNamespace(times=times, levels=np.array(levels + [(0.0,) * len(levels[0])]))


# --------------------------------------------------------- the rules, from masks


def limit(seconds_: float, rate: int) -> int:
    return math.ceil(Fraction(str(seconds_)) * rate)


def side_pulses(masks, ticks, side_mask) -> list[tuple[int, int]]:
    pulses, start = [], None
    for k, m in zip(ticks, masks):
        on = m & side_mask
        assert on in (0, side_mask), f"tick {k}: the jets of one side switch together ({m:#x})"
        if on and start is None:
            start = k
        elif not on and start is not None:
            pulses.append((start, k))
            start = None
    assert start is None, "every jet is off at the end"
    return pulses


def solution_pulses(levels: np.ndarray, column: int, sign: float) -> int:
    on = [float(u[column]) * sign > 0 for u in levels]
    return sum(1 for a, b in zip([False] + on, on) if b and not a)


def check_rules(sched, spec, solution) -> None:
    ticks, masks = list(sched.ticks), list(sched.masks)
    assert ticks[0] == 0 and all(b > a for a, b in zip(ticks, ticks[1:])), ticks
    assert ticks[-1] <= SCHEDULER_MAX_TICK and masks[-1] == 0
    pos, neg = spec.jets.side_mask(1), spec.jets.side_mask(-1)
    assert all(m & ~(pos | neg) == 0 for m in masks)
    if spec.actuator == "two-sided":
        assert not any(m & pos and m & neg for m in masks), "opposing jets commanded open together"
    rate, t = spec.timing.tick_rate, spec.timing
    negative_column = 0 if spec.actuator == "two-sided" else 1
    for side_mask, column, sign in ((pos, 0, 1.0), (neg, negative_column, -1.0)):
        pulses = side_pulses(masks, ticks, side_mask)
        assert len(pulses) == solution_pulses(solution.levels, column, sign), "a pulse was lost or split"
        assert all(b - a >= limit(t.min_on_time, rate) for a, b in pulses), (pulses, t.min_on_time)
        assert all(c - b >= limit(t.min_off_time, rate) for (_, b), (c, _) in zip(pulses, pulses[1:])), (pulses, t.min_off_time)


def quantize_or_refuse(spec, solution):
    """The schedule, checked; or the key of the refusal, checked to be named and justified."""
    try:
        sched = quantize.quantize(spec, solution)
    except SpecError as e:
        assert e.path in SPEC_ERRORS and "\n" not in str(e), str(e)
        if e.path in ("timing.min_on_time", "timing.min_off_time"):
            lasts, minimum = map(int, re.search(r"lasts (\d+) ticks .* \((\d+) ticks\)$", e.message).groups())
            seconds_ = getattr(spec.timing, e.path.split(".")[1])
            assert lasts < minimum == limit(seconds_, spec.timing.tick_rate), e.message
        return e.path
    except QualityError as e:
        assert e.key in LIMITS and not abs(e.value) <= e.limit, str(e)
        return e.key
    check_rules(sched, spec, solution)
    return sched


@pytest.mark.slow
@PROPERTY
@given(name=st.sampled_from(PAPER), timing=timings(), jets=jet_sets())
def test_paper_solutions_under_generated_timing(paper_solutions, name, timing, jets):
    spec = make_spec(name, timing, jets, loose=False)
    outcome = quantize_or_refuse(spec, paper_solutions[name])
    event(outcome if isinstance(outcome, str) else f"scheduled ({timing['quantization']})")


@PROPERTY
@given(two_sided=st.booleans(), data=st.data(), timing=timings(), jets=jet_sets())
def test_generated_inputs_under_generated_timing(two_sided, data, timing, jets):
    spec = make_spec("paper_case1" if two_sided else "paper_case2", timing, jets, loose=True)
    outcome = quantize_or_refuse(spec, data.draw(bang_bang(two_sided)))
    event(outcome if isinstance(outcome, str) else f"scheduled ({timing['quantization']})")


def test_the_properties_see_both_outcomes(paper_solutions):
    """The generated cases are not all refused: the paper's own timing passes, a 1 Hz tick does not."""
    jets = {"positive": ["p"], "negative": ["n"], "positive_bits": [0], "negative_bits": [1]}
    own = tomllib.loads((EXAMPLES / "paper_case1_robust.toml").read_text())["timing"]
    sched = quantize_or_refuse(make_spec("paper_case1_robust", own, jets, False), paper_solutions["paper_case1_robust"])
    # closings are commanded 2 ms (close_delay - open_delay) before the openings of each reversal
    assert list(sched.masks) == [1, 0, 2, 0, 1, 0, 2, 0, 1, 0, 2, 0]
    coarse = dict(own, tick_rate=1, min_on_time=0.0, min_off_time=0.0)
    refused = quantize_or_refuse(make_spec("paper_case1_robust", coarse, jets, False), paper_solutions["paper_case1_robust"])
    assert refused == "timing.max_residual_vibration"
