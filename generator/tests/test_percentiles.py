"""The streaming percentiles against numpy's on every value kept: within the stated relative error, extremes exact."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from jetshape.campaigns import percentiles as P

PERCENTS = [0.0, 1.0, 50.0, 99.0, 99.73, 100.0]


def _stream(values, chunk):
    s = P.Stream()
    for first in range(0, len(values), chunk):
        s.add(P.Sketch.of(values[first:first + chunk], first))
    return s


def _check(values, chunk):
    s = _stream(values, chunk)
    assert s.count == len(values) and s.counts.sum() == len(values)
    assert s.greatest == values.max() and s.greatest_at == int(np.argmax(values)) and s.least == values.min()
    exact = np.percentile(values, PERCENTS)
    got = s.percentiles(PERCENTS)
    # The stated bound, and an absolute 2^LOW_EXPONENT for values below the histogram's range. The bound is
    # reached (a value at its bin's lower edge), so the few roundings of the interpolation and of numpy's
    # own percentile may exceed it by some ulps: 1e-12 relative covers them.
    bound = P.RELATIVE_ERROR * exact * (1 + 1e-12) + 2.0 ** P.LOW_EXPONENT
    assert np.all(np.abs(got - exact) <= bound), (got, exact)


def test_a_value_at_its_bins_lower_edge_interpolated_from_zero_is_within_the_bound():
    """[0, 1, 2] at 1 %: 0.02 x the midpoint of 1's bin, 2^-11 relative off, as the bound allows."""
    _check(np.array([0.0, 1.0, 2.0]), 1)


finite = st.floats(min_value=0.0, max_value=1e18, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(finite, st.floats(min_value=0.0, max_value=1e-21), st.just(0.0)), min_size=1, max_size=300),
       st.integers(min_value=1, max_value=64))
def test_percentiles_of_any_values_are_within_the_stated_error(values, chunk):
    _check(np.array(values, dtype=float), chunk)


def test_percentiles_of_a_million_lognormal_values_in_any_chunking():
    values = np.random.default_rng(5).lognormal(-4.0, 1.5, 1_000_000)
    _check(values, 32768)
    a, b = _stream(values, 32768), _stream(values, 1000)
    assert np.array_equal(a.counts, b.counts) and a.greatest_at == b.greatest_at


def test_a_bin_is_one_part_in_1024_of_its_values():
    """Consecutive bin edges differ by 2^-10 relative: read the edges back from the bits."""
    x = np.array([1.0, 1.0 + 2.0 ** -10, 1.5, 2.0 ** -64, 2.0 ** 63])
    bins = P.bins_of(x)
    assert bins[1] == bins[0] + 1
    assert P.bins_of(np.array([np.nextafter(1.0 + 2.0 ** -10, 0)]))[0] == bins[0]
    assert P.bins_of(np.array([0.0, 2.0 ** -65]))[0] == 0 and bins[3] == 1
    assert P.bins_of(np.array([2.0 ** 64, np.inf]))[0] == P.BINS - 1
    assert np.all(np.abs(P.midpoints(bins[:3]) - x[:3]) <= P.RELATIVE_ERROR * x[:3])
