"""RemoteLoop figures: repeats apart from out-of-order, latency only on fresh commands, clocks."""
import dataclasses
import math
from pathlib import Path

import numpy as np

from ppts_teleop.core.remote_loop import OTHER_CLOCK, RemoteLoop
from ppts_teleop.tools.replay import pipeline_params

import pytest

CONFIG = Path(__file__).resolve().parents[2] / 'config'
DT = 1e-3


@pytest.fixture(scope='module')
def remote_params():
    """Return the shipped remote.yaml values."""
    return pipeline_params(CONFIG)[2]


def drive(loop, t_end, stamp_offset=-0.5, commands_until=math.inf, t0=0.0):
    """
    Run the loop from t0 to t_end (s) with feedback at rest and commands every 10 ms.

    Command stamps are ``now + stamp_offset`` (the link's delay); the plant holds still at the
    first IK solution, so the figures count events, not tracking.
    """
    q = None
    for k in range(int(round((t_end - t0) / DT))):
        now = t0 + k * DT
        if k % 10 == 0 and now < commands_until:
            loop.on_pose(now, now + stamp_offset, [0.05, 0.02, 0.0])
        if q is None and loop.reference.ready:
            q = loop.reference.state[0].copy()
        loop.on_feedback(now, now, q if q is not None else np.zeros(2), np.zeros(2))
        loop.control(now)
    return loop.summary()


def test_a_repeated_stamp_is_a_duplicate_and_an_older_one_out_of_order(remote_params):
    loop = RemoteLoop(remote_params)
    assert loop.on_pose(0.0, 1.0, [0.05, 0.0, 0.0]).accepted
    repeat = loop.on_pose(0.01, 1.0, [0.05, 0.0, 0.0])
    older = loop.on_pose(0.02, 0.5, [0.05, 0.0, 0.0])
    assert not repeat.accepted and not older.accepted and 'repeats' in repeat.reason
    summary = loop.summary()
    assert summary['duplicate_drops'] == 1 and summary['out_of_order_drops'] == 1


def test_latency_leaves_out_periods_on_a_stale_command(remote_params):
    """Commands stop at 2 s: the held pose's growing age is not a latency figure."""
    loop = RemoteLoop(remote_params)
    summary = drive(loop, 4.0, commands_until=2.0)
    latency = np.array(loop.stats.latency)
    assert summary['stale_command_entries'] == 1
    assert latency.size > 0
    # Fresh: stamp 0.5 s old at arrival, used for at most command_timeout after it.
    assert latency.max() <= 0.5 + remote_params.watchdog.command_timeout + 1e-9
    assert summary['e2e_latency_p99'] <= 0.5 + remote_params.watchdog.command_timeout + 1e-9
    assert summary['e2e_latency_other_clock'] == 0 and summary['e2e_latency_note'] == ''


def test_stamps_on_another_clock_are_not_a_latency(remote_params):
    """Bag-time stamps (2023) into a remote on the wall clock (2026): NaN, with the reason."""
    loop = RemoteLoop(remote_params)
    summary = drive(loop, 2.0, stamp_offset=-1e8)
    assert summary['commands_sent'] > 0
    assert summary['e2e_latency_other_clock'] == summary['commands_sent']
    assert math.isnan(summary['e2e_latency_p50']) and math.isnan(summary['e2e_latency_p99'])
    assert 'another clock' in summary['e2e_latency_note']
    assert OTHER_CLOCK < 1e8


def test_a_stamp_from_the_future_is_dropped_and_the_link_carries_on(remote_params):
    """One pose stamped 100 s ahead: dropped and counted; the following ones still count."""
    loop = RemoteLoop(remote_params)
    for k in range(5):
        assert loop.on_pose(0.5 + 0.01 * k, 0.01 * k, [0.05, 0.0, 0.0]).accepted
    future = loop.on_pose(0.56, 100.0, [0.05, 0.0, 0.0])
    assert not future.accepted and 'ahead of the link' in future.reason
    assert loop.on_pose(0.57, 0.07, [0.05, 0.0, 0.0]).accepted
    summary = loop.summary()
    assert summary['future_stamp_drops'] == 1 and summary['out_of_order_drops'] == 0


def test_with_a_deadman_configured_commands_pass_only_while_it_is_held(remote_params):
    """No press: nothing reaches the reference (the robot does not move); a press: it does."""
    loop = RemoteLoop(dataclasses.replace(remote_params, enable_topic='enable'))
    assert not loop.on_pose(0.0, -0.5, [0.05, 0.0, 0.0]).accepted
    assert not loop.reference.ready
    loop.deadman.press(0.01, True)
    assert loop.on_pose(0.02, -0.48, [0.05, 0.0, 0.0]).accepted
    loop.deadman.press(0.03, False)
    assert not loop.on_pose(0.04, -0.46, [0.06, 0.0, 0.0]).accepted
    summary = loop.summary()
    assert summary['deadman_refused'] == 2 and summary['deadman_releases'] == 1


def test_the_workspace_box_and_speed_limit_act_on_commands_and_are_counted(remote_params):
    loop = RemoteLoop(dataclasses.replace(remote_params, workspace_box=(0.2, 0.3, -0.05, 0.05),
                                          command_speed_limit=1.0))
    assert loop.on_pose(0.0, -0.5, [0.0, 0.0, 0.0]).accepted          # base (0.25, 0)
    assert loop.on_pose(0.01, -0.49, [0.0, 0.5, 0.0]).accepted        # y clamped to 0.05,
    summary = loop.summary()                                            # then 1 cm at 1 m/s
    assert summary['workspace_box_clamps'] == 1 and summary['speed_limited_commands'] == 1
    assert summary['ik_clamps'] == 0


@pytest.mark.parametrize('jump', [-30.0, 100.0])
def test_a_jump_of_the_stamps_clock_is_followed_after_three_samples(remote_params, jump):
    """A bag that loops (stamps back 30 s), time set forward: three agreeing samples re-base."""
    loop = RemoteLoop(remote_params)
    for k in range(5):
        assert loop.on_pose(0.5 + 0.01 * k, 0.01 * k, [0.05, 0.0, 0.0]).accepted
    results = [loop.on_pose(0.55 + 0.01 * k, 0.05 + jump + 0.01 * k, [0.05, 0.0, 0.0])
               for k in range(4)]
    assert [r.accepted for r in results] == [False, False, True, True]
    summary = loop.summary()
    assert summary['stamp_clock_jumps'] == 1
    assert summary['out_of_order_drops'] + summary['future_stamp_drops'] == 2
