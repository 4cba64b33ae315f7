"""The remote's keep-alive: the held u re-sent after command_keepalive s of silence, no event."""
import dataclasses
import math
from pathlib import Path

import numpy as np

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.keepalive import KeepAlive
from ppts_teleop.core.remote_loop import RemoteLoop
from ppts_teleop.core.watchdog import WatchdogState
from ppts_teleop.tools.replay import pipeline_params

import pytest

CONFIG = Path(__file__).resolve().parents[2] / 'config'
DT = 1e-3
CONTROLLING = (WatchdogState.TRACKING, WatchdogState.STALE_COMMAND)


@pytest.fixture(scope='module')
def remote_params():
    """Return the shipped remote.yaml values (command_keepalive 0.1 s)."""
    return pipeline_params(CONFIG)[2]


def drive(loop, t_end=3.0, commands_until=1.0, feedback_gap=(2.0, 2.2)):
    """
    Run 1 ms periods to ``t_end`` s; return one (now, state, tick) per period.

    Commands every 10 ms until ``commands_until`` (stamped 0.5 s earlier, as after the link);
    the joint state holds still at the first IK solution (the trigger is quiet: silences of
    more than 0.1 s), except in ``feedback_gap`` where no joint state arrives (STALE_FEEDBACK).
    """
    q, out = None, []
    for k in range(int(round(t_end / DT))):
        now = k * DT
        if k % 10 == 0 and now < commands_until:
            loop.on_pose(now, now - 0.5, [0.05, 0.02, 0.0])
        if q is None and loop.reference.ready:
            q = loop.reference.state[0].copy()
        if not feedback_gap[0] <= now < feedback_gap[1]:
            loop.on_feedback(now, now, q if q is not None else np.zeros(2), np.zeros(2))
        tick = loop.control(now)
        out.append((now, loop.watchdog.state, tick))
    return out


def test_the_control_is_bit_identical_with_and_without_the_keepalive(remote_params):
    """Same tau, u, fired every period and the same event counts; only keep-alives differ."""
    on = RemoteLoop(remote_params)
    off = RemoteLoop(dataclasses.replace(remote_params, command_keepalive=0.0))
    a, b = drive(on), drive(off)
    for (t, state_a, ta), (_, state_b, tb) in zip(a, b):
        assert state_a == state_b and ta.publish == tb.publish and ta.send_zero == tb.send_zero
        assert (ta.step is None) == (tb.step is None), t
        if ta.step is not None:
            np.testing.assert_array_equal(ta.step.tau, tb.step.tau)
            np.testing.assert_array_equal(ta.u, tb.u)
            np.testing.assert_array_equal(ta.fired, tb.fired)
        assert tb.keepalive is None
    sa, sb = on.summary(), off.summary()
    for key in ('commands_sent', 'trigger_counts', 'zero_commands', 'control_periods',
                'constraint_violations', 'z1_max_after_T'):
        assert sa[key] == sb[key], key
    assert sb['keepalive_commands'] == 0
    assert sa['keepalive_commands'] == sum(t.keepalive is not None for _, _, t in a) > 10


def test_keepalives_follow_command_keepalive_of_silence_only_while_controlling(remote_params):
    """Each keep-alive is the held u, 0.1 s (to a period) after the last send; none when stale."""
    loop = RemoteLoop(remote_params)
    period = remote_params.command_keepalive
    assert period == pytest.approx(0.1)
    last_sent, held, seen = None, np.zeros(2), set()
    for now, state, tick in drive(loop):
        if last_sent is None and state in CONTROLLING:
            last_sent = now     # silence counts from the start of control
        if tick.keepalive is not None:
            assert state in CONTROLLING and not tick.publish and not tick.send_zero
            assert period - 1e-9 <= now - last_sent < period + DT
            np.testing.assert_array_equal(tick.keepalive, held)   # the plant's held command
            seen.add(state)
        if tick.send_zero:
            held = np.zeros(2)
        if tick.publish:
            held = tick.u.copy()
        if tick.publish or tick.send_zero or tick.keepalive is not None:
            last_sent = now
        elif last_sent is not None and state in CONTROLLING and tick.step is not None:
            assert now - last_sent < period - 1e-9 + DT   # no silence longer than a keep-alive
        if state == WatchdogState.STALE_FEEDBACK:
            assert tick.keepalive is None
    # Both controlling states had keep-alives (the held pose of a stale command too).
    assert seen == set(CONTROLLING)
    s = loop.summary()
    assert s['zero_commands'] == 1 and s['stale_feedback_entries'] == 1


def test_the_keepalive_period_is_set_at_runtime_and_checked(remote_params):
    """reconfigure: from the next period; 0 turns it off; a negative period is refused."""
    loop = RemoteLoop(remote_params)
    changed = loop.reconfigure(dataclasses.replace(remote_params, command_keepalive=0.05))
    assert changed == ['command_keepalive'] and loop.keepalive.period == 0.05
    ticks = drive(loop, t_end=1.5, feedback_gap=(math.inf, math.inf))
    times = [now for now, _, t in ticks if t.keepalive is not None]
    assert len(times) > 10 and min(np.diff(times)) >= 0.05 - 1e-9
    assert loop.reconfigure(dataclasses.replace(remote_params, command_keepalive=0.0)) == \
        ['command_keepalive'] and not loop.keepalive.due(1e9)
    with pytest.raises(ConfigError):
        KeepAlive(-0.1)
