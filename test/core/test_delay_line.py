"""Delay line: exact delay, order, bounded memory, jitter, loss, statistics."""
import numpy as np

from ppts_teleop.core.delay_line import DelayConfig, DelayLine
from ppts_teleop.core.errors import ConfigError

import pytest


def _drive(line, arrivals, tick=0.001, t_end=None):
    """Push at ``arrivals`` and poll every ``tick``; return (release_time, item) pairs."""
    out, k = [], 0
    t_end = t_end if t_end is not None else arrivals[-1] + 2.0
    for now in np.arange(0.0, t_end, tick):
        while k < len(arrivals) and arrivals[k] <= now:
            line.push(arrivals[k], k)
            k += 1
        out += [(now, item) for item in line.pop_due(now)]
    return out


def test_exact_delay_and_order():
    line = DelayLine(DelayConfig(delay=0.5))
    assert line.push(1.0, 'a') and line.push(1.0, 'b') and line.push(1.2, 'c')
    assert line.next_due() == pytest.approx(1.5)
    assert line.pop_due(1.4999) == []
    assert line.pop_due(1.5) == ['a', 'b']
    assert line.pop_due(1.69) == []
    assert line.pop_due(1.7) == ['c']
    assert line.next_due() is None and len(line) == 0
    s = line.stats()
    assert s['delay_p50_s'] == pytest.approx(0.5) and s['delay_max_s'] == pytest.approx(0.5)
    assert s['pushed'] == 3 and s['released'] == 3


def test_achieved_delay_at_100hz_within_one_tick():
    arrivals = list(np.arange(0.0, 3.0, 0.01) + 0.0003)
    line = DelayLine(DelayConfig(delay=0.5))
    out = _drive(line, arrivals)
    assert [item for _, item in out] == list(range(len(arrivals)))
    achieved = np.array([t - arrivals[i] for t, i in out])
    assert np.all(achieved >= 0.5 - 1e-9) and np.all(achieved < 0.5 + 0.001 + 1e-9)
    s = line.stats()
    assert 0.5 <= s['delay_p50_s'] <= 0.501 and s['delay_p99_s'] <= 0.501


def test_bounded_memory_drops_oldest():
    line = DelayLine(DelayConfig(delay=10.0, max_items=5))
    for k in range(12):
        line.push(0.1 * k, k)
    assert len(line) == 5 and line.overflow == 7
    assert line.pop_due(100.0) == [7, 8, 9, 10, 11]


def test_jitter_keeps_order_and_mean_delay():
    cfg = DelayConfig(delay=0.5, jitter=0.03, seed=11)
    arrivals = list(np.arange(0.0, 5.0, 0.01))
    line = DelayLine(cfg)
    releases = []
    for t in arrivals:
        line.push(t, t)
        releases.append(line._queue[-1][0])
    assert np.all(np.diff(releases) >= 0.0)                    # monotone release times
    out = _drive(DelayLine(cfg), arrivals, tick=0.0005)
    assert [item for _, item in out] == list(range(len(arrivals)))
    achieved = np.array([t - arrivals[i] for t, i in out])
    assert achieved.min() >= 0.47 - 1e-9
    assert achieved.max() <= 0.53 + 0.03 + 0.001            # monotone clamp may add a little
    assert achieved.std() > 0.005                              # jitter is really there
    # same seed, same releases; another seed, different ones
    again = _drive(DelayLine(cfg), arrivals, tick=0.0005)
    other = _drive(DelayLine(DelayConfig(delay=0.5, jitter=0.03, seed=12)), arrivals,
                   tick=0.0005)
    assert again == out and other != out


def test_loss_rate_close_to_configured_and_seeded():
    cfg = DelayConfig(delay=0.0, loss=0.2, seed=5)
    line = DelayLine(cfg)
    kept = [line.push(0.001 * k, k) for k in range(5000)]
    assert line.lost == kept.count(False)
    assert abs(line.lost / 5000 - 0.2) < 0.02
    line2 = DelayLine(cfg)
    assert [line2.push(0.001 * k, k) for k in range(5000)] == kept
    released = line.pop_due(10.0)
    assert released == [k for k, ok in enumerate(kept) if ok]


def test_zero_delay_and_clear():
    line = DelayLine(DelayConfig(delay=0.0))
    line.push(2.0, 'x')
    assert line.pop_due(2.0) == ['x']
    line.push(3.0, 'y')
    line.clear()
    assert line.pop_due(10.0) == [] and line.stats()['queued'] == 0


@pytest.mark.parametrize('kwargs', [
    {'delay': -0.1}, {'delay': float('nan')}, {'max_items': 0}, {'jitter': -1.0},
    {'loss': 1.0}, {'loss': -0.1}, {'stats_window': 0},
])
def test_invalid_config_refused(kwargs):
    with pytest.raises(ConfigError):
        DelayConfig(**kwargs)
