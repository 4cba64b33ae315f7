"""Kalman fusion of the two hands: noise attenuation, asynchrony, drops, counters."""
import math

from filterpy.common import Q_continuous_white_noise
import numpy as np

from ppts_teleop.core.errors import ConfigError, DomainError
from ppts_teleop.core.kalman_fusion import FusionConfig, HandFusion
from ppts_teleop.core.operator import OperatorConfig, OperatorHand

import pytest

NOISE = 0.0005
DT = 0.005          # 200 Hz per hand


def _hands(**kwargs):
    # both hands draw the same circle in step (no speed variation), each with its own noise
    common = {'noise_std': NOISE, 'tremor_amplitude': 0.0, 'drift_amplitude': 0.0,
              'speed_variation': 0.0}
    common.update(kwargs)
    left = OperatorHand(OperatorConfig(seed=1, **common))
    right = OperatorHand(OperatorConfig(seed=2, **common))
    return left, right


def _run(fusion, left, right, t_end, phase_right=0.0025, skip=lambda side, t: False):
    for k in range(int(round(t_end / DT))):
        t = k * DT
        if not skip('left', t):
            fusion.add('left', t, left.sample(t))
        tr = t + phase_right
        if not skip('right', tr):
            fusion.add('right', tr, right.sample(tr))


def test_fused_error_smaller_than_each_hands_noise():
    left, right = _hands()
    fusion = HandFusion(FusionConfig(noise_left=NOISE, noise_right=NOISE))
    errors, raw = [], []
    for k in range(int(12.0 / DT)):
        t = k * DT
        fusion.add('left', t, left.sample(t))
        tr = t + 0.0025                                     # asynchronous: half a period apart
        fusion.add('right', tr, right.sample(tr))
        if t > 2.0:
            pos, vel, valid = fusion.state_at(tr)
            assert valid
            errors.append(pos - left.intended(tr)[0])
            raw.append(left.sample(tr) - left.intended(tr)[0])
    rms = np.sqrt(np.mean(np.square(errors), axis=0))
    rms_hand = np.sqrt(np.mean(np.square(raw), axis=0))
    assert np.all(rms_hand > 0.8 * NOISE)
    assert np.all(rms < 0.7 * rms_hand), (rms, rms_hand)
    assert fusion.counters['left']['accepted'] == fusion.counters['right']['accepted'] == 2400
    # velocity estimate follows the drawing (about 0.14 m/s)
    pos, vel, _ = fusion.state_at(12.0)
    assert np.linalg.norm(vel - left.intended(12.0)[1]) < 0.03


def test_late_samples_within_window_are_fused_in_order():
    left, right = _hands()
    # exact comparison: no online offset estimate (its average depends on the arrival order)
    in_order = HandFusion(FusionConfig(estimate_relative_offset=False))
    late = HandFusion(FusionConfig(reorder_window=0.05, estimate_relative_offset=False))
    for k in range(400):
        t = k * DT
        in_order.add('left', t, left.sample(t))
        in_order.add('right', t + 0.001, right.sample(t + 0.001))
    # the right sample of each period arrives after the next left one (20 ms transport on
    # the right only): same samples, different arrival order
    pending = []
    for k in range(400):
        t = k * DT
        late.add('left', t, left.sample(t))
        pending.append(t + 0.001)
        while pending and pending[0] <= t - 0.015:
            tr = pending.pop(0)
            late.add('right', tr, right.sample(tr))
    for tr in pending:
        late.add('right', tr, right.sample(tr))
    assert late.counters['right']['reordered'] > 300
    assert late.counters['right']['dropped_out_of_order'] == 0
    a = in_order.state_at(2.0)
    b = late.state_at(2.0)
    assert np.allclose(a[0], b[0], atol=1e-9) and np.allclose(a[1], b[1], atol=1e-7)


def test_other_hands_first_samples_older_than_the_start_are_fused():
    # Start-up as measured on the master: both devices already stream (200 Hz, phases 0.27 ms
    # apart) and their first samples are taken in receive order with a transport jitter of up
    # to 2 ms, so the right hand's first sample can start the filter before older left samples
    # arrive. Those are within the reorder window and must be fused in stamp order, not dropped.
    left, right = _hands()
    rng = np.random.default_rng(8)
    samples = [('left', 10.0 + k * DT) for k in range(200)]
    samples += [('right', 10.00027 + k * DT) for k in range(200)]
    arrival = [t + rng.uniform(0.0, 0.002) for _, t in samples]
    arrival[0] = 10.0023                                # the very first left sample is late
    order = sorted(range(len(samples)), key=arrival.__getitem__)
    assert samples[order[0]][0] == 'right' and samples[order[1]][0] == 'left'
    config = FusionConfig(estimate_relative_offset=False)
    late, in_order = HandFusion(config), HandFusion(config)
    for k in order:
        side, t = samples[k]
        late.add(side, t, (left if side == 'left' else right).sample(t))
    for side, t in sorted(samples, key=lambda s: s[1]):
        in_order.add(side, t, (left if side == 'left' else right).sample(t))
    for side in ('left', 'right'):
        assert late.counters[side]['accepted'] == 200
        assert late.counters[side]['dropped_out_of_order'] == 0
    assert late.counters['left']['reordered'] >= 1 and late.restarts == 0
    assert late.last_stamp('left') == in_order.last_stamp('left')
    a, b = in_order.state_at(11.0), late.state_at(11.0)
    assert np.allclose(a[0], b[0], atol=1e-9) and np.allclose(a[1], b[1], atol=1e-7)


def test_out_of_order_and_nonfinite_dropped_and_counted():
    fusion = HandFusion(FusionConfig(reorder_window=0.01))
    assert fusion.add('left', 1.0, [0.0, 0.0, 0.0])
    assert fusion.add('right', 1.002, [0.0, 0.0, 0.0])
    assert fusion.add('left', 1.05, [0.0, 0.0, 0.0])
    assert not fusion.add('left', 1.05, [0.0, 0.0, 0.0])        # same stamp again
    assert not fusion.add('left', 1.01, [0.0, 0.0, 0.0])        # older than its last
    assert not fusion.add('right', 1.01, [0.0, 0.0, 0.0])       # older than the window
    assert not fusion.add('right', 1.06, [math.nan, 0.0, 0.0])
    assert not fusion.add('right', 1.07, [0.0, math.inf, 0.0])
    assert not fusion.add('right', math.nan, [0.0, 0.0, 0.0])
    assert not fusion.add('right', 1.08, [0.0, 0.0])            # wrong shape
    s = fusion.stats()
    assert s['accepted_left'] == 2 and s['accepted_right'] == 1
    assert s['dropped_out_of_order_left'] == 2 and s['dropped_out_of_order_right'] == 1
    assert s['dropped_nonfinite_right'] == 4 and s['dropped_nonfinite_left'] == 0
    pos, _, valid = fusion.state_at(1.06)
    assert valid and np.all(np.isfinite(pos))
    with pytest.raises(DomainError):
        fusion.add('middle', 1.1, [0.0, 0.0, 0.0])


def test_silent_hand_dropped_other_carries_on_without_jump():
    # the two hands disagree by 6 mm: the online relative offset keeps the fused frame steady
    left = _hands(offset=(0.003, 0.0, 0.0))[0]
    right = _hands(offset=(-0.003, 0.0, 0.0))[1]
    fusion = HandFusion(FusionConfig(hand_timeout=0.1, bias_tau=1.0))
    _run(fusion, left, right, 10.0)
    assert np.allclose(fusion.relative_offset, [0.006, 0.0, 0.0], atol=0.0008)
    before = fusion.state_at(10.0)[0] - left.intended(10.0)[0]
    # the right hand goes silent at 10 s; the left carries on
    errors = []
    for k in range(int(10.0 / DT), int(13.0 / DT)):
        t = k * DT
        fusion.add('left', t, left.sample(t))
        if t > 10.2:
            assert fusion.active_hands(t) == ('left',)
            pos, _, valid = fusion.state_at(t)
            assert valid
            errors.append(pos - left.intended(t)[0])
    # no 3 mm jump: the fused point stays at the mean of the hands' frames
    assert np.all(np.abs(np.mean(errors, axis=0) - before) < 0.001)
    assert np.abs(np.mean(errors, axis=0)[0]) < 0.001
    # the offset estimate was frozen meanwhile, and the returning hand does not reset it
    assert np.allclose(fusion.relative_offset, [0.006, 0.0, 0.0], atol=0.0008)
    for k in range(int(13.0 / DT), int(13.05 / DT)):
        t = k * DT
        fusion.add('left', t, left.sample(t))
        assert fusion.add('right', t + 0.0025, right.sample(t + 0.0025))
    assert fusion.active_hands(13.05) == ('left', 'right')
    assert np.allclose(fusion.relative_offset, [0.006, 0.0, 0.0], atol=0.0008)


def test_both_silent_is_invalid_then_restarts():
    left, right = _hands()
    fusion = HandFusion(FusionConfig(hand_timeout=0.1))
    _run(fusion, left, right, 2.0)
    assert fusion.state_at(2.05)[2]
    assert fusion.active_hands(2.05) == ('left', 'right')
    pos, vel, valid = fusion.state_at(2.2)
    assert not valid and fusion.active_hands(2.2) == ()
    # a hand comes back long after: the filter restarts from its sample
    z = left.sample(5.0)
    assert fusion.add('left', 5.0, z)
    assert fusion.restarts == 1
    pos, vel, valid = fusion.state_at(5.0)
    # (the left sample carries its half of the learnt left-right offset)
    assert valid and np.allclose(pos, z - 0.5 * fusion.relative_offset) and np.allclose(vel, 0.0)


def test_state_at_does_not_mutate():
    left, right = _hands()
    fusion = HandFusion(FusionConfig())
    _run(fusion, left, right, 1.0)
    a = fusion.state_at(1.01)
    fusion.state_at(1.5)
    b = fusion.state_at(1.01)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert fusion.time == pytest.approx(1.0 - DT + 0.0025)


def test_before_any_sample_invalid():
    pos, vel, valid = HandFusion(FusionConfig()).state_at(0.0)
    assert not valid and np.all(np.isnan(pos))


@pytest.mark.parametrize('kwargs', [
    {'noise_left': 0.0}, {'accel_psd': -1.0}, {'hand_timeout': 0.0},
    {'reorder_window': -0.1}, {'offset_left': (0.0, 0.0)}, {'bias_tau': math.nan},
])
def test_invalid_config_refused(kwargs):
    with pytest.raises(ConfigError):
        FusionConfig(**kwargs)


def test_process_noise_is_filterpys_white_acceleration_model():
    fusion = HandFusion(FusionConfig(accel_psd=0.3))
    for dt in (0.001, 0.005, 0.1):
        expected = Q_continuous_white_noise(dim=2, dt=dt, spectral_density=0.3, block_size=3,
                                            order_by_dim=False)
        assert np.allclose(fusion._Q(dt), expected, rtol=1e-12, atol=0.0)
        F = fusion._F(dt)
        assert np.allclose(F @ np.r_[1.0, 2.0, 3.0, 0.1, 0.2, 0.3],
                           np.r_[1.0 + 0.1 * dt, 2.0 + 0.2 * dt, 3.0 + 0.3 * dt, 0.1, 0.2, 0.3])
