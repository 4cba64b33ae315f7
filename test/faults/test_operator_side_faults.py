"""
Faults on the operator side and on the robot's effort input, real processes (docs/reliability.md).

- effort commands that are not torques (NaN, Inf, empty, wrong length): rejected and counted by
  scara_sim, the held command is kept; 1e308 N m is a torque beyond the actuators: clipped to
  the effort limits and counted as saturated;
- a hand SIGKILLed: the master carries on with the other (reported), and fuses both again once
  it is restarted; the master SIGKILLed: its commands stop, and resume when it is restarted;
- the clutch held and released: no command while held, no jump on re-engage.

Only deadline-bounded waits on conditions: nothing here depends on how busy the machine is.
"""
import math
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from harness import config, NodeProcess, wait_for
import numpy as np
import pytest
from ros_probe import Probe
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Float64MultiArray

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def diagnostics_of(bucket, hardware_id):
    """Return the newest key -> value of ``hardware_id`` on /diagnostics ({} if none)."""
    for _, msg in reversed(list(bucket)):
        for status in msg.status:
            if status.hardware_id == hardware_id:
                return {kv.key: kv.value for kv in status.values}
    return {}


def test_effort_commands_that_are_not_torques():
    # The held command is checked for seconds (wall clock): no command watchdog (it would brake).
    with Probe() as probe, NodeProcess('scara_sim', params_file=config('scara_sim.yaml'),
                                       params={'command_timeout': 0.0}) as sim:
        states = probe.subscribe('joint_states', JointState)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        pub = probe.publisher('effort_controller/commands', Float64MultiArray)

        def held(effort):
            pub.publish(Float64MultiArray(data=effort))
            return bool(states) and np.allclose(states[-1][1].effort, effort)
        assert wait_for(lambda: held([1.0, -0.5]), 30.0, interval=0.2), sim.output()
        for bad in ([math.nan, 0.0], [math.inf, 0.0], [0.0, -math.inf], [], [1.0, 2.0, 3.0]):
            pub.publish(Float64MultiArray(data=bad))
        assert wait_for(lambda: diagnostics_of(diags, 'scara_sim').get('commands_rejected')
                        == '5', 30.0), diagnostics_of(diags, 'scara_sim')
        assert np.allclose(states[-1][1].effort, [1.0, -0.5])
        saturated = int(diagnostics_of(diags, 'scara_sim').get('saturated_commands', 0))
        pub.publish(Float64MultiArray(data=[1e308, -1e308]))
        assert wait_for(lambda: np.allclose(states[-1][1].effort, [40.0, -20.0]), 30.0)
        assert wait_for(lambda: int(diagnostics_of(diags, 'scara_sim').get(
            'saturated_commands', 0)) == saturated + 1, 30.0)
        assert sim.alive()
        assert sim.interrupt() == 0


# m/s: the top speed of the simulated hands (haptic_device.yaml: a 9 cm circle in 4 s, drawn
# up to 10 % faster)
HAND_SPEED = 2 * math.pi * 0.09 / 4.0 * 1.1


def hand(side):
    """Start the simulated device of ``side`` as the demo does."""
    return NodeProcess('haptic_device', params_file=config('haptic_device.yaml'),
                       ros_args=['-r', f'__node:=haptic_{side}'], params={'side': side})


def test_a_hand_and_the_master_killed_and_restarted():
    with Probe() as probe:
        poses = probe.subscribe('master/command_pose', PoseStamped)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        procs = {'left': hand('left'), 'right': hand('right'),
                 'master': NodeProcess('master', params_file=config('master.yaml'))}

        def active():
            return diagnostics_of(diags, 'master').get('active_hands')
        try:
            assert wait_for(lambda: active() == 'left,right', 60.0), procs['master'].output()
            procs['right'].proc.kill()
            procs['right'].proc.wait(10)
            assert wait_for(lambda: active() == 'left', 30.0), active()
            count = probe.count('master/command_pose')
            assert probe.wait_count('master/command_pose', count + 50, 30.0) >= count + 50
            procs['right'] = hand('right')
            assert wait_for(lambda: active() == 'left,right', 60.0), active()

            procs['master'].proc.kill()
            procs['master'].proc.wait(10)
            # Commands stop (nothing publishes them): the count stays put once in-flight ones
            # have arrived.
            count = probe.count('master/command_pose')
            assert not wait_for(lambda: probe.count('master/command_pose') > count + 5, 2.0)
            procs['master'] = NodeProcess('master', params_file=config('master.yaml'))
            count = probe.count('master/command_pose')
            assert probe.wait_count('master/command_pose', count + 50, 60.0) >= count + 50
            assert all(math.isfinite(m.pose.position.x) for _, m in list(poses)[-50:])
            assert all(proc.alive() for proc in procs.values())
            assert procs['master'].interrupt() == 0
        finally:
            for proc in procs.values():
                if proc.alive():
                    proc.interrupt()


def test_the_clutch_stops_the_commands_and_reengages_without_a_jump():
    """
    The clutch held (button 1 of either hand's buttons) while the hand keeps drawing.

    No command while it is held; on release the command continues from the last one (the
    workspace is re-indexed), although the hand is meanwhile elsewhere on its circle.
    """
    with Probe() as probe:
        poses = probe.subscribe('master/command_pose', PoseStamped)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        buttons = probe.publisher('haptic/right/buttons', Joy, sensor=True)
        procs = [hand('left'), NodeProcess('master', params_file=config('master.yaml'))]
        state = {'clutch': 0, 'run': True}

        def publish():
            while state['run']:
                buttons.publish(Joy(buttons=[1, state['clutch']]))
                time.sleep(0.02)
        thread = threading.Thread(target=publish, daemon=True)
        thread.start()

        def clutch():
            return diagnostics_of(diags, 'master').get('clutch')
        try:
            assert probe.wait_count('master/command_pose', 100, 60.0) >= 100, procs[1].output()
            state['clutch'] = 1
            assert wait_for(lambda: clutch() == 'held', 30.0), clutch()
            # In-flight commands arrive; then none while the clutch is held.
            assert wait_for(lambda: not wait_for(
                lambda c=probe.count('master/command_pose'):
                probe.count('master/command_pose') > c, 0.5), 30.0)
            held = len(poses)
            last = poses[-1][1].pose.position
            assert not wait_for(lambda: len(poses) > held, 1.0)
            state['clutch'] = 0
            assert probe.wait_count('master/command_pose', held + 50, 30.0) >= held + 50
            first = poses[held][1].pose.position
            assert [first.x, first.y, first.z] == pytest.approx([last.x, last.y, last.z],
                                                                abs=1e-12)
            after = [m for _, m in list(poses)[held:held + 50]]
            path = np.array([[m.pose.position.x, m.pose.position.y] for m in after])
            stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                               for m in after])
            # Continuous from there on: between two commands the hand moves at most at its top
            # speed over their stamps' interval (a command is stamped with its newest fused
            # sample), plus 3.5 mm of sensor noise and tremor. A master tick late on a busy
            # machine makes a longer step, not a jump (5 mm flat: a 32 ms late tick).
            steps = np.abs(np.diff(path, axis=0)).max(axis=1)
            assert np.all(steps < 0.0035 + HAND_SPEED * np.diff(stamps)), (steps, stamps)
            assert np.ptp(path, axis=0).max() > 0.0               # and moving again
            assert wait_for(lambda: diagnostics_of(diags, 'master').get(
                'clutch_engagements') == '1', 30.0)
            assert all(proc.alive() for proc in procs)
            assert procs[1].interrupt() == 0
        finally:
            state['run'] = False
            thread.join(5.0)
            for proc in procs:
                if proc.alive():
                    proc.interrupt()
