"""
Faults on the robot side, with real processes on simulated time (docs/reliability.md).

The clock (test/sim_world.py) advances in lockstep with scara_sim and the remote, so every
expectation below is the mechanism's, not the machine's:

- bad command poses (NaN, Inf, 1e308, repeated, older, zero and future stamps): each dropped or
  clamped and counted under its own name; tracking goes on, the constraint holds;
- bad joint states (NaN, empty, wrong length) from a second publisher: rejected and counted;
  the second publisher is reported in diagnostics;
- the relay SIGKILLed and restarted: the remote holds on the stale command (robot at rest), and
  tracks again when commands return;
- scara_sim SIGKILLed and restarted: exactly one zero-effort command, nothing else until the
  feedback returns, then tracking again; the constraint is never violated;
- the remote SIGKILLed while tracking: scara_sim holds the last command for command_timeout,
  then brakes (effort -D v), the kinetic energy decays at least as fast as the brake's bound;
  the remote restarted: tracking again, the constraint holds;
- the deadman (enable input) not held, then held, then released: the robot moves only while
  it is held.
"""
import math
import threading

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from harness import config, NodeProcess, wait_for
import numpy as np
from ppts_teleop.core.command_watchdog import brake_decay
from ppts_teleop.core.params.scara_sim import SCHEMA as SIM_SCHEMA
from ppts_teleop.core.robot_model import RobotModel, urdf_path
import pytest
from rclpy.qos import qos_profile_sensor_data
from ros_probe import Probe
from sensor_msgs.msg import JointState, Joy
from sim_world import latest_summary, REMOTE, SIM, SimWorld, wait_summary
from std_msgs.msg import Float64MultiArray, String

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def remote_status(bucket, hardware_id='remote'):
    """Return the newest (level, message) of ``hardware_id`` on /diagnostics, or (None, '')."""
    return _status(bucket, hardware_id, lambda status: (status.level, status.message),
                   (None, ''))


def sim_values(bucket):
    """Return the newest key -> value of scara_sim on /diagnostics ({} if none)."""
    return _status(bucket, 'scara_sim',
                   lambda status: {kv.key: kv.value for kv in status.values}, {})


def _status(bucket, hardware_id, what, default):
    for _, msg in reversed(list(bucket)):
        for status in msg.status:
            if status.hardware_id == hardware_id:
                return what(status)
    return default


def tracking(summaries, after=500, timeout=90.0):
    """Wait until the remote tracks with ``after`` samples after T; return the summary."""
    return wait_summary(summaries, lambda s: s.get('state') == 'TRACKING'
                        and s.get('samples_after_T', 0) > after, timeout)


def test_bad_command_poses_and_bad_joint_states_are_dropped_and_counted():
    with Probe() as probe:
        summaries = probe.subscribe('remote/summary', String)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        sim = NodeProcess('scara_sim', params_file=config('scara_sim.yaml'), params=SIM)
        remote = NodeProcess('remote', params_file=config('remote.yaml'), params=REMOTE)
        world = SimWorld(probe)
        try:
            s = tracking(summaries)
            assert s.get('state') == 'TRACKING', remote.output()
            before = dict(s)
            # Poses: non-finite values are dropped; 1e308 m is a place outside the workspace:
            # clamped into it (and counted) like any other; stamps are checked in order.
            now = world.now_ns - int(0.5e9)
            bad = [world.pose(math.nan, 0.0), world.pose(math.inf, 0.0),
                   world.pose(0.05, -math.inf)]
            for msg in bad:
                world.pose_pub.publish(msg)
            world.run_for(0.05, 10.0)
            # Sent in the clock's thread, right after one of its steps: no circle pose comes
            # between the newest one (whose stamp is repeated) and these (from a test thread,
            # one could, and the repeat would count as out of order instead).
            injected = threading.Event()

            def bad_stamps(world):
                last = world.last_stamp_ns
                for stamp in (last, last - 5_000_000, 0, now + 100 * 10**9):
                    # repeated, older, zero, future
                    world.pose_pub.publish(world.pose(0.09, 0.0, stamp_ns=stamp))
                injected.set()
                return False
            world.each_step(bad_stamps)
            assert injected.wait(10.0)
            s = wait_summary(summaries, lambda s: s['nan_drops'] >= before['nan_drops'] + 3
                             and s['future_stamp_drops'] >= 1, 20.0)
            assert s['nan_drops'] == before['nan_drops'] + 3, s
            assert s['duplicate_drops'] == before['duplicate_drops'] + 1, s
            assert s['out_of_order_drops'] == before['out_of_order_drops'] + 2, s
            assert s['future_stamp_drops'] == 1, s
            # The circle goes on: later poses still count (the future stamp did not block them).
            commands = s['commands_sent']
            world.run_for(0.5, 20.0)
            s = wait_summary(summaries, lambda s: s['commands_sent'] > commands, 20.0)
            assert s['state'] == 'TRACKING' and s['out_of_order_drops'] == \
                before['out_of_order_drops'] + 2, s

            # Joint states from a second publisher: NaN, empty, wrong length; reported.
            rogue = probe.publisher('joint_states', JointState, qos=qos_profile_sensor_data)
            assert wait_for(lambda: latest_summary(summaries).get('feedback_publishers') == 2,
                            30.0), latest_summary(summaries)
            assert wait_for(lambda: 'publishers on joint_states' in remote_status(diags)[1],
                            30.0), remote_status(diags)
            assert remote_status(diags)[0] == DiagnosticStatus.WARN
            # (one at a time: the remote keeps only the newest joint state, sensor-data QoS)
            names = ['scara_joint1', 'scara_joint2']
            for position, velocity in (([math.nan, 0.0], [0.0, 0.0]), ([], []),
                                       ([0.1], [0.0]), ([0.1, 0.2, 0.3], [0.0, 0.0, 0.0]),
                                       ([0.1, 0.2], [0.0])):
                rejected = latest_summary(summaries)['feedback_rejected']
                msg = JointState(name=names if len(position) == 2 else [], position=position,
                                 velocity=velocity)

                def delivered():
                    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(world.now_ns,
                                                                            10**9)
                    rogue.publish(msg)
                    return latest_summary(summaries)['feedback_rejected'] > rejected
                assert wait_for(delivered, 30.0, interval=0.2), (position, velocity)
            assert s['constraint_violations'] == 0 and s['barrier_violations'] == 0, s
            assert remote.alive() and sim.alive()
            assert remote.interrupt() == 0
        finally:
            world.close(sim, remote)


def test_relay_and_scara_sim_killed_and_restarted():
    with Probe() as probe:
        summaries = probe.subscribe('remote/summary', String)
        efforts = probe.subscribe('effort_controller/commands', Float64MultiArray)
        joints = probe.messages.get('joint_states') or probe.subscribe(
            'joint_states', JointState, qos=qos_profile_sensor_data)
        relay_args = {'params_file': config('relay.yaml'), 'params': SIM}
        procs = {'scara_sim': NodeProcess('scara_sim', params_file=config('scara_sim.yaml'),
                                          params=SIM),
                 'remote': NodeProcess('remote', params_file=config('remote.yaml'),
                                       params=REMOTE),
                 'relay': NodeProcess('relay', **relay_args)}
        # The world is the master: poses stamped now, the relay delays them by 0.5 s.
        world = SimWorld(probe, topic='master/command_pose', stamp_lag=0.0)
        try:
            s = tracking(summaries)
            assert s.get('state') == 'TRACKING', procs['remote'].output()

            # 1. The relay dies (poses paused first so that none is lost in its queue): the
            # command goes stale, the reference holds, the robot comes to rest.
            world.mode = 'pause'
            s = wait_summary(summaries, lambda s: s['state'] == 'STALE_COMMAND', 30.0)
            assert s['state'] == 'STALE_COMMAND', s
            procs['relay'].proc.kill()
            procs['relay'].proc.wait(10)
            world.run_for(1.0, 20.0)
            speeds = [np.linalg.norm(m.velocity) for _, m in list(joints)[-200:]]
            assert max(speeds) < 0.02, speeds[-5:]
            procs['relay'] = NodeProcess('relay', **relay_args)
            assert wait_for(lambda: world.pose_pub.get_subscription_count() > 0, 30.0)
            sent = latest_summary(summaries)['commands_sent']
            world.mode = 'circle'
            s = wait_summary(summaries, lambda s: s['state'] == 'TRACKING'
                             and s['commands_sent'] > sent, 60.0)
            # (At least this one: the relay is not in the clock's lockstep, and a descheduled
            # relay can make the command stale for a while too; the remote then holds.)
            assert s['state'] == 'TRACKING' and s['stale_command_entries'] >= 1, s

            # 2. scara_sim dies (robot at rest on a held command): one zero effort, then
            # nothing until its restart (at the last state it published) brings feedback back.
            world.mode = 'pause'
            s = wait_summary(summaries, lambda s: s['state'] == 'STALE_COMMAND', 30.0)
            world.run_for(1.0, 20.0)
            last = list(joints)[-1][1]
            world.lockstep = False
            procs['scara_sim'].proc.kill()
            procs['scara_sim'].proc.wait(10)
            s = wait_summary(summaries, lambda s: s['state'] == 'STALE_FEEDBACK', 30.0)
            assert s['state'] == 'STALE_FEEDBACK' and s['zero_commands'] == 1, s
            sent = s['commands_sent']
            world.run_for(0.5, 20.0)
            s = wait_summary(summaries, lambda s: s['state'] == 'STALE_FEEDBACK', 10.0)
            assert s['commands_sent'] == sent and s['zero_commands'] == 1, s
            assert list(efforts[-1][1].data) == [0.0, 0.0]
            # Lockstep again before the restart, so the clock waits for the new process from
            # its first state on (a start-up stall longer than feedback_timeout would otherwise
            # make the feedback stale a second time; CI saw 2 entries).
            world.lockstep = True
            restart = {**SIM, 'initial_position': list(last.position)}
            procs['scara_sim'] = NodeProcess('scara_sim', params_file=config('scara_sim.yaml'),
                                             params=restart)
            assert wait_for(lambda: _stamp_s(list(joints)[-1][1]) > _stamp_s(last), 30.0)
            # Feedback is back: control resumes (holding the stale command's pose) before the
            # commands do; the one zero effort was the only command without feedback.
            s = wait_summary(summaries, lambda s: s['state'] == 'STALE_COMMAND', 30.0)
            assert s['state'] == 'STALE_COMMAND' and s['zero_commands'] == 1, s
            sent = s['commands_sent']
            world.mode = 'circle'
            s = wait_summary(summaries, lambda s: s['state'] == 'TRACKING'
                             and s['commands_sent'] > sent, 60.0)
            assert s['state'] == 'TRACKING' and s['stale_feedback_entries'] == 1, s
            world.run_for(1.0, 30.0)
            s = wait_summary(summaries, lambda s: s['samples_after_T'] > 0, 10.0)
            assert s['constraint_violations'] == 0 and s['barrier_violations'] == 0, s
            assert all(proc.alive() for proc in procs.values())
            assert procs['remote'].interrupt() == 0
        finally:
            world.close(*procs.values())


def _stamp_s(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def test_the_deadman_holds_the_robot_until_pressed_and_when_released():
    """
    enable_topic: the device's buttons (sensor_msgs/Joy, button 0).

    Not pressed: no command reaches the reference (the remote waits, sends nothing); pressed:
    tracking; released: commands are refused (counted, reported), the command goes stale and
    the robot comes to rest where it was.
    """
    params = {**REMOTE, 'enable_topic': 'haptic/right/buttons', 'enable_button': 0}
    with Probe() as probe:
        summaries = probe.subscribe('remote/summary', String)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        joints = probe.messages.get('joint_states') or probe.subscribe(
            'joint_states', JointState, qos=qos_profile_sensor_data)
        sim = NodeProcess('scara_sim', params_file=config('scara_sim.yaml'), params=SIM)
        remote = NodeProcess('remote', params_file=config('remote.yaml'), params=params)
        world = SimWorld(probe)
        buttons = probe.publisher('haptic/right/buttons', Joy, sensor=True)
        held = {'enable': 0, 'run': True}

        def press(world):
            # Every 10 ms of simulated time, in the clock's thread: the press is never older
            # than enable_timeout (0.25 s) however the test's threads are scheduled, so the
            # one release counted is the test's.
            if world.step % 10 == 0:
                msg = Joy(buttons=[held['enable'], 0])
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(world.now_ns, 10**9)
                buttons.publish(msg)
            return held['run']
        world.each_step(press)
        try:
            s = wait_summary(summaries, lambda s: s.get('deadman_refused', 0) > 50, 60.0)
            assert s.get('deadman_refused', 0) > 50, remote.output()
            assert s['state'] == 'WAITING' and s['commands_sent'] == 0, s
            assert wait_for(lambda: 'not enabled (deadman)' in remote_status(diags)[1], 30.0)
            held['enable'] = 1
            s = tracking(summaries, after=200)
            assert s.get('state') == 'TRACKING', s
            refused = s['deadman_refused']
            held['enable'] = 0
            s = wait_summary(summaries, lambda s: s['state'] == 'STALE_COMMAND', 30.0)
            assert s['state'] == 'STALE_COMMAND' and s['deadman_releases'] == 1, s
            world.run_for(1.0, 20.0)
            s = wait_summary(summaries, lambda s: s['deadman_refused'] > refused, 10.0)
            assert s['deadman_refused'] > refused
            speeds = [np.linalg.norm(m.velocity) for _, m in list(joints)[-200:]]
            assert max(speeds) < 0.02, speeds[-5:]
            assert s['constraint_violations'] == 0, s
            assert remote.interrupt() == 0
        finally:
            held['run'] = False
            world.close(sim, remote)


def test_the_remote_killed_while_tracking_the_plant_brakes_and_a_restart_tracks_again():
    """
    SIGKILL of the remote mid-run, on simulated time (the clock follows scara_sim alone then).

    Expected: the last command is held (zero-order hold) until command_timeout after the last
    one that arrived, never sooner; then every state's effort is the brake -D v (v of the start
    of the tick's last plant step: to the change of v over that step, at most 2/10 of its change
    over the 1 ms between states); E = v'M v/2 decays at least as exp(-2 mu t) (mu of
    ``brake_decay``), so the arm comes to rest within sqrt(2 E_b / m_min) / mu of where the brake
    began, inside its joint limits. The restarted remote tracks again (commands flow, the
    constraint holds, |z1| within eps after its T); scara_sim counts one timeout.
    """
    plant = SIM_SCHEMA.build({})            # the values of scara_sim.yaml (test_params)
    timeout, damping = plant.command_timeout, np.array(plant.brake_damping)
    model = RobotModel.from_urdf(urdf_path(plant.urdf))
    mu, m_min = brake_decay(model, plant.brake_damping)
    with Probe() as probe:
        summaries = probe.subscribe('remote/summary', String)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        joints = probe.messages.get('joint_states') or probe.subscribe(
            'joint_states', JointState, qos=qos_profile_sensor_data)
        sim = NodeProcess('scara_sim', params_file=config('scara_sim.yaml'), params=SIM)
        remote = NodeProcess('remote', params_file=config('remote.yaml'), params=REMOTE)
        world = SimWorld(probe)
        try:
            s = tracking(summaries)
            assert s.get('state') == 'TRACKING', remote.output()
            assert wait_for(lambda: sim_values(diags).get('command_timeouts') == '0', 30.0)
            world.follow_remote = False
            remote.proc.kill()
            remote.proc.wait(10)
            killed = world.sim_seconds()       # no command is sent after this
            world.run_for(timeout + 1.0, 60.0)
            assert wait_for(lambda: sim_values(diags).get('braking') == 'True', 30.0)
            level, message = remote_status(diags, 'scara_sim')
            assert level == DiagnosticStatus.WARN and 'no effort command for' in message, message
            assert 'braking' in message and sim_values(diags)['command_timeouts'] == '1'

            # One state per stamp (a tick on an unchanged clock publishes its state again).
            states = sorted({_stamp_s(m): m for _, m in list(joints)
                             if _stamp_s(m) > killed - 1.0}.items())
            states = [m for _, m in states]
            t = np.array([_stamp_s(m) for m in states])
            q, v, effort = (np.array([getattr(m, f) for m in states])
                            for f in ('position', 'velocity', 'effort'))
            # Held: the effort of 50 ms after the kill (commands in flight delivered by then).
            held = effort[np.searchsorted(t, killed + 0.05)]
            same = np.all(effort == held, axis=1)
            assert np.any(~same & (t > killed)), effort[-5:]
            b = int(np.argmax(~same & (t > killed)))        # the first braked state
            h = b
            while h > 0 and same[h - 1]:
                h -= 1                                      # the held run began at t[h]
            assert t[b] >= t[h] + timeout - 1e-3 - 1e-6, (t[h], t[b])  # never sooner
            assert t[b] <= killed + timeout + 0.01, (killed, t[b])     # + the last in flight
            braked = slice(b, None)
            assert t[-1] - t[b] > 0.9
            # The published effort is the last plant step's brake, -D v at that step's start:
            # off -D v(end of tick) by D times v's change over one 0.1 ms step, a tenth of its
            # change over the 1 ms tick. A tenth of the tick's change alone fails where v turns
            # within the tick (the joints are coupled), so the change of the tick before or
            # after, whichever is larger, bounds it, with a factor 2 of margin.
            change = np.abs(np.diff(v[b:], axis=0))            # change into each state b+1..
            around = np.maximum(change, np.vstack([change[1:], change[-1:]]))
            assert np.all(np.abs(effort[b + 1:] + damping * v[b + 1:])
                          <= damping * 0.2 * around + 1e-12)
            energy = np.array([0.5 * vi @ model.mass(qi) @ vi for qi, vi in zip(q, v)])
            bound = energy[b] * np.exp(-2.0 * mu * (t[braked] - t[b]))
            assert np.all(energy[braked] <= bound * (1 + 1e-9) + 1e-15), \
                np.max(energy[braked] - bound)
            reach = np.sqrt(2.0 * energy[b] / m_min) / mu           # rad: the brake's path
            assert np.all(np.linalg.norm(q[braked] - q[b], axis=1) <= reach + 1e-9)
            assert np.linalg.norm(v[-1]) <= np.sqrt(2.0 * energy[b] / m_min) * np.exp(
                -mu * (t[-1] - t[b])) + 1e-12
            assert np.all((q > model.lower_limit) & (q < model.upper_limit))

            count = len(summaries)
            desired = probe.messages['remote/desired_joint_states']
            seen = len(desired)
            # In lockstep with the new remote from its first period on: a gap of more than
            # scara_sim's command_timeout in its commands would count a second timeout.
            world.follow_new_remote()
            remote = NodeProcess('remote', params_file=config('remote.yaml'), params=REMOTE)
            assert wait_for(lambda: len(desired) > seen, 60.0), remote.output()
            assert wait_for(lambda: len(summaries) > count and latest_summary(summaries).get(
                'samples_after_T', 0) > 500, 90.0), remote.output()
            s = latest_summary(summaries)
            assert s['state'] == 'TRACKING' and s['commands_sent'] > 0, s
            assert s['constraint_violations'] == 0 and s['barrier_violations'] == 0, s
            assert s['z1_max_after_T'] <= s['eps_bound'], s
            assert wait_for(lambda: sim_values(diags).get('braking') == 'False', 30.0)
            assert sim_values(diags)['command_timeouts'] == '1'
            assert remote.interrupt() == 0 and sim.alive()
        finally:
            world.close(sim, remote)
