"""Jumps of a node's own clock (core/clock_jump.py): plant, link, master, remote."""
import dataclasses
import math
from pathlib import Path

import numpy as np

from ppts_teleop.core.clock_jump import ClockJump
from ppts_teleop.core.closed_loop import ClosedLoop
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.master_loop import MasterLoop
from ppts_teleop.core.params.master import SCHEMA as MASTER
from ppts_teleop.core.params.relay import SCHEMA as RELAY
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.relay_loop import RelayLoop
from ppts_teleop.core.remote_loop import RemoteLoop
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.core.sim_hardware import SimHardware
from ppts_teleop.tools.replay import pipeline_params

import pytest

from test_master_loop import VALUES as MASTER_VALUES
from test_remote_figures import drive

CONFIG = Path(__file__).resolve().parents[2] / 'config'
DT = 1e-3


@pytest.fixture(scope='module')
def remote_params():
    """Return the shipped remote.yaml values."""
    return pipeline_params(CONFIG)[2]


def test_back_beyond_the_tolerance_and_forward_beyond_the_threshold_are_jumps():
    clock = ClockJump(back_tolerance=1e-3, forward_threshold=1.0)
    steps = [clock.check(t) for t in (5.0, 5.0005, 5.0001, 5.9, 5.898, 7.0, 7.5)]
    assert steps[:4] == [0.0, 0.0, 0.0, 0.0]      # 0.4 ms back: within the tolerance
    assert steps[4] == pytest.approx(-0.002) and steps[5] == pytest.approx(1.102)
    assert steps[6] == 0.0
    assert clock.counts() == {'clock_jumps_back': 1, 'clock_jumps_forward': 1}
    with pytest.raises(ConfigError):
        ClockJump(forward_threshold=0.0)
    started = ClockJump()
    assert started.check(0.0) == 0.0 and started.check(1000.0) == 0.0   # the first /clock
    assert started.counts() == {'clock_jumps_back': 0, 'clock_jumps_forward': 0}


def test_the_plant_rebases_its_time_and_keeps_its_state():
    """Back: it does not freeze until the clock passes its old time; forward: no huge step."""
    model = RobotModel.from_urdf(urdf_path('scara_2dof.urdf'))
    plant = Plant(model, 1e-4, effort_limit=[40.0, 20.0])
    plant.reset([0.2, 1.0], [0.1, -0.3])
    hw = SimHardware(plant, max_catch_up=0.02)
    hw.advance(10.0)
    hw.write([1.0, 0.5], at=10.0)
    assert hw.advance(10.01) == 100
    q, t_plant = plant.q.copy(), plant.t
    hw.write([2.0, 0.0], at=10.01)             # written just before the jump, still pending
    assert hw.advance(2.0) == 0                  # the bag started again: 8 s back
    np.testing.assert_array_equal(plant.q, q)
    assert plant.t == t_plant and hw.t == pytest.approx(2.0)
    assert hw.advance(2.01) == 100               # runs on at once (before: frozen up to 1 s)
    np.testing.assert_array_equal(hw.command, [2.0, 0.0])   # the pending one, moved along
    assert hw.advance(7.01) == 0                 # 5 s ahead: the plant does not integrate them
    assert hw.advance(7.02) == 100 and hw.t == pytest.approx(7.02)
    assert hw.stats['late_ticks'] == 0 and hw.stats['dropped_time'] == 0.0
    assert hw.clock.counts() == {'clock_jumps_back': 1, 'clock_jumps_forward': 1}


def test_the_link_drops_what_it_holds_across_a_jump_and_counts_it():
    link = RelayLoop(RELAY.build({'delay': 0.5, 'max_queue': 100}))
    for k in range(3):
        link.push(10.0 + 0.01 * k, k)
    assert link.pop_due(2.0) == []               # back: not held for a loop length
    assert link.clock_jump_drops == 3 and len(link.line) == 0
    link.push(2.1, 'a')
    link.push(7.2, 'b')                          # forward: 'a' is not released 5 s late
    assert len(link.line) == 1 and link.pop_due(7.8) == [(7.2, 'b')]
    assert link.clock_jump_drops == 4
    assert link.clock.counts() == {'clock_jumps_back': 1, 'clock_jumps_forward': 1}


def test_the_master_restarts_its_fusion_after_a_jump_forward():
    loop = MasterLoop(MASTER.build(MASTER_VALUES))
    for k in range(10):
        loop.on_sample('left', 1.0 + 0.01 * k, (0.05, 0.0, 0.0))
    assert loop.tick(1.1) is not None
    assert loop.tick(6.1) is None and loop.clock_resets == 1 and loop.clock.forward == 1
    loop.on_sample('left', 6.1, (0.05, 0.0, 0.0))
    assert loop.tick(6.11) is not None


def _tick_t(loop, now, q):
    loop.on_feedback(now, now, q, np.zeros(2))
    return loop.control(now).t


@pytest.mark.parametrize('jump', [-2.5, 5.0])
def test_the_ppts_time_runs_on_and_tracking_resumes_after_a_jump(remote_params, jump):
    """A bag loop (back) or time set forward: t continuous, the stamps re-learnt, no violation."""
    loop = RemoteLoop(remote_params)
    drive(loop, 3.0)
    q = loop.reference.state[0].copy()
    t_before = _tick_t(loop, 3.0, q)
    t_after = _tick_t(loop, 3.001 + jump, q)
    assert t_after == pytest.approx(t_before + DT, abs=1e-9)   # kc(t) does not jump
    summary = drive(loop, 5.0 + jump, t0=3.002 + jump)       # stamps on the new line too
    assert summary['clock_jumps_back'] == (jump < 0)
    assert summary['clock_jumps_forward'] == (jump > 0)
    assert summary['stamp_clock_jumps'] == 1 and summary['state'] == 'TRACKING'
    assert summary['constraint_violations'] == 0 and summary['stale_feedback_entries'] == 0
    assert loop.reference.newest_stamp == pytest.approx(4.992 + jump - 0.5)  # the last pose


def test_after_a_jump_back_stale_feedback_does_not_look_fresh(remote_params):
    """Feedback stops at the jump: zero effort after two periods (before: fresh for 2.5 s)."""
    loop = RemoteLoop(remote_params)
    drive(loop, 3.0)
    ticks = [loop.control(0.5 + k * DT) for k in range(3)]
    assert [t.send_zero for t in ticks] == [False, True, False]
    summary = loop.summary()
    assert summary['state'] == 'STALE_FEEDBACK' and summary['zero_commands'] == 1
    assert summary['clock_jumps_back'] == 1


def test_after_a_jump_a_deadman_press_of_the_old_time_line_does_not_count(remote_params):
    loop = RemoteLoop(dataclasses.replace(remote_params, enable_topic='enable'))
    loop.deadman.press(10.0, True)
    assert loop.on_pose(10.01, 9.5, [0.05, 0.0, 0.0]).accepted
    assert not loop.on_pose(2.0, 1.5, [0.05, 0.0, 0.0]).accepted   # 8 s back
    loop.deadman.press(2.01, True)
    assert loop.deadman.enabled(2.02) and not math.isnan(loop.deadman.last)


def test_a_joint_state_stamped_on_the_old_time_line_is_not_measured(remote_params):
    """The remote's clock jumped back first; scara_sim's state still has an old-line stamp."""
    loop = RemoteLoop(remote_params)
    drive(loop, 3.0)
    q = loop.reference.state[0] + 0.5
    loop.control(0.5)
    loop.on_feedback(0.5005, 3.0005, q, np.zeros(2))
    loop.control(0.501)
    assert loop.summary()['constraint_violations'] == 0


def test_the_composed_lockstep_loop_starts_its_grid_again_after_a_jump_back():
    """Before: after a jump back it ran no period until the clock passed its old time."""
    model = RobotModel.from_urdf(urdf_path('scara_2dof.urdf'))
    plant = Plant(model, 1e-4, effort_limit=[40.0, 20.0])
    plant.reset([0.2, 1.0], [0.0, 0.0])
    slots = []
    loop = ClosedLoop(SimHardware(plant), lambda now, r: slots.append(now), DT)
    loop.run_until(10.0)
    assert loop.run_until(10.01) == 10
    t_plant = plant.t
    assert loop.run_until(2.0) == 1 and loop.run_until(2.01) == 10
    assert plant.t == pytest.approx(t_plant + 11 * DT)   # state kept, time runs on
    assert loop.dropped_periods == 0 and loop.clock.back == 1
