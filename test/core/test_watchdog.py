"""Watchdog: the stale-command and stale-feedback policy as a state machine."""
import math

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.watchdog import Watchdog, WatchdogConfig, WatchdogState

import pytest

S = WatchdogState


def make():
    return Watchdog(WatchdogConfig(command_timeout=0.2, feedback_timeout=0.02))


def test_waits_until_both_command_and_feedback_are_fresh():
    wd = make()
    d = wd.evaluate(0.0)
    assert d.state == S.WAITING and not d.control and not d.send_zero
    wd.feedback(0.001)
    assert wd.evaluate(0.002).state == S.WAITING
    wd.command(0.003)
    d = wd.evaluate(0.004)
    assert d.state == S.TRACKING and d.control and not d.hold_reference


def test_stale_command_holds_the_reference_and_keeps_controlling():
    wd = make()
    wd.command(0.0)
    for k in range(400):
        t = k * 1e-3 + 5e-4  # no ties with the timeout
        wd.feedback(t)
        d = wd.evaluate(t)
        if t < 0.2 + 1e-3:  # confirmed at the second late evaluation
            assert d.state == S.TRACKING
        else:
            assert d.state == S.STALE_COMMAND and d.control and d.hold_reference
            assert not d.send_zero
    wd.command(0.4)
    wd.feedback(0.4)
    d = wd.evaluate(0.4)
    assert d.state == S.TRACKING and not d.resumed
    assert wd.entered[S.STALE_COMMAND] == 1


def test_stale_feedback_sends_one_zero_and_stops_until_fresh():
    wd = make()
    wd.command(0.0)
    wd.feedback(0.0)
    assert wd.evaluate(0.001).state == S.TRACKING
    zeros = 0
    for k in range(2, 100):
        t = k * 1e-3 + 5e-4
        wd.command(t)
        d = wd.evaluate(t)
        zeros += d.send_zero
        if t > 0.021 + 1e-9:
            assert d.state == S.STALE_FEEDBACK and not d.control
        else:
            assert d.control
    assert zeros == 1 and wd.zero_commands == 1
    wd.feedback(0.1)
    d = wd.evaluate(0.1)
    assert d.state == S.TRACKING and d.resumed and d.control
    assert not wd.evaluate(0.101).resumed


def test_stale_feedback_wins_over_stale_command():
    wd = make()
    wd.command(0.0)
    wd.feedback(0.0)
    wd.evaluate(0.0)
    assert wd.evaluate(1.0).state == S.TRACKING  # late, not yet confirmed
    d = wd.evaluate(1.001)
    assert d.state == S.STALE_FEEDBACK and d.send_zero
    wd.feedback(1.0)
    d = wd.evaluate(1.002)
    assert d.state == S.STALE_COMMAND and d.resumed and d.hold_reference


def test_a_late_consumer_is_not_mistaken_for_stale_feedback():
    wd = make()
    wd.command(0.0)
    wd.feedback(0.0)
    wd.evaluate(0.0)
    # The consumer slept 50 ms; its first evaluation runs before the queued states arrive.
    d = wd.evaluate(0.05)
    assert d.state == S.TRACKING and not d.send_zero
    wd.command(0.05)
    wd.feedback(0.05)
    d = wd.evaluate(0.051)
    assert d.state == S.TRACKING and wd.zero_commands == 0
    assert wd.entered[S.STALE_FEEDBACK] == 0


@pytest.mark.parametrize('kwargs', [{'command_timeout': 0.0},
                                    {'feedback_timeout': -1.0},
                                    {'command_timeout': math.inf}])
def test_invalid_timeouts_are_refused(kwargs):
    with pytest.raises(ConfigError):
        WatchdogConfig(**kwargs)
