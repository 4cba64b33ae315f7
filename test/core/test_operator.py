"""Simulated operator hand: circle geometry, tremor band, determinism, dropouts."""
import numpy as np

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.operator import OperatorConfig, OperatorHand, smoothstep

import pytest

RATE = 500.0


def _samples(hand, t0, t1, rate=RATE):
    t = np.arange(t0, t1, 1.0 / rate)
    return t, np.array([hand.sample(x) for x in t])


def test_radius_is_9cm_after_ramp_in_and_starts_at_centre():
    cfg = OperatorConfig(seed=4, centre=(0.1, -0.05, 0.2), ramp_time=1.0)
    hand = OperatorHand(cfg)
    _, p = _samples(hand, 1.5, 9.5)
    r = np.linalg.norm(p[:, :2] - np.array(cfg.centre[:2]), axis=1)
    # noise 0.5 mm + tremor 0.3 mm + drift 1 mm: the radius stays within 4 mm of 9 cm
    assert abs(np.median(r) - 0.09) < 0.002
    assert np.all(np.abs(r - 0.09) < 0.004)
    # out-of-plane axis only carries drift, tremor and noise
    assert np.std(p[:, 2]) < 0.002
    # smooth start: at t = 0 the pen is at the centre and at rest
    pos, vel = hand.intended(0.0)
    assert np.allclose(pos[:2], cfg.centre[:2], atol=0.0015)
    assert np.linalg.norm(vel[:2]) < 0.01
    # after the ramp it draws at about 2 pi R / period (speed variation 10 %)
    speed = np.linalg.norm(hand.intended(5.0)[1][:2])
    assert 0.8 * 2 * np.pi * 0.09 / cfg.period < speed < 1.2 * 2 * np.pi * 0.09 / cfg.period


def test_velocity_is_the_derivative_of_position():
    hand = OperatorHand(OperatorConfig(seed=9, plane='xz', direction=-1))
    for t in (0.2, 0.7, 3.1, 7.9):
        h = 1e-6
        numeric = (hand.true_state(t + h)[0] - hand.true_state(t - h)[0]) / (2 * h)
        assert np.allclose(numeric, hand.true_state(t)[1], atol=1e-6)


def test_tremor_energy_in_8_to_12_hz_band():
    cfg = OperatorConfig(seed=2, noise_std=0.0, tremor_amplitude=0.0003, drift_amplitude=0.0)
    hand = OperatorHand(cfg)
    t, p = _samples(hand, 2.0, 2.0 + 16.0)
    intended = np.array([hand.intended(x)[0] for x in t])
    residual = p - intended
    rms = np.sqrt(np.mean(residual ** 2, axis=0))
    assert np.all((rms > 0.0002) & (rms < 0.0004))
    spectrum = np.abs(np.fft.rfft(residual[:, 0])) ** 2
    freq = np.fft.rfftfreq(len(t), 1.0 / RATE)
    band = spectrum[(freq >= 8.0) & (freq <= 12.0)].sum()
    assert band / spectrum.sum() > 0.95
    # and the tremor is present in the measured signal: a 8-12 Hz peak above the noise floor
    noisy = OperatorHand(OperatorConfig(seed=2))
    _, pn = _samples(noisy, 2.0, 18.0)
    sp = np.abs(np.fft.rfft(pn[:, 1] - intended[:, 1])) ** 2
    in_band = sp[(freq >= 8.0) & (freq <= 12.0)].mean()
    out_band = sp[(freq >= 30.0) & (freq <= 200.0)].mean()
    assert in_band > 20 * out_band


def test_deterministic_by_seed():
    a = OperatorHand(OperatorConfig(seed=7))
    b = OperatorHand(OperatorConfig(seed=7))
    c = OperatorHand(OperatorConfig(seed=8))
    for t in (0.0, 0.123, 4.5, 100.25):
        assert np.array_equal(a.sample(t), b.sample(t))
        assert not np.allclose(a.sample(t), c.sample(t))
    # a function of time: querying in a different order gives the same values
    assert np.array_equal(a.sample(4.5), OperatorHand(OperatorConfig(seed=7)).sample(4.5))


def test_noise_std_and_offset():
    cfg = OperatorConfig(seed=3, noise_std=0.001, offset=(0.01, 0.0, -0.02))
    hand = OperatorHand(cfg)
    t = np.arange(1000) * 0.01 + 3.0
    noise = np.array([hand.sample(x) - hand.true_state(x)[0] for x in t])
    assert np.allclose(noise.std(axis=0), 0.001, rtol=0.1)
    assert np.allclose(noise.mean(axis=0), 0.0, atol=1e-4)
    base = OperatorHand(OperatorConfig(seed=3, noise_std=0.001))
    assert np.allclose(hand.true_state(5.0)[0] - base.true_state(5.0)[0], cfg.offset)


def test_scripted_dropouts():
    hand = OperatorHand(OperatorConfig(dropouts=((2.0, 3.0), (5.0, 5.5))))
    assert not hand.silent(1.99)
    assert hand.silent(2.0) and hand.silent(2.99) and hand.silent(5.2)
    assert not hand.silent(3.0) and not hand.silent(6.0)


def test_smoothstep_ends():
    assert smoothstep(0.0) == (0.0, 0.0)
    assert smoothstep(1.0) == (1.0, 0.0)
    assert smoothstep(0.5)[0] == pytest.approx(0.5)


@pytest.mark.parametrize('kwargs', [
    {'radius': 0.0}, {'period': -1.0}, {'plane': 'xw'}, {'tremor_band': (12.0, 8.0)},
    {'noise_std': -1e-3}, {'centre': (0.0, 1.0)}, {'dropouts': ((3.0, 2.0),)},
    {'speed_variation': 1.0}, {'direction': 0},
])
def test_invalid_config_refused(kwargs):
    with pytest.raises(ConfigError):
        OperatorConfig(**kwargs)
