"""
The remote side's world for tests: a simulated /clock in 1 ms steps and delayed circle poses.

Shared by the remote's node tests and the fault suite (test/faults): the clock advances in
lockstep with scara_sim and the remote, so what a test sees does not depend on the load.
"""
from collections import deque
import json
import math
import threading
import time

from geometry_msgs.msg import PoseStamped

from harness import wait_for

import numpy as np
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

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
# With follow_relay(): a pose published at t is to be out of the relay by t + its delay + this.
# Poses are 10 ms apart (+ 0-3 ms jitter), so the remote gets them at most 10 + 3 + 100 ms (+ a
# step) apart, well below COMMAND_TIMEOUT: a descheduled relay cannot make the command stale,
# and a relay late by less than the slack costs no wait.
RELAY_SLACK = 0.1  # s
# A stamp this far past the clock's now is one of the time line before a jump back (the
# tests jump by seconds; a node never runs ahead of the clock by more than a few steps).
AHEAD_NS = 1_000_000_000


class SimWorld:
    """
    Test-side /clock and 'relay output': the clock in 1 ms steps, delayed circle poses.

    Poses are sampled every 10 ms of simulated time, stamped DELAY earlier, and published 0-3
    steps late (seeded jitter). ``mode``: 'circle', 'nan', 'far' (outside the workspace), 'off',
    'pause' (no poses, and the circle's phase stands still, so that it resumes where it stopped).
    With ``lockstep`` the clock advances only once scara_sim has published the state of the
    current step (or LOCKSTEP_WAIT passed), so a descheduled simulator does not fall behind;
    and, with ``follow_remote`` (clear it while the remote is dead), once the remote has done its
    period of the step; after :meth:`follow_relay`, once the relay (master/command_pose ->
    delayed/command_pose) has released what is due. :meth:`each_step` and :meth:`play` act in
    the clock's own thread, at exact simulated times (a test thread's timing follows the load).
    :meth:`close` stops the clock and interrupts the processes still alive.
    """

    def __init__(self, probe, seed=7, topic='delayed/command_pose', stamp_lag=DELAY):
        self.clock_pub = probe.publisher('/clock', Clock, qos=10)
        self.pose_pub = probe.publisher(topic, PoseStamped, qos=100)
        self.stamp_lag_ns = int(stamp_lag * 1e9)
        self.paused_ns = 0          # time spent in mode 'pause': the circle's phase stands still
        self.last_stamp_ns = None   # stamp of the newest pose published
        self.rng = np.random.default_rng(seed)
        self.mode = 'circle'
        self.sent = {'circle': 0, 'nan': 0, 'far': 0}
        self.now_ns = 1000 * 10 ** 9
        self.lockstep = True
        self.follow_remote = True
        self._desired_floor = 0     # periods of a dead remote (follow_new_remote())
        self._probe = probe
        self._relay_wait_ns = None  # follow_relay(): delay + slack (ns)
        self._relayed = deque()     # (due ns, stamp ns) of the poses the relay is to release
        self._relay_expect = None   # the stamp of the newest pose due out of the relay
        self._delayed = None        # what the relay released (delayed/command_pose)
        self._jumps = []            # clock jumps (ns) to apply at the next step (jump())
        self._hooks = []            # callables run at the end of every step (each_step())
        self.step = 0               # steps of the clock so far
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
        phase = 2 * math.pi * ((stamp_ns - self.paused_ns) * 1e-9 % PERIOD) / PERIOD
        x, y = RADIUS * math.cos(phase), RADIUS * math.sin(phase)
        if mode == 'nan':
            x = math.nan
        elif mode == 'far':
            x, y = 1.0, 0.2
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation.w = 1.0
        return msg

    def _run(self):
        next_t = time.monotonic()
        while self._running:
            self.now_ns += STEP_NS
            while self._jumps:        # the operator's circle goes on where it was
                jump = self._jumps.pop()
                self.now_ns += jump
                self.paused_ns += jump
                self._relayed.clear()     # the relay drops what it holds across a jump
                self._relay_expect = None
            self.step += 1
            step = self.step
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = divmod(self.now_ns, 10 ** 9)
            self.clock_pub.publish(clock)
            mode = self.mode
            if mode == 'pause':
                self.paused_ns += STEP_NS
            if step % 10 == 0 and mode not in ('off', 'pause'):
                late = int(self.rng.integers(0, 4))
                pose = self._pose(self.now_ns - self.stamp_lag_ns, mode)
                self._pending.append((step + late, pose))
                self.sent[mode] += 1
            while self._pending and self._pending[0][0] <= step:
                pose = self._pending.pop(0)[1]
                self.pose_pub.publish(pose)
                self.last_stamp_ns = _stamp_ns(pose)
                if self._relay_wait_ns is not None:
                    self._relayed.append((self.now_ns + self._relay_wait_ns, self.last_stamp_ns))
            for hook in list(self._hooks):
                if not hook(self):
                    self._hooks.remove(hook)
            next_t += WALL_PER_STEP
            time.sleep(max(0.0, next_t - time.monotonic()))
            if self.lockstep:
                wait_for(self._stepped, LOCKSTEP_WAIT, interval=0.0005)
                next_t = max(next_t, time.monotonic())

    def _stepped(self):
        """Tell whether scara_sim, the remote once tracking, and a followed relay are done."""
        states, desired = self._states, self._desired
        relayed, delayed = self._relayed, self._delayed
        while relayed and relayed[0][0] <= self.now_ns:
            self._relay_expect = relayed.popleft()[1]
        if self._relay_expect is not None and not (
                delayed and _reached(_stamp_ns(delayed[-1][1]), self._relay_expect)):
            return False
        return bool(states) and _reached(_stamp_ns(states[-1][1]), self.now_ns) and (
            not self.follow_remote or len(desired) <= self._desired_floor
            or _reached(_stamp_ns(desired[-1][1]), self.now_ns))

    def follow_new_remote(self):
        """
        Follow a remote (re)started from now on, from its first period on.

        The clock waits for its periods as soon as it publishes one, not from whenever a test
        thread sets ``follow_remote`` (a start-up stall, or the test thread descheduled,
        would let the clock run ahead of the new controller meanwhile).
        """
        self._desired_floor = len(self._desired)
        self.follow_remote = True

    def follow_relay(self, delay=DELAY, slack=RELAY_SLACK, timeout=30.0):
        """
        From now on, also wait for the relay between ``topic`` and delayed/command_pose.

        A pose published at t is to be released by t + ``delay`` + ``slack`` (RELAY_SLACK).
        Call it once the relay forwards (it waits for its first output, up to ``timeout``);
        returns whether it did.
        """
        self._delayed = self._probe.messages.get('delayed/command_pose') or \
            self._probe.subscribe('delayed/command_pose', PoseStamped)
        if not wait_for(lambda: self._delayed, timeout):
            return False
        self._relay_wait_ns = int(round((delay + slack) * 1e9))
        return True

    def each_step(self, hook):
        """
        Call ``hook(world)`` at the end of every step (after its /clock and poses).

        It runs in the clock's thread, so nothing else is published between two of its
        publications, and the step it runs in is exact; it is dropped once it returns False.
        """
        self._hooks.append(hook)

    def play(self, plan):
        """
        Set ``mode`` to each (mode, seconds) of ``plan`` in turn, for that simulated time.

        The last mode stays. Returns a threading.Event that is set once the plan has run.
        """
        queue = [(mode, int(round(seconds * 1e9 / STEP_NS))) for mode, seconds in plan]
        done = threading.Event()
        left = [0]                  # steps the current mode still lasts

        def hook(world):
            while left[0] == 0:
                if not queue:
                    done.set()
                    return False
                world.mode, left[0] = queue.pop(0)
            left[0] -= 1
            return True
        self.each_step(hook)
        return done

    def jump(self, seconds):
        """Set the clock ``seconds`` ahead (< 0: back) at the next step; poses go on."""
        self._jumps.append(int(round(seconds * 1e9)))

    def run_for(self, seconds, timeout):
        """Wait until ``seconds`` of simulated time have passed (wall ``timeout``)."""
        target = self.now_ns + int(seconds * 1e9)
        return wait_for(lambda: self.now_ns >= target, timeout)

    def pose(self, x, y, stamp_ns=None):
        """Return a command pose at (x, y) m stamped ``stamp_ns`` (default: now - DELAY)."""
        msg = self._pose(self.now_ns - self.stamp_lag_ns, 'circle')
        if stamp_ns is not None:
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10 ** 9)
        msg.pose.position.x, msg.pose.position.y = x, y
        return msg

    def close(self, *procs):
        """Stop the clock, then interrupt (SIGINT) each of ``procs`` that is still alive."""
        self._running = False
        self._thread.join(2.0)
        for proc in procs:
            if proc.alive():
                proc.interrupt()


def _reached(stamp_ns, target_ns):
    """
    Tell whether a message stamped ``stamp_ns`` shows the step ``target_ns`` done.

    A stamp more than AHEAD past the target belongs to the time line before a jump back: it
    shows nothing of the new one (before, the clock ran free after a jump back until every node
    had published on the new line, and a node descheduled then fell behind it).
    """
    return 0 <= stamp_ns - target_ns < AHEAD_NS


def _stamp_ns(msg):
    return msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec


def latest_summary(bucket):
    return json.loads(bucket[-1][1].data) if bucket else {}


def wait_summary(bucket, predicate, timeout):
    """Wait for a summary that satisfies ``predicate``; return it (or the last one)."""
    wait_for(lambda: bucket and predicate(latest_summary(bucket)), timeout)
    return latest_summary(bucket)
