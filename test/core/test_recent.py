"""Recent keeps what deque(maxlen) keeps, and its percentiles are NumPy's over those values."""
from collections import deque

import numpy as np

from ppts_teleop.core.recent import BATCH, Recent

import pytest


@pytest.mark.parametrize('size', [1, 7, BATCH - 1, BATCH, BATCH + 3, 5000])
def test_keeps_the_last_values_in_order_like_a_bounded_deque(size):
    rng = np.random.default_rng(size)
    values = rng.normal(size=3 * BATCH + 11).tolist()
    kept, reference = Recent(size), deque(maxlen=size)
    for k, x in enumerate(values):
        kept.append(x)
        reference.append(x)
        if k % 997 == 0 or k in (BATCH - 1, BATCH, 2 * BATCH + 1):   # reads between batches
            assert len(kept) == len(reference)
            assert kept.values().tolist() == list(reference)
    assert len(kept) == len(reference) == min(size, len(values))
    assert kept.values().tolist() == list(reference) == list(kept)
    assert np.array_equal(np.asarray(kept), np.array(reference))
    p50, p99 = np.percentile(np.array(reference), (50, 99)).tolist()
    assert kept.p50_p99() == (p50, p99)     # the same values: the same figures, to the bit


def test_empty_gives_nan_and_a_size_below_one_is_refused():
    kept = Recent(3)
    assert len(kept) == 0 and not kept and kept.values().size == 0
    assert all(np.isnan(kept.p50_p99()))
    with pytest.raises(ValueError):
        Recent(0)


def test_memory_stays_bounded_without_reads():
    kept = Recent(10)
    for k in range(10 * BATCH):
        kept.append(float(k))
    assert len(kept._new) < BATCH and kept._ring.size == 10
    assert kept.values().tolist() == [float(k) for k in range(10 * BATCH - 10, 10 * BATCH)]


@pytest.mark.parametrize('size', [1, 2, 7, BATCH - 1, BATCH, BATCH + 3, 5000])
def test_quantiles_are_numpys_to_the_bit_at_every_read(size):
    """Reads between batches of every length; repeated values, ties, an inf: np's own figures."""
    rng = np.random.default_rng(1000 + size)
    kept, reference = Recent(size), deque(maxlen=size)
    assert np.isnan(kept.quantile(0.5)) and np.isnan(kept.median())
    reads = 0
    for batch in rng.integers(1, 3 * BATCH, size=12):
        values = np.round(rng.normal(size=batch), 1)   # rounded: many repeated values
        if batch % 5 == 0:
            values[0] = np.inf
        for x in values.tolist():
            kept.append(x)
            reference.append(x)
        ref = np.array(reference)
        assert kept.p50_p99() == tuple(np.percentile(ref, (50, 99)).tolist())
        assert kept.quantile(0.9) == float(np.percentile(ref, 90))
        assert kept.median() == float(np.median(ref))
        assert kept._sorted.tolist() == sorted(reference)
        reads += 1
    assert reads == 12


def test_a_nan_among_the_values_makes_every_quantile_nan_as_numpy_does():
    kept = Recent(50)
    for x in [1.0, float('nan'), 2.0, 3.0]:
        kept.append(x)
    assert all(np.isnan(kept.p50_p99())) and np.isnan(kept.median())
    reference = deque([1.0, float('nan'), 2.0, 3.0], maxlen=50)
    for k in range(60):          # read after each value: the NaN leaves the sorted copy
        kept.append(float(k % 7))
        reference.append(float(k % 7))
        expected = np.percentile(np.array(reference), (50, 99)).tolist()
        assert np.array_equal(kept.p50_p99(), expected, equal_nan=True)
    assert not any(np.isnan(kept.p50_p99()))
