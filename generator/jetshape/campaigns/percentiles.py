"""Percentiles of a stream of values >= 0 in bounded memory, within a stated relative error.

A campaign of 10^9 samples cannot keep its samples (8 GB per figure), and
exact percentiles need them all or a second pass. Instead each value is
counted in a fine logarithmic histogram read off its IEEE-754 bits: the
exponent and the top MANTISSA_BITS bits of the mantissa name its bin, so a
bin spans [a, a (1 + 2^-MANTISSA_BITS)) and its midpoint is within
RELATIVE_ERROR = 2^-(MANTISSA_BITS + 1) of every value in it. The count, the
least and the greatest value (with the index where the greatest first
occurs) are kept exactly.

A percentile is numpy's "linear" one, (1 - f) v[k] + f v[k+1] of the sorted
values, with each order statistic v[k] taken as the midpoint of its bin
(clamped to the exact least and greatest): so it is within RELATIVE_ERROR of
the exact percentile, relative to it, for values from 2^LOW_EXPONENT
(5.4e-20) to 2^HIGH_EXPONENT; a value below that range counts in one bin
[0, 2^LOW_EXPONENT) (an absolute error of at most that much), one above in
one bin up to the greatest. The bins are integers computed from the
values' bits, so the histogram of the same values is the same on any
machine and in any order of adding (no floating-point sum is involved).

A Sketch describes one chunk of values (its non-empty bins only, to travel
cheaply from a worker); a Stream adds sketches into dense counts (1 MB).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MANTISSA_BITS = 10
LOW_EXPONENT, HIGH_EXPONENT = -64, 64
RELATIVE_ERROR = 2.0 ** -(MANTISSA_BITS + 1)
# Bin 0 is [0, 2^LOW_EXPONENT), the last is [2^HIGH_EXPONENT, inf).
BINS = ((HIGH_EXPONENT - LOW_EXPONENT) << MANTISSA_BITS) + 2
_SHIFT = 52 - MANTISSA_BITS
_FIRST_KEY = (1023 + LOW_EXPONENT) << MANTISSA_BITS  # the key (top bits) of 2^LOW_EXPONENT


def bins_of(values: np.ndarray) -> np.ndarray:
    """The bin of each value (float64 >= 0)."""
    keys = np.ascontiguousarray(values, dtype=np.float64).view(np.int64) >> _SHIFT
    return np.clip(keys - (_FIRST_KEY - 1), 0, BINS - 1)


def _bin_floats(keys: np.ndarray) -> np.ndarray:
    return (keys.astype(np.int64) << _SHIFT).view(np.float64)


def midpoints(bins: np.ndarray) -> np.ndarray:
    """The midpoint of each bin (2^(LOW_EXPONENT - 1) for bin 0, inf for the last)."""
    keys = np.asarray(bins, dtype=np.int64) + (_FIRST_KEY - 1)
    lo, hi = _bin_floats(keys), _bin_floats(keys + 1)
    mid = lo + (hi - lo) / 2
    return np.where(bins == 0, 2.0 ** (LOW_EXPONENT - 1), np.where(bins == BINS - 1, np.inf, mid))


@dataclass(frozen=True)
class Sketch:
    """One chunk of values: its count, exact extremes and non-empty bins."""

    count: int
    least: float
    least_positive: float  # inf when no value is positive
    greatest: float
    greatest_at: int  # index (in the whole stream) of the first occurrence of `greatest`
    bins: np.ndarray  # the non-empty bins, ascending
    counts: np.ndarray  # how many values in each

    @staticmethod
    def of(values: np.ndarray, first_index: int) -> "Sketch":
        """The Sketch of `values`, the stream's values from index `first_index` on."""
        at = int(np.argmax(values))
        positive = values[values > 0]
        bins, counts = np.unique(bins_of(values), return_counts=True)
        return Sketch(int(values.shape[0]), float(np.min(values)), float(np.min(positive)) if positive.size else np.inf,
                      float(values[at]), first_index + at, bins.astype(np.int32), counts.astype(np.int64))


class Stream:
    """The sketches of a whole stream added up; its percentiles and a coarse histogram."""

    def __init__(self):
        self.count = 0
        self.least = np.inf
        self.least_positive = np.inf
        self.greatest = -np.inf
        self.greatest_at = -1
        self.counts = np.zeros(BINS, dtype=np.int64)

    def add(self, s: Sketch) -> None:
        if s.count == 0:
            return
        self.count += s.count
        self.least = min(self.least, s.least)
        self.least_positive = min(self.least_positive, s.least_positive)
        if s.greatest > self.greatest or (s.greatest == self.greatest and s.greatest_at < self.greatest_at):
            self.greatest, self.greatest_at = s.greatest, s.greatest_at
        np.add.at(self.counts, s.bins, s.counts)

    def order_statistics(self, ranks: np.ndarray) -> np.ndarray:
        """v[k] of the sorted values for each rank k, within RELATIVE_ERROR (the least and the greatest exact)."""
        ranks = np.asarray(ranks, dtype=np.int64)
        bins = np.searchsorted(np.cumsum(self.counts), ranks, side="right")
        v = np.clip(midpoints(bins), self.least, self.greatest)
        v = np.where(ranks == 0, self.least, v)
        return np.where(ranks == self.count - 1, self.greatest, v)

    def percentiles(self, q) -> np.ndarray:
        """numpy's linear percentiles q (in %) of the values, each within RELATIVE_ERROR of the exact one."""
        h = (self.count - 1) * np.asarray(q, dtype=float) / 100.0
        k = np.floor(h).astype(np.int64)
        f = h - k
        lo = self.order_statistics(k)
        hi = self.order_statistics(np.minimum(k + 1, self.count - 1))
        return lo + f * (hi - lo)

    def histogram(self, edges: np.ndarray) -> np.ndarray:
        """Counts in the coarse bins `edges` (ascending): each fine bin counted where its midpoint falls.

        A value below edges[0] counts in the first bin, one above edges[-1] in
        the last (np.histogram of the values clipped to the edges). A count
        can differ from the exact one by the values of the one fine bin that
        straddles each edge.
        """
        filled = np.flatnonzero(self.counts)
        mid = np.clip(midpoints(filled), self.least, self.greatest)
        where = np.clip(np.searchsorted(edges, mid, side="right") - 1, 0, len(edges) - 2)
        return np.bincount(where, weights=self.counts[filled], minlength=len(edges) - 1).astype(np.int64)
