"""The minimum on/off rule of the valves, once for the quantizer and the table validator.

A jet's pulse (open to close) lasts at least ``min_on`` ticks; the gap between
two pulses of one jet (close to the next open) at least ``min_off``. A jet's
first pulse needs no gap before it; a jet staying open across a mask change
is one pulse; pulses and gaps of exactly the minimum are valid.

quantize.violation() feeds each side's commanded transitions through it,
table.validation_result() each edge of an image (rules 18e/18f of
docs/table-format.md). The C runtime has the same rule once, in
firmware/jet_pulse.c; the differential tests of generator/tests/test_table.py
and the re-solver's grid tests hold the two to each other.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PulseFault:
    rule: str  # "E_MIN_ON" or "E_MIN_OFF"
    jet: int
    start: int  # tick the short pulse or gap began
    ticks: int  # how long it lasted
    minimum: int
    pulse: int  # 1-based: the short pulse (E_MIN_ON), or the pulse the short gap follows (E_MIN_OFF)


class PulseTracker:
    """Feed edges (tick, mask) in tick order; step() names the first jet an edge breaks the rule for."""

    def __init__(self, jet_count: int, min_on: int, min_off: int):
        self.jet_count, self.min_on, self.min_off = jet_count, min_on, min_off
        self.on_since = [0] * jet_count
        self.off_since = [0] * jet_count
        self.pulses = [0] * jet_count
        self.mask = 0

    def step(self, tick: int, mask: int) -> PulseFault | None:
        turned_off = self.mask & ~mask
        turned_on = mask & ~self.mask
        for j in range(self.jet_count):  # every closing first (rule 18e), then every opening (18f)
            if turned_off >> j & 1 and tick - self.on_since[j] < self.min_on:
                return PulseFault("E_MIN_ON", j, self.on_since[j], tick - self.on_since[j], self.min_on, self.pulses[j])
        for j in range(self.jet_count):
            if turned_on >> j & 1 and self.pulses[j] and tick - self.off_since[j] < self.min_off:
                return PulseFault("E_MIN_OFF", j, self.off_since[j], tick - self.off_since[j], self.min_off, self.pulses[j])
        for j in range(self.jet_count):
            if turned_on >> j & 1:
                self.on_since[j] = tick
                self.pulses[j] += 1
            if turned_off >> j & 1:
                self.off_since[j] = tick
        self.mask = mask
        return None
