"""Reference generator: smooth, consistent, jitter-insensitive, bounded; holds on stale input."""
import math

import numpy as np

from ppts_teleop.core.errors import ConfigError, DomainError
from ppts_teleop.core.reference_generator import (DuplicateStamp, ReferenceConfig,
                                                  ReferenceGenerator)

import pytest

DT = 1e-3
DELAY = 0.5


def circle_q(s):
    """Return a smooth joint path (rad) standing in for IK of the circle, period 4 s."""
    w = 2 * math.pi / 4.0
    return np.array([0.3 * math.sin(w * s), 1.2 + 0.2 * math.cos(w * s)])


def run(jitter, seed=3, t_end=3.0, stop_at=None, config=None):
    """Feed 100 Hz samples delayed by DELAY plus uniform jitter; return times and states."""
    rng = np.random.default_rng(seed)
    gen = ReferenceGenerator(config or ReferenceConfig(dt=DT))
    stamps = np.arange(0.0, t_end, 0.01)
    arrivals = stamps + DELAY + rng.uniform(0.0, jitter, stamps.size)
    order = np.argsort(arrivals)
    k = 0
    out = []
    for i in range(int(round((t_end + DELAY) / DT))):
        t = i * DT
        while k < len(order) and arrivals[order[k]] <= t:
            j = order[k]
            if stop_at is None or stamps[j] < stop_at:
                try:
                    gen.add_sample(stamps[j], arrivals[j], circle_q(stamps[j]))
                except DomainError:
                    pass  # overtaken sample (jitter reorders): dropped and counted
            k += 1
        if gen.ready:
            ref = gen.step(t)
            out.append((t, ref.x1d, ref.dx1d, ref.ddx1d, gen.stamp_in_use))
    return gen, out


def arrays(out):
    t = np.array([o[0] for o in out])
    return (t, np.array([o[1] for o in out]), np.array([o[2] for o in out]),
            np.array([o[3] for o in out]), np.array([o[4] for o in out]))


def test_derivatives_are_consistent_and_the_path_follows_the_samples():
    gen, out = run(jitter=0.0)
    t, x, v, a, stamps = arrays(out)
    # dx1d and ddx1d are the derivatives of x1d (trapezoid rule, step DT).
    assert np.max(np.abs(np.diff(x, axis=0) - 0.5 * DT * (v[1:] + v[:-1]))) < 1e-6
    assert np.max(np.abs(np.diff(v, axis=0) - 0.5 * DT * (a[1:] + a[:-1]))) < 1e-5
    # After the filter settles, x1d is the commanded path delayed by DELAY + lead + 3/omega.
    lag = DELAY + gen.config.lead + 3.0 / gen.config.omega
    late = t > 1.5
    expected = np.array([circle_q(s) for s in t[late] - lag])
    assert np.max(np.abs(x[late] - expected)) < 2e-3
    # The stamp in use is that of the sample ahead of the playback time.
    assert np.all(t[late] - stamps[late] > DELAY) and np.all(t[late] - stamps[late] < DELAY + 0.02)


def test_arrival_jitter_does_not_shape_the_reference():
    _, smooth = run(jitter=0.0)
    gen, jittery = run(jitter=0.008)
    t0, x0, _, a0, _ = arrays(smooth)
    t1, x1, _, a1, _ = arrays(jittery)
    n = min(len(t0), len(t1))
    late = slice(n // 2, n)
    # Same reconstruction up to the playback margin (the jitter is absorbed by the lead).
    assert np.max(np.abs(x1[late] - x0[late])) < 1e-3
    assert np.max(np.abs(a1[late])) < 1.5 * np.max(np.abs(a0[late])) + 0.05


def test_stale_input_holds_the_last_pose_and_comes_to_rest():
    gen, out = run(jitter=0.0, stop_at=1.0, t_end=2.5)
    t, x, v, a, _ = arrays(out)
    last = circle_q(0.99)
    rest = t > 2.0
    assert np.max(np.abs(x[rest] - last)) < 1e-4
    assert np.max(np.abs(v[rest])) < 2e-3
    assert np.max(np.abs(a[-1])) < 0.05
    # No overshoot of the held pose (the filter's impulse response is positive).
    after = t > 1.6
    going_up = circle_q(0.99)[0] > circle_q(0.98)[0]
    assert (np.all(x[after, 0] <= last[0] + 1e-9) if going_up
            else np.all(x[after, 0] >= last[0] - 1e-9))


def test_velocity_and_acceleration_are_bounded():
    cfg = ReferenceConfig(dt=DT, v_max=0.5, a_max=4.0)
    gen = ReferenceGenerator(cfg)
    gen.add_sample(0.0, 0.0, [0.0, 0.0])
    gen.add_sample(0.01, 0.01, [1.5, -1.0])  # a step of 1.5 rad
    peak_v = peak_a = 0.0
    for i in range(1, 5000):
        ref = gen.step(i * DT)
        peak_v = max(peak_v, float(np.max(np.abs(ref.dx1d))))
        peak_a = max(peak_a, float(np.max(np.abs(ref.ddx1d))))
    assert peak_v <= 0.5 + 1e-12 and peak_a <= 4.0 + 1e-12
    assert peak_v > 0.45  # the bound is reached, so it was enforced
    assert np.allclose(ref.x1d, [1.5, -1.0], atol=1e-3)


def test_bad_samples_are_domain_errors_and_counted():
    gen = ReferenceGenerator(ReferenceConfig())
    with pytest.raises(DomainError):
        gen.step(0.0)
    with pytest.raises(DomainError):
        gen.add_sample(0.0, 0.1, [math.nan, 0.0])
    gen.add_sample(0.0, 0.1, [0.1, 0.2])
    with pytest.raises(DuplicateStamp):                 # the same stamp again: a repeat
        gen.add_sample(0.0, 0.2, [0.1, 0.2])
    gen.add_sample(0.01, 0.2, [0.1, 0.2])
    with pytest.raises(DomainError) as older:            # an older stamp: out of order
        gen.add_sample(0.005, 0.21, [0.1, 0.2])
    assert not isinstance(older.value, DuplicateStamp)
    assert gen.rejected == 1 and gen.out_of_order == 1 and gen.duplicates == 1
    assert np.allclose(gen.step(0.2).x1d, [0.1, 0.2])


def test_late_caller_catch_up_is_bounded():
    gen = ReferenceGenerator(ReferenceConfig(max_catch_up=0.02))
    gen.add_sample(0.0, 0.0, [0.0, 0.0])
    gen.add_sample(0.01, 0.01, [1.0, 1.0])
    gen.step(0.0)
    gen.step(5.0)
    assert gen.t == pytest.approx(5.0, abs=1e-9)
    assert np.all(gen.current().x1d < 0.1)  # only 20 ms were integrated, not 5 s


def test_the_reference_is_of_the_callers_period_whenever_the_first_sample_arrived():
    """
    Give the reference of the call's own period, whenever the first sample arrived.

    Called every period on the caller's own grid (slot += dt, as the composed loop's periods, far
    from time 0), with the first sample arriving between two periods: the step grid is the
    caller's, so the reference is of the call's time, never up to a period older.

    (Before, the grid started at the first arrival: t_ref lagged the caller by that phase, up to
    a whole period; the composed remote compared the plant's state at t with x1d(t_ref) and
    counted ~460 barrier violations in 5 s.)
    """
    rng = np.random.default_rng(5)
    for _ in range(10):
        gen = ReferenceGenerator(ReferenceConfig(dt=DT))
        t = 1000.0 + rng.uniform(0.0, 3.0)
        arrival = round((t + rng.uniform(0.0, DT)) * 1e9) * 1e-9   # a node clock's ns
        gen.add_sample(arrival - DELAY, arrival, circle_q(0.0))
        behind = []
        for _ in range(5000):
            t += DT
            gen.step(t)
            behind.append(t - gen.t)
        assert max(np.abs(behind)) < 1e-9, (min(behind), max(behind))


@pytest.mark.parametrize('kwargs', [{'dt': 0.0}, {'omega': -1.0}, {'omega': 1000.0},
                                    {'v_max': math.nan}, {'lead': -0.1}])
def test_invalid_config_is_refused(kwargs):
    with pytest.raises(ConfigError):
        ReferenceConfig(**kwargs)
