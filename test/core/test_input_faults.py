"""Implausible inputs in the core: dropped and counted under their own names, state unchanged."""
import math

import numpy as np

from ppts_teleop.core.kalman_fusion import FusionConfig, HandFusion

import pytest


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf, 1e308, -2.0])
def test_a_hand_sample_that_is_not_a_place_is_not_fused(value):
    """Non-finite values (NaN, Inf) and places beyond any device (1e308 m, 2 m) are dropped."""
    fusion = HandFusion(FusionConfig())
    for k in range(10):
        assert fusion.add('left', 0.01 * k, [0.05, 0.0, 0.0])
    assert not fusion.add('left', 0.1, [value, 0.0, 0.0])
    counts = fusion.counters['left']
    finite = math.isfinite(value)
    assert counts['dropped_out_of_range'] == int(finite)
    assert counts['dropped_nonfinite'] == int(not finite)
    assert fusion.add('left', 0.11, [0.05, 0.0, 0.0])
    assert counts['accepted'] == 11
    position, _, _ = fusion.state_at(0.11)
    assert np.all(np.abs(np.asarray(position)) < 0.1), position
