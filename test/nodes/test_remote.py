"""remote + scara_sim: event-triggered tracking of a delayed circle, watchdog, bad input."""
import json

from harness import config, NodeProcess
import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data
from ros_probe import Probe
from sensor_msgs.msg import JointState
from sim_world import (COMMAND_TIMEOUT, DELAY, latest_summary, REMOTE, SIM, SimWorld,
                       wait_summary)
from std_msgs.msg import Float64MultiArray, String


@pytest.mark.ros
@pytest.mark.slow
def test_tracks_the_delayed_circle_with_events_and_survives_stale_and_bad_input():
    with Probe() as probe:
        summaries = probe.subscribe('remote/summary', String)
        efforts = probe.subscribe('effort_controller/commands', Float64MultiArray)
        events = probe.subscribe('remote/trigger_events', Float64MultiArray)
        states = probe.subscribe('remote/controller_state', Float64MultiArray)
        joints = probe.subscribe('joint_states', JointState, qos=qos_profile_sensor_data)
        sim = NodeProcess('scara_sim', params_file=config('scara_sim.yaml'), params=SIM)
        remote = NodeProcess('remote', params_file=config('remote.yaml'), params=REMOTE)
        world = SimWorld(probe)
        try:
            # 1. Track the circle: T = 1 s, then about 3 s after T (simulated time).
            s = wait_summary(summaries, lambda s: s.get('samples_after_T', 0) > 3000, 60.0)
            assert s.get('samples_after_T', 0) > 3000, remote.output()
            assert s['state'] == 'TRACKING'
            assert s['constraint_violations'] == 0, json.dumps(s)
            assert s['barrier_violations'] == 0, s
            assert s['z1_max_after_T'] <= s['eps_bound'], s
            assert s['ik_clamps'] == 0 and s['nan_drops'] == 0
            # The trigger is evaluated once per period: at most one command each.
            assert 0 < s['commands_sent'] <= s['control_periods'], s
            assert sum(s['trigger_counts']) >= s['commands_sent']
            # e2e latency (simulated time): the stamps lag by DELAY, arrive 0-3 steps late, and a
            # command counts (is not stale) for at most command_timeout after its arrival.
            assert DELAY <= s['e2e_latency_p50'] <= DELAY + 0.003 + COMMAND_TIMEOUT, s
            label = states[-1][1].layout.dim[0].label.split(',')
            assert label[:3] == ['t', 'x1d0', 'x1d1'] and len(label) == len(states[-1][1].data)

            # 2. NaN and out-of-workspace poses: survived and counted.
            # (Switched by the clock's thread at exact simulated times: 0.1 s without a valid
            # pose, below command_timeout, however the test thread is scheduled; so the one
            # stale-command entry counted in 3. is that of mode 'off'.)
            assert world.play([('nan', 0.1), ('far', 0.05), ('circle', 0.0)]).wait(20.0)
            # The clamped poses are played back after DELAY: let the reference jump there and
            # back (a demanded jump, which may exceed the constraint floors) and settle.
            world.run_for(1.5, 15.0)
            s = wait_summary(summaries, lambda s: s['nan_drops'] >= world.sent['nan'] > 0
                             and s['ik_clamps'] >= world.sent['far'] > 0, 10.0)
            assert s['nan_drops'] == world.sent['nan'] > 0
            assert s['ik_clamps'] == world.sent['far'] > 0
            assert remote.alive()

            # 3. Stale commands: the reference holds, the robot comes to rest.
            violations = latest_summary(summaries)['constraint_violations']
            world.mode = 'off'
            s = wait_summary(summaries, lambda s: s['state'] == 'STALE_COMMAND', 10.0)
            assert s['state'] == 'STALE_COMMAND' and s['stale_command_entries'] == 1
            world.run_for(1.0, 10.0)
            speeds = [np.linalg.norm(m.velocity) for _, m in joints[-200:]]
            assert max(speeds) < 0.02, speeds[-5:]
            assert latest_summary(summaries)['constraint_violations'] == violations

            # 4. Stale feedback: one zero command, then nothing until feedback returns.
            sent_before = latest_summary(summaries)['commands_sent']
            world.lockstep = False
            assert sim.interrupt() == 0
            s = wait_summary(summaries, lambda s: s['state'] == 'STALE_FEEDBACK', 10.0)
            assert s['state'] == 'STALE_FEEDBACK' and s['zero_commands'] == 1
            world.run_for(1.2, 10.0)
            final = latest_summary(summaries)
            # Every published effort command is a trigger event, a keep-alive (the held command
            # re-sent after command_keepalive of silence) or the one safe zero.
            assert probe.count('effort_controller/commands') == (
                final['commands_sent'] + final['keepalive_commands'] + final['zero_commands'])
            assert sum(1 for _, m in efforts if m.layout.dim) == final['keepalive_commands']
            assert probe.count('remote/trigger_events') == final['commands_sent']
            assert list(efforts[-1][1].data) == [0.0, 0.0]
            assert final['commands_sent'] >= sent_before
            assert all(m.data[1] or m.data[2] for _, m in events)
            assert remote.interrupt() == 0
        finally:
            world.close(sim, remote)


@pytest.mark.ros
@pytest.mark.parametrize('params,reason', [
    ({'controller.T': 0.0}, 'controller.T'),
    ({'controller.T': 1.0, 'controller.alpha': 1.0}, 'alpha'),
    ({'controller.a': 0.5, 'controller.T': 1.0}, 'a > alpha'),
    ({'trigger.gamma': [0.1]}, 'trigger.gamma'),
    ({'trigger.kind': 'sometimes'}, 'trigger.kind must be one of'),
])
def test_invalid_parameters_are_refused_with_a_reason(params, reason):
    with NodeProcess('remote', params=params) as remote:
        code = remote.wait(30.0)
        out = remote.output()
    assert code == 2, out
    assert reason in out, out


@pytest.mark.ros
@pytest.mark.slow
def test_composed_process_runs_remote_and_sim_in_one_executor():
    with Probe() as probe:
        summaries = probe.subscribe('remote/summary', String)
        joints = probe.subscribe('joint_states', JointState, qos=qos_profile_sensor_data)
        composed = NodeProcess('remote_composed', params=REMOTE,
                               ros_args=['--params-file', config('scara_sim.yaml'),
                                         '--params-file', config('remote.yaml')])
        world = SimWorld(probe)
        try:
            s = wait_summary(summaries, lambda s: s.get('samples_after_T', 0) > 500, 40.0)
            assert s.get('samples_after_T', 0) > 500, composed.output()
            assert s['constraint_violations'] == 0, json.dumps(s)
            assert s['z1_max_after_T'] <= s['eps_bound']
            assert 0 < s['commands_sent'] <= s['control_periods']
            assert joints and list(joints[-1][1].name) == ['scara_joint1', 'scara_joint2']
            assert composed.interrupt() == 0
        finally:
            world.close(composed)
