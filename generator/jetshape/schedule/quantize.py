"""Schedule: a Solution quantized to timer ticks and mapped to jet masks.

docs/quantization.md states the rules this module implements; in short:

* Every change of a side's jets (the positive jets, the negative jets) is a
  *transition*. Its valve delay is compensated by commanding it earlier: an
  opening by `open_delay`, a closing by `close_delay`. Tick 0 is the first
  command, `open_delay` before the first thrust, so the physical time of a
  transition commanded at tick k is  tau = k / rate - open_delay + delay.
* The ideal (real) commanded tick of a transition at solution time t is
      x = (t + shift) * rate,  shift = 0.0 (opening), open_delay - close_delay (closing)
  in IEEE double, evaluated in that order.
* nearest: k = floor(x), then k + 1 if x - k >= 0.5 (ties go up). Computed on
  the floor and the exact fraction, never as floor(x + 0.5), which rounds
  0.49999999999999994 up.
* optimized: each transition takes floor(x) or floor(x) + 1, chosen by a
  deterministic local search from nearest (single flips, then pair flips,
  first improvement in a fixed order, until no move lowers the cost).
* two-sided only: an opening is never commanded before the last closing of
  the opposite jets that precedes it in the Solution (at the same edge, or at
  an earlier one when the input coasts at 0 in between); it is moved to that
  tick. Opposite jets are therefore never commanded open in the same tick.
* Minimum on/off times are checked on commanded ticks; a violation is a
  SpecError naming the key, the pulse and the shortfall. So is a pulse (a
  gap) shorter than open_delay - close_delay (close_delay - open_delay),
  which the delayed valves would not follow in order.
* The figures of the chosen rounding must stay within the spec's limits
  (timing.max_residual_vibration, max_position_error, max_velocity_error);
  otherwise a QualityError names the figure, its value and the limit.

Figures (before: the continuous Solution; after: the physical input that the
quantized, delayed valves produce) come from response.py's exact simulation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import response
from ..model.constants import MAX_TICK
from ..util.errors import QualityError
from ..model.plant import Plant
from .pulses import PulseTracker
from ..model.spec import Jets, Spec, SpecError, Timing

# Local-search bound: each accepted move strictly lowers the cost, so the
# search ends anyway; this only caps the work on pathological inputs.
MAX_ROUNDS = 200

SIDE_NAMES = {1: "positive", -1: "negative"}


@dataclass(frozen=True)
class Transition:
    edge: int  # index of the Solution edge it realises
    side: int  # +1 positive jets, -1 negative jets
    opens: bool
    t: float  # ideal physical time, s
    x: float  # ideal commanded tick (real)


@dataclass(frozen=True)
class Figures:
    """How well an input does its job, every figure relative to the move |D|.

    vibration: per flexible mode, residual amplitude at the nominal frequency.
    band_rms:  sqrt(mean over the band's scales s of sum_i A_i(s)^2) / |D|.
    band_max:  max over the band's scales of sqrt(sum_i A_i(s)^2) / |D|.
    position_error: (rigid position at the end - target) / |D|.
    velocity_error: rigid velocity at the end * t_f / |D| (t_f of the Solution).
    cost = band_rms^2 + position_error^2 + velocity_error^2 (what optimized minimises).
    """

    vibration: tuple[float, ...]
    band_rms: float
    band_max: float
    position_error: float
    velocity_error: float

    @property
    def cost(self) -> float:
        return self.band_rms**2 + self.position_error**2 + self.velocity_error**2

    def as_dict(self) -> dict:
        return {
            "vibration": list(self.vibration),
            "band_rms": self.band_rms,
            "band_max": self.band_max,
            "position_error": self.position_error,
            "velocity_error": self.velocity_error,
            "cost": self.cost,
        }


@dataclass(frozen=True)
class Schedule:
    ticks: tuple[int, ...]  # commanded edge ticks, strictly increasing from 0
    masks: tuple[int, ...]  # jet mask (u32) in force from each tick; the last is 0
    tick_rate: int  # Hz
    jets: Jets
    timing: Timing
    policy: str
    before: Figures  # the continuous Solution
    nearest: Figures  # nearest rounding (equals `after` for policy nearest)
    after: Figures  # the chosen rounding, delays included
    input_times: np.ndarray  # physical input the valves produce: s from the first thrust
    input_levels: np.ndarray  # (len(input_times), n_inputs)
    final_state: response.ModalState  # at input_times[-1]
    residual_amplitude: np.ndarray  # (n_flex,) modal units, nominal plant
    evaluations: int  # cost evaluations of the search (1 for nearest)

    @property
    def duration_ticks(self) -> int:
        return self.ticks[-1]

    @property
    def jet_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.jets.jets)

    @property
    def jet_bits(self) -> tuple[int, ...]:
        return tuple(j.bit for j in self.jets.jets)


# ------------------------------------------------------------- integer rules


def nearest_tick(x: float) -> int:
    """Round half up on the exact fraction (see the module docstring)."""
    k = math.floor(x)
    return k + 1 if x - k >= 0.5 else k


def commanded_x(t: float, opens: bool, timing: Timing) -> float:
    shift = 0.0 if opens else timing.open_delay - timing.close_delay
    return (t + shift) * float(timing.tick_rate)


def physical_time(k: int, opens: bool, timing: Timing) -> float:
    """Physical time (s from the first thrust) of a transition commanded at tick k."""
    delay = timing.open_delay if opens else timing.close_delay
    return k / timing.tick_rate - timing.open_delay + delay


# ---------------------------------------------------------------- transitions


def _side_inputs(jets: Jets) -> dict[int, int]:
    return {j.side: j.input for j in jets.jets}


def opposite(jets: Jets) -> bool:
    """True when the two sides push one input in opposite directions (two-sided)."""
    inputs = _side_inputs(jets)
    return inputs[1] == inputs[-1]


def side_states(levels: np.ndarray, jets: Jets) -> np.ndarray:
    """(E, 2) booleans: positive jets open, negative jets open, on each Solution interval."""
    inputs = _side_inputs(jets)
    pos, neg = levels[:, inputs[1]], levels[:, inputs[-1]]
    allowed = {0.0, 1.0, -1.0}
    if not set(np.unique(levels).tolist()) <= allowed:
        raise ValueError("a bang-bang Solution has levels in {-1, 0, +1} only")
    if inputs[1] != inputs[-1] and (np.any(pos < 0) or np.any(neg > 0)):
        raise ValueError("one-sided-pair: input 1 must be >= 0 and input 2 <= 0")
    return np.stack([pos > 0, neg < 0], axis=1)


def transitions(times: np.ndarray, levels: np.ndarray, jets: Jets, timing: Timing) -> list[Transition]:
    on = side_states(levels, jets)
    out = []
    prev = np.zeros(2, dtype=bool)
    for e in range(on.shape[0]):
        # Closings before openings within an edge: the repair and the mask
        # builder rely on nothing else, but a fixed order keeps output stable.
        for opens in (False, True):
            for col, side in ((0, 1), (1, -1)):
                if on[e, col] != prev[col] and bool(on[e, col]) == opens:
                    t = float(times[e])
                    out.append(Transition(e, side, opens, t, commanded_x(t, opens, timing)))
        prev = on[e]
    return out


def _variables(trans: list[Transition]) -> tuple[list[float], list[int]]:
    """One rounding decision per distinct (edge, x): simultaneous commands stay simultaneous."""
    xs, index, of = [], {}, []
    for tr in trans:
        key = (tr.edge, tr.x)
        if key not in index:
            index[key] = len(xs)
            xs.append(tr.x)
        of.append(index[key])
    return xs, of


def _transition_ticks(trans, var_of, var_ticks, two_sided: bool) -> list[int]:
    ticks = [var_ticks[v] for v in var_of]
    if two_sided:
        # An opening never precedes the opposite side's last closing before it: the
        # one of the same edge (a reversal), or of an earlier one (a coast between).
        # `trans` is in Solution order, closings first within an edge.
        last_closing = {}
        for i, tr in enumerate(trans):
            if not tr.opens:
                last_closing[tr.side] = ticks[i]
            elif -tr.side in last_closing:
                ticks[i] = max(ticks[i], last_closing[-tr.side])
    return ticks


# --------------------------------------------------------------- feasibility


def _side_sequence(trans, ticks, side) -> list[tuple[int, bool]]:
    """(tick, opens) of one side's transitions, in time order."""
    return sorted((ticks[i], tr.opens) for i, tr in enumerate(trans) if tr.side == side)


def violation(trans, ticks, jets: Jets, timing: Timing) -> SpecError | None:
    """The first rule the commanded ticks break, as the SpecError to raise, or None."""
    rate = timing.tick_rate
    if min(ticks) < 0:
        return SpecError("timing.close_delay", "exceeds open_delay by more than the first pulse lasts: a closing would be commanded before tick 0")
    if max(ticks) > MAX_TICK:
        return SpecError("timing.tick_rate", f"the maneuver lasts {max(ticks)} ticks, more than the scheduler's {MAX_TICK}")
    min_on, min_off = timing.min_on_ticks, timing.min_off_ticks
    for side in (1, -1):
        names = ", ".join(j.name for j in jets.jets if j.side == side)
        what = f"{SIDE_NAMES[side]} jets ({names})"
        seq = _side_sequence(trans, ticks, side)
        if any(b[0] <= a[0] for a, b in zip(seq, seq[1:])) or [o for _, o in seq] != [True, False] * (len(seq) // 2):
            return SpecError("timing.tick_rate", f"the {what} switch twice in one tick: the tick is too coarse for this schedule")
        # One side's jets switch together: the side is one jet to the valve rule.
        tracker = PulseTracker(1, min_on, min_off)
        fault = next(filter(None, (tracker.step(k, int(opens)) for k, opens in seq)), None)
        if fault is None:
            continue
        short = fault.minimum - fault.ticks
        if fault.rule == "E_MIN_ON":
            return SpecError(
                "timing.min_on_time",
                f"pulse {fault.pulse} of the {what}, commanded at tick {fault.start}, lasts {fault.ticks} ticks ({fault.ticks / rate:.6g} s): "
                f"{short} ticks ({short / rate:.6g} s) short of {timing.min_on_time:g} s ({min_on} ticks)",
            )
        return SpecError(
            "timing.min_off_time",
            f"the gap after pulse {fault.pulse} of the {what}, from tick {fault.start}, lasts {fault.ticks} ticks ({fault.ticks / rate:.6g} s): "
            f"{short} ticks ({short / rate:.6g} s) short of {timing.min_off_time:g} s ({min_off} ticks)",
        )
    return _delay_violation(trans, ticks, jets, timing)


def _delay_violation(trans, ticks, jets: Jets, timing: Timing) -> SpecError | None:
    """A side whose valves, with their delays, would not follow the commands in order:
    a pulse that ends (command plus close_delay) before it begins (plus open_delay), or
    a gap that ends before it begins. The physical input would then not be the one the
    masks command, and could end with a valve open."""
    for side in (1, -1):
        names = ", ".join(j.name for j in jets.jets if j.side == side)
        seq = _side_sequence(trans, ticks, side)
        for n, ((a, _), (b, _)) in enumerate(zip(seq[::2], seq[1::2]), 1):
            if not physical_time(b, False, timing) > physical_time(a, True, timing):
                return SpecError("timing.open_delay", f"pulse {n} of the {SIDE_NAMES[side]} jets ({names}) is commanded for "
                                 f"{b - a} ticks ({(b - a) / timing.tick_rate:.6g} s), less than open_delay - close_delay: "
                                 "the valves would close before they open")
        for n, ((b, _), (c, _)) in enumerate(zip(seq[1::2], seq[2::2]), 1):
            if not physical_time(c, True, timing) >= physical_time(b, False, timing):
                return SpecError("timing.close_delay", f"the gap after pulse {n} of the {SIDE_NAMES[side]} jets ({names}) is "
                                 f"commanded for {c - b} ticks ({(c - b) / timing.tick_rate:.6g} s), less than close_delay - "
                                 "open_delay: the valves would open again before they close")
    return None


# ----------------------------------------------------------- masks and input


def edges(trans, ticks, jets: Jets) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Commanded (ticks, masks): one edge per tick at which some side changes."""
    side_mask = {1: jets.side_mask(1), -1: jets.side_mask(-1)}
    state = {1: False, -1: False}
    out_ticks, out_masks = [], []
    for k in sorted(set(ticks)):
        for i, tr in enumerate(trans):
            if ticks[i] == k:
                state[tr.side] = tr.opens
        mask = (side_mask[1] if state[1] else 0) | (side_mask[-1] if state[-1] else 0)
        if opposite(jets):
            assert not (state[1] and state[-1]), f"opposite jets commanded open together at tick {k}"
        out_ticks.append(k)
        out_masks.append(mask)
    assert out_ticks[0] == 0 and out_masks[-1] == 0
    return tuple(out_ticks), tuple(out_masks)


def physical_input(trans, ticks, jets: Jets, timing: Timing, n_inputs: int) -> tuple[np.ndarray, np.ndarray]:
    """The piecewise-constant input the delayed valves produce (times from the first thrust)."""
    inputs = _side_inputs(jets)
    events = sorted((physical_time(ticks[i], tr.opens, timing), i) for i, tr in enumerate(trans))
    state = {1: False, -1: False}
    times, levels = [], []
    for tau, i in events:
        tr = trans[i]
        state[tr.side] = tr.opens
        u = np.zeros(n_inputs)
        u[inputs[1]] += 1.0 if state[1] else 0.0
        u[inputs[-1]] -= 1.0 if state[-1] else 0.0
        if times and times[-1] == tau:
            levels[-1] = u
        else:
            times.append(tau)
            levels.append(u)
    return np.asarray(times), np.asarray(levels)


# -------------------------------------------------------------------- figures


def band_scales(timing: Timing) -> np.ndarray:
    lo, hi = timing.rounding_band
    return np.linspace(lo, hi, timing.rounding_band_points) if timing.rounding_band_points > 1 else np.array([lo])


def figures(plant: Plant, times, levels, timing: Timing, tf: float) -> Figures:
    d = abs(plant.rigid_target)
    if plant.n_flex:
        nominal = response.residual_vibration(plant, times, levels)
        band = np.sum(response.residual_vibration(plant, times, levels, band_scales(timing)) ** 2, axis=1)
    else:
        nominal, band = np.zeros(0), np.zeros(1)
    pos, vel = response.rigid_error(plant, times, levels)
    return Figures(
        vibration=tuple(float(v) for v in nominal),
        band_rms=float(math.sqrt(np.mean(band))),
        band_max=float(math.sqrt(np.max(band))),
        position_error=pos / d,
        velocity_error=vel * tf / d,
    )


def check_figures(f: Figures, timing: Timing) -> None:
    """QualityError for the first figure above its limit (a NaN is above every limit)."""
    checks = [("timing.max_residual_vibration", f"the residual vibration of flexible mode {i}", v, timing.max_residual_vibration)
              for i, v in enumerate(f.vibration, 1)]
    checks += [("timing.max_position_error", "the rigid position error", f.position_error, timing.max_position_error),
               ("timing.max_velocity_error", "the rigid velocity error (times t_f)", f.velocity_error, timing.max_velocity_error)]
    for key, figure, value, limit in checks:
        if not abs(value) <= limit:
            raise QualityError(key, figure, value, limit)


# ---------------------------------------------------------------------- search


class _Problem:
    """Everything fixed while the rounding of each variable is chosen."""

    def __init__(self, plant: Plant, times, levels, jets: Jets, timing: Timing):
        self.plant, self.jets, self.timing = plant, jets, timing
        self.tf = float(times[-1])
        self.trans = transitions(times, levels, jets, timing)
        self.xs, self.var_of = _variables(self.trans)
        self.floor = [math.floor(x) for x in self.xs]
        # A variable whose x is a whole number has one candidate only.
        self.free = [i for i, x in enumerate(self.xs) if x != self.floor[i]]
        self.two_sided = opposite(jets)
        self.evaluations = 0

    def ticks(self, up: list[int]) -> list[int]:
        return _transition_ticks(self.trans, self.var_of, [f + u for f, u in zip(self.floor, up)], self.two_sided)

    def nearest(self) -> list[int]:
        return [nearest_tick(x) - f for x, f in zip(self.xs, self.floor)]

    def input(self, ticks):
        return physical_input(self.trans, ticks, self.jets, self.timing, self.plant.n_inputs)

    def figures(self, ticks) -> Figures:
        self.evaluations += 1
        return figures(self.plant, *self.input(ticks), self.timing, self.tf)

    def cost(self, up: list[int]) -> float:
        ticks = self.ticks(up)
        if violation(self.trans, ticks, self.jets, self.timing) is not None:
            return math.inf
        return self.figures(ticks).cost


def _local_search(p: _Problem, up: list[int]) -> list[int]:
    """Single, then pair flips from `up`, first improvement in index order, until none helps.

    Sound in the sense that matters: the result is feasible and its cost is
    never above the start's (every accepted move strictly lowers it); it is a
    local minimum for every single and pair flip, not a proven global one.
    """
    best = p.cost(up)
    moves = [(i,) for i in p.free] + [(i, j) for n, i in enumerate(p.free) for j in p.free[n + 1 :]]
    for _ in range(MAX_ROUNDS):
        for move in moves:
            trial = list(up)
            for i in move:
                trial[i] = 1 - trial[i]
            c = p.cost(trial)
            if c < best:
                up, best = trial, c
                break
        else:
            return up
    return up


def quantize(spec: Spec, solution) -> Schedule:
    """The Schedule of `solution` under the spec's [timing] and [jets].

    SpecError if they do not fit (a rule above), QualityError if the schedule
    they give breaks a figure limit.
    """
    spec.require_generation()
    timing, jets, plant = spec.timing, spec.jets, spec.plant
    p = _Problem(plant, solution.times, solution.levels, jets, timing)
    up = p.nearest()
    ticks = p.ticks(up)
    err = violation(p.trans, ticks, jets, timing)
    if err is not None:
        raise err
    nearest = p.figures(ticks)
    after = nearest
    if timing.quantization == "optimized":
        up = _local_search(p, up)
        ticks = p.ticks(up)
        after = p.figures(ticks)
    check_figures(after, timing)
    edge_ticks, masks = edges(p.trans, ticks, jets)
    in_t, in_u = p.input(ticks)
    return Schedule(
        ticks=edge_ticks,
        masks=masks,
        tick_rate=timing.tick_rate,
        jets=jets,
        timing=timing,
        policy=timing.quantization,
        before=figures(plant, solution.times, solution.levels, timing, p.tf),
        nearest=nearest,
        after=after,
        input_times=in_t,
        input_levels=in_u,
        final_state=response.final_state(plant, in_t, in_u),
        residual_amplitude=response.residual_amplitude(plant, in_t, in_u) if plant.n_flex else np.zeros(0),
        evaluations=p.evaluations,
    )
