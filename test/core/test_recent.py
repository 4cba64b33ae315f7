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
