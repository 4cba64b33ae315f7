"""remote + scara_sim: event-triggered tracking of a delayed circle, watchdog, bad input."""
import json
import math
import threading
import time

from geometry_msgs.msg import PoseStamped
from harness import config, NodeProcess, wait_for
import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data
from ros_probe import Probe
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

RADIUS = 0.09  # m, the paper's circle
PERIOD = 4.0   # s
DELAY = 0.5    # s, stamps lag as after the relay
STEP_NS = 1_000_000  # simulated time per clock step (1 ms, the control period)
# Simulated time (use_sim_time, /clock from the test) runs slower than the wall clock here, so
# that the 1 kHz loops of two processes keep their deadlines on a loaded 2-core machine: the
# test checks the control logic, not the machine (docs/remote.md has real-time figures).
# The clock also waits for the remote's period of each step (its desired_joint_states, published
# every period with state_decimation 1): a descheduled controller does not fall behind the plant
# either, so what the test sees does not depend on how busy the machine is.
WALL_PER_STEP = 0.002  # s of wall time per simulated ms, at least
LOCKSTEP_WAIT = 1.0    # s: the clock waits (up to this) for the state and period of each step
SIM = {'use_sim_time': True}
REMOTE = {**SIM, 'state_decimation': 1}
COMMAND_TIMEOUT = 0.25  # s, remote.yaml


class SimWorld:
    """
    Test-side /clock and 'relay output': the clock in 1 ms steps, delayed circle poses.

    Poses are sampled every 10 ms of simulated time, stamped DELAY earlier, and published 0-3
    steps late (seeded jitter). ``mode``: 'circle', 'nan', 'far' (outside the workspace), 'off'.
    With ``lockstep`` the clock advances only once scara_sim has published the state of the
    current step (or LOCKSTEP_WAIT passed), so a descheduled simulator does not fall behind.
    """

    def __init__(self, probe, seed=7):
        self.clock_pub = probe.publisher('/clock', Clock, qos=10)
        self.pose_pub = probe.publisher('delayed/command_pose', PoseStamped, qos=100)
        self.rng = np.random.default_rng(seed)
        self.mode = 'circle'
        self.sent = {'circle': 0, 'nan': 0, 'far': 0}
        self.now_ns = 1000 * 10 ** 9
        self.lockstep = True
        self._states = probe.messages.get('joint_states') or probe.subscribe(
            'joint_states', JointState, qos=qos_profile_sensor_data)
        self._desired = probe.messages.get('remote/desired_joint_states') or probe.subscribe(
            'remote/desired_joint_states', JointState)
        self._pending = []
        self._running = True
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def sim_seconds(self):
        return self.now_ns * 1e-9

    def _pose(self, stamp_ns, mode):
        msg = PoseStamped()
        msg.header.frame_id = 'master'
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10 ** 9)
        phase = 2 * math.pi * (stamp_ns * 1e-9 % PERIOD) / PERIOD
        x, y = RADIUS * math.cos(phase), RADIUS * math.sin(phase)
        if mode == 'nan':
            x = math.nan
        elif mode == 'far':
            x, y = 1.0, 0.2
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation.w = 1.0
        return msg

    def _run(self):
        step = 0
        next_t = time.monotonic()
        while self._running:
            self.now_ns += STEP_NS
            step += 1
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = divmod(self.now_ns, 10 ** 9)
            self.clock_pub.publish(clock)
            mode = self.mode
            if step % 10 == 0 and mode != 'off':
                late = int(self.rng.integers(0, 4))
                pose = self._pose(self.now_ns - int(DELAY * 1e9), mode)
                self._pending.append((step + late, pose))
                self.sent[mode] += 1
            while self._pending and self._pending[0][0] <= step:
                self.pose_pub.publish(self._pending.pop(0)[1])
            next_t += WALL_PER_STEP
            time.sleep(max(0.0, next_t - time.monotonic()))
            if self.lockstep:
                wait_for(self._stepped, LOCKSTEP_WAIT, interval=0.0005)
                next_t = max(next_t, time.monotonic())

    def _stepped(self):
        """Tell whether scara_sim, and the remote once tracking, have done the current step."""
        states, desired = self._states, self._desired
        return bool(states) and _stamp_ns(states[-1][1]) >= self.now_ns and (
            not desired or _stamp_ns(desired[-1][1]) >= self.now_ns)

    def run_for(self, seconds, timeout):
        """Wait until ``seconds`` of simulated time have passed (wall ``timeout``)."""
        target = self.now_ns + int(seconds * 1e9)
        return wait_for(lambda: self.now_ns >= target, timeout)

    def close(self):
        self._running = False
        self._thread.join(2.0)


def _stamp_ns(msg):
    return msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec


def latest_summary(bucket):
    return json.loads(bucket[-1][1].data) if bucket else {}


def wait_summary(bucket, predicate, timeout):
    """Wait for a summary that satisfies ``predicate``; return it (or the last one)."""
    wait_for(lambda: bucket and predicate(latest_summary(bucket)), timeout)
    return latest_summary(bucket)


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
            world.mode = 'nan'
            world.run_for(0.1, 5.0)
            world.mode = 'far'
            world.run_for(0.05, 5.0)
            world.mode = 'circle'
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
            # Every published effort command is a trigger event or the one safe zero.
            assert probe.count('effort_controller/commands') == (
                final['commands_sent'] + final['zero_commands'])
            assert probe.count('remote/trigger_events') == final['commands_sent']
            assert list(efforts[-1][1].data) == [0.0, 0.0]
            assert final['commands_sent'] >= sent_before
            assert all(m.data[1] or m.data[2] for _, m in events)
            assert remote.interrupt() == 0
        finally:
            world.close()
            for proc in (sim, remote):
                if proc.alive():
                    proc.interrupt()


@pytest.mark.ros
@pytest.mark.parametrize('params,reason', [
    ({'T': 0.0}, 'T'),
    ({'T': 1.0, 'alpha': 1.0}, 'alpha'),
    ({'a': 0.5, 'T': 1.0}, 'a > alpha'),
    ({'trigger_gamma': [0.1]}, 'trigger_gamma'),
    ({'controller': 'abc'}, 'JSON object'),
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
            world.close()
            if composed.alive():
                composed.interrupt()
