"""
Remote side: delayed Cartesian commands -> joint reference -> PPTS controller -> event trigger.

Inputs: ``delayed/command_pose`` (geometry_msgs/PoseStamped in the master frame, header.stamp =
the device sample time), ``joint_states`` (sensor_msgs/JointState of the SCARA).
Output: ``effort_controller/commands`` (std_msgs/Float64MultiArray, N m), published ONLY when the
event trigger (eqs. 9-10) fires on some joint, plus one zero command when feedback goes stale,
plus the held command again after ``command_keepalive`` s without one while controlling (a
keep-alive for scara_sim's command watchdog, no event: ``layout.dim[0].label`` 'keepalive').
For people and tools: ``remote/desired_joint_states``, ``remote/controller_state``,
``remote/trigger_events``, ``remote/summary`` (JSON, every ``SUMMARY_PERIOD``) and
``/diagnostics`` (half a period after each summary, from it).

Pipeline per command pose: workspace map (master -> robot base) -> IK (clamped into the usable
annulus) -> reference generator sample. Per control period (timer at ``control_rate`` on the node
clock): watchdog -> reference (x1d, dx1d, ddx1d) -> PracticalController -> EventTrigger.
The PPTS clock starts (t0 = 0 of sigma, kc, delta_kc) at the first control period in which both
a command and fresh feedback are present; it is not restarted by stale data.

The once-a-second work runs at the end of a control period, where the next one is furthest:
the summary in one period, /diagnostics in another half a second later. Built together in one
timer callback they held the thread 1.2-3.8 ms, and 1-3 periods started late every second
(docs/performance.md, phase 10).

joint_states is read at the start of each control period, the newest state taken from its
subscription (nodes/taken.py; depth 1), as ros2_control reads its hardware before the update: no
callback per state, and the period acts on the freshest one. It is read raw, by the CDR codec
(nodes/wire.py), cheaper than rclpy's conversion into a message (docs/performance.md); its type
and QoS are unchanged. The command poses that came since the last period are taken before it,
arriving at its start, as the replay's pipeline delivers them (core/teleop_pipeline.py). So no
callback runs between periods (a command pose took 0.2-0.45 ms of the thread, and started just
before a period made it late), and the thread wakes once a period, not once more per pose
(docs/performance.md, phase 11).
"""
import json
import math

from geometry_msgs.msg import PoseStamped

from ppts_teleop.core.cdr import JointStateCodec
from ppts_teleop.core.closed_loop import ClosedLoop
from ppts_teleop.core.deadline import DeadlineMonitor
from ppts_teleop.core.keepalive import KEEPALIVE_LABEL
from ppts_teleop.core.params.remote import SCHEMA
from ppts_teleop.core.params.scara_sim import SCHEMA as SIM_SCHEMA
from ppts_teleop.core.recent import Recent
from ppts_teleop.core.remote_loop import RemoteLoop
from ppts_teleop.core.watchdog import WatchdogState
from ppts_teleop.nodes.clock_timer import ClockTimer
from ppts_teleop.nodes.diagnostics import FrequencyStatus, OK, Updater, WARN
from ppts_teleop.nodes.log_throttle import LogThrottle
from ppts_teleop.nodes.params import declare_params
from ppts_teleop.nodes.runtime import exit_with, run_node
from ppts_teleop.nodes.taken import never_called, served, take_all, Taken
from ppts_teleop.nodes.wire import joint_state_image

from rclpy.node import Node
from rclpy.qos import HistoryPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool, Float64MultiArray, MultiArrayDimension, String

JOINT_NAMES = ('scara_joint1', 'scara_joint2')
LOCKSTEP_CATCH_UP = 1.0  # s of missed control periods an in-process plant catches up
SUMMARY_PERIOD = 1.0     # s between two remote/summary messages (and two /diagnostics)
DIAGNOSTICS_PHASE = 0.5  # s after a summary: /diagnostics, from that summary
STATE_FIELDS = ('t,x1d0,x1d1,x10,x11,e10,e11,e20,e21,z10,z11,kc,lower0,lower1,upper0,upper1,'
                'tau0,tau1,u0,u1,fired0,fired1')
EVENT_FIELDS = 't,fired0,fired1,inter_event0,inter_event1'


def _strict_json(value):
    """Replace NaN and infinities (no JSON literal) by None, recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict_json(v) for v in value]
    return value


class Remote(Node):
    """Remote controller node (module doc): ROS wiring of :class:`RemoteLoop`."""

    def __init__(self, hardware=None):
        super().__init__('remote')
        p = declare_params(self, SCHEMA, on_change=self.on_parameters,
                           known=() if hardware is None else SIM_SCHEMA.by_name)
        self.config = p
        self.loop = RemoteLoop(p)
        self.epoch = None  # node-clock seconds subtracted from every time (float precision)
        self.effort_pub = self.create_publisher(Float64MultiArray, 'effort_controller/commands',
                                                100)
        self.desired_pub = self.create_publisher(JointState, 'remote/desired_joint_states', 10)
        self.state_pub = self.create_publisher(Float64MultiArray, 'remote/controller_state', 100)
        self.event_pub = self.create_publisher(Float64MultiArray, 'remote/trigger_events', 100)
        self.summary_pub = self.create_publisher(String, 'remote/summary', 10)
        self._taken = Taken()   # inputs taken by the period, never an executor callback
        self.pose_sub = self.create_subscription(PoseStamped, 'delayed/command_pose',
                                                 never_called, 100, callback_group=self._taken)
        # Only the newest joint state matters: depth 1, best effort (no backlog to work off).
        newest = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                            history=HistoryPolicy.KEEP_LAST)
        # hardware: an in-process SimHardware (remote_composed) read and written by a
        # ClosedLoop every period, as ros2_control runs a hardware component; else
        # joint_states over DDS. The loop runs the periods a late timer tick missed (lockstep);
        # more than LOCKSTEP_CATCH_UP behind, the backlog is dropped.
        self.closed_loop = None if hardware is None else ClosedLoop(
            hardware, self._lockstep_update, self.loop.dt, max_backlog=LOCKSTEP_CATCH_UP)
        self.last_wall_tick = None
        self.tick_periods = Recent(20000)  # wall time between timer ticks (s)
        self._clock = self.get_clock()
        self._zero = [0.0, 0.0]
        self._codec = JointStateCodec(JOINT_NAMES)  # reads the raw joint_states
        # Published messages are reused: publish() serializes them at once.
        self._effort = Float64MultiArray()
        self._keepalive = Float64MultiArray()
        self._keepalive.layout.dim = [MultiArrayDimension(label=KEEPALIVE_LABEL, size=2,
                                                          stride=2)]
        self._event = Float64MultiArray()
        self._event.layout.dim = [MultiArrayDimension(label=EVENT_FIELDS, size=5, stride=5)]
        n_state = len(STATE_FIELDS.split(','))
        self._controller_state = Float64MultiArray()
        self._controller_state.layout.dim = [MultiArrayDimension(label=STATE_FIELDS,
                                                                 size=n_state, stride=n_state)]
        self._desired = JointState(name=list(JOINT_NAMES))
        self._names = None                    # joint_states name order seen last ...
        self._index = [0, 1]                  # ... and the indices of JOINT_NAMES in it
        self.state_decimation = p.state_decimation
        # Warnings of the per-message paths, at most one a second each (log_throttle.py).
        self._log_clamped, self._log_dropped, self._log_rejected, self._log_stale = (
            LogThrottle(1.0) for _ in range(4))
        self.poses_received = 0      # input counts, read by the diagnostics' rate checks
        self.states_received = 0
        self.state_sub = None if hardware is not None else self.create_subscription(
            JointState, 'joint_states', never_called, newest, raw=True,
            callback_group=self._taken)
        self.enable_sub = self._enable_subscription(p.enable_topic, p.enable_button)
        self.deadlines = DeadlineMonitor(self.loop.dt)  # timer ticks > dt/2 late, skipped
        # The rcl timer's periods are due on a grid from its creation, whenever the spin starts.
        self._timer_start = self._now()
        self.timer = ClockTimer(self, self.loop.dt, self.on_control)
        self.diagnostics = Updater(self, SUMMARY_PERIOD, hardware_id='remote', timer=False)
        self.last_summary = None          # the summary published last (dict)
        self._next_summary = None         # node-clock s (from the first period)
        self._next_diagnostics = math.inf
        self.diagnostics.add('controller', self.on_diagnostics)
        d = p.diagnostics
        self.diagnostics.add_frequency(FrequencyStatus(
            'delayed/command_pose rate', *d.command_rate, count=lambda: self.poses_received))
        if hardware is None:
            self.diagnostics.add_frequency(FrequencyStatus(
                'joint_states rate', *d.feedback_rate, count=lambda: self.states_received))
        c, t = p.controller, p.trigger
        self.get_logger().info(
            f'remote: {p.control_rate:.0f} Hz, T={c.T} s, eps={c.eps} rad, '
            f'kc={list(c.kc)}, delta_kc={list(c.delta_kc)}, '
            f'trigger {t.kind} beta={list(t.beta)} gamma={list(t.gamma)} N m, '
            + ('feedback predicted over its measured age' if p.feedback.prediction else
               f'controller compensates {c.feedback_delay_steps} sample(s) of delay'))

    @property
    def subscriptions(self):
        """Subscriptions an executor serves: not the poses, not joint_states (taken)."""
        return served(super().subscriptions, getattr(self, '_taken', None))

    def on_parameters(self, config, names):
        """Apply a valid parameter set from the next control period (read-only ones refused)."""
        changed = self.loop.reconfigure(config)
        self.config = config
        self.state_decimation = config.state_decimation
        self.get_logger().info(f'parameters {sorted(names)} set: {changed or "no change"}')

    def _now(self):
        now = self._clock.now().nanoseconds * 1e-9
        if self.epoch is None:
            self.epoch = now
        return now - self.epoch

    def _seconds(self, stamp):
        return stamp.sec + 1e-9 * stamp.nanosec - self.epoch

    def on_pose(self, msg, now):
        """Map a command pose to joint angles and add it to the reference (arrival: now)."""
        self.poses_received += 1
        position = msg.pose.position
        result = self.loop.on_pose(now, self._seconds(msg.header.stamp),
                                   [position.x, position.y, position.z])
        stats = self.loop.stats
        if result.clamped and self._log_clamped.due():
            self.get_logger().warn(f'command {result.reason} ({stats.ik_clamps} so far)')
        if not result.accepted and self._log_dropped.due():
            self.get_logger().warn(
                f'dropped command pose: {result.reason} ({stats.nan_drops} non-finite, '
                f'{stats.out_of_order} out of order, {stats.duplicates} repeated so far)')

    def _enable_subscription(self, topic, button):
        """Subscribe to the enable input (Bool, or a Joy button), if one is configured."""
        if not topic:
            return None
        deadman = self.loop.deadman   # best effort: matches devices' sensor-data publishers
        if button < 0:
            return self.create_subscription(
                Bool, topic, lambda msg: deadman.press(self._now(), msg.data),
                qos_profile_sensor_data)
        return self.create_subscription(
            Joy, topic, lambda msg: deadman.press(
                self._now(), len(msg.buttons) > button and msg.buttons[button] == 1),
            qos_profile_sensor_data)

    def on_joint_state(self, data, now):
        """Hand a joint state's position, velocity and effort (by joint name) to the loop."""
        self.states_received += 1
        msg = joint_state_image(data, self._codec)   # raw subscription: the serialized state
        try:
            names = msg.name
            if len(msg.position) != len(names or JOINT_NAMES) or \
                    len(msg.velocity) != len(msg.position):
                raise IndexError('joint state arrays of the wrong length')
            if names != self._names:
                self._index = [names.index(name) for name in JOINT_NAMES] if names else [0, 1]
                self._names = names
            index = self._index
            x1 = [msg.position[i] for i in index]
            x2 = [msg.velocity[i] for i in index]
            effort = [msg.effort[i] for i in index] if len(msg.effort) == len(msg.position) \
                else None
        except (ValueError, IndexError):
            x1 = x2 = [math.nan]
            effort = None
        stamp = msg.sec + 1e-9 * msg.nanosec - self.epoch
        if not self.loop.on_feedback(now, stamp, x1, x2, effort) and \
                self._log_rejected.due():
            self.get_logger().warn('rejected joint state (names or values)')

    def on_control(self):
        """One control period: watchdog, reference, controller, trigger, publish on events."""
        try:
            self._control()
        except Exception:
            if self.context.ok():
                raise
            # Ctrl-C shut the context down while this period was publishing: nothing to do.

    def _control(self):
        now = self._now()
        deadlines = self.deadlines
        if self.loop.observe(now):   # the clock jumped: the timer's grid starts again
            deadlines.restart(now)
        if deadlines.due is None:   # first tick: it serves the grid point at or before now
            dt = self.loop.dt
            deadlines.due = self._timer_start + dt * math.floor(
                (now - self._timer_start) / dt + 1e-6)
        deadlines.tick(now)
        for msg, _ in take_all(self.pose_sub, raw=False):   # the command poses that came
            self.on_pose(msg, now)
        closed = self.closed_loop
        if closed is None:
            for data, _ in take_all(self.state_sub):   # read: the newest joint state
                self.on_joint_state(data, now)
            self._period(now)
        else:
            if self.last_wall_tick is not None:
                self.tick_periods.append(now - self.last_wall_tick)
            self.last_wall_tick = now
            closed.clock_offset = self.epoch   # the hardware runs on the node clock (s)
            closed.run_until(now)
        self._after_period(now)

    def _after_period(self, now):
        """Run the once-a-second work (module doc): the summary, or /diagnostics, when due."""
        due = self._next_summary
        if due is None or now < due - SUMMARY_PERIOD:   # first period, or the clock went back
            self._next_summary = now + SUMMARY_PERIOD
            self._next_diagnostics = math.inf
        elif now >= due:
            self._next_summary = due + SUMMARY_PERIOD if now < due + SUMMARY_PERIOD else \
                now + SUMMARY_PERIOD
            self._next_diagnostics = now + DIAGNOSTICS_PHASE
            self._publish_summary()
        elif now >= self._next_diagnostics:
            self._next_diagnostics = math.inf
            self.diagnostics.update()

    def _publish_summary(self):
        summary = self.summary()
        self.last_summary = summary
        self.summary_pub.publish(String(data=json.dumps(_strict_json(summary))))

    def _lockstep_update(self, now, reading):
        """Run one period of the composed layout: feedback in, the command to write out."""
        self.loop.on_feedback(now, reading.t - self.epoch, reading.q, reading.dq, reading.effort)
        tick = self._period(now)
        if tick.send_zero:
            return self._zero
        return tick.u if tick.publish else tick.keepalive

    def _period(self, now):
        tick = self.loop.control(now)
        if tick.send_zero:
            self._publish_effort(self._zero)
            if self._log_stale.due():
                self.get_logger().warn('joint_states stale: published zero effort, holding')
        if tick.started is not None:
            self.get_logger().info(
                f'tracking started: PPTS t0 = now, |z1(0)| = {tick.started:.4f} rad')
            bound = self.config.controller.initial_error_bound
            if tick.started > bound:
                self.get_logger().warn(
                    f'|z1(0)| = {tick.started:.4f} rad exceeds initial_error_bound = '
                    f'{bound} rad: T was checked for a smaller error')
        if tick.keepalive is not None:
            msg = self._keepalive
            msg.data = tick.keepalive.tolist()
            self.effort_pub.publish(msg)
        if tick.step is None:
            return tick
        if tick.publish:
            self._publish_effort(tick.u.tolist())
            self._publish_event(tick.t, tick.fired)
        if self.loop.stats.control_periods % self.state_decimation == 0:
            self._publish_state(tick)
        return tick

    def _publish_effort(self, u):
        msg = self._effort
        msg.data = u
        self.effort_pub.publish(msg)

    def _publish_event(self, t, fired):
        inter = self.loop.inter_event(t, fired)
        msg = self._event
        msg.data = [t, float(fired[0]), float(fired[1]), *inter]
        self.event_pub.publish(msg)

    def _publish_state(self, tick):
        ref, step, u, fired = tick.ref, tick.step, tick.u, tick.fired
        data = [tick.t, *ref.x1d, *self.loop.x1, *step.e1, *step.e2, *step.z1, float(step.kc),
                *step.lower, *step.upper, *step.tau, *u, float(fired[0]), float(fired[1])]
        msg = self._controller_state
        msg.data = [float(v) for v in data]
        self.state_pub.publish(msg)
        desired = self._desired
        desired.position = ref.x1d.tolist()
        desired.velocity = ref.dx1d.tolist()
        desired.effort = ref.ddx1d.tolist()
        desired.header.stamp = self._clock.now().to_msg()
        self.desired_pub.publish(desired)

    def summary(self):
        """Figures of the run so far (SI units) as a dict."""
        summary = self.loop.summary()
        closed = self.closed_loop
        summary['layout'] = 'composed (lockstep plant)' if closed is not None else 'separate'
        summary['lockstep_late_periods'] = 0 if closed is None else closed.late_periods
        summary['lockstep_dropped_periods'] = 0 if closed is None else closed.dropped_periods
        summary['deadline_misses'] = self.deadlines.misses
        # Periods started > 10 ms after the one before, and the longest such gap (s).
        summary['control_stalls'] = self.deadlines.stalls
        summary['control_gap_max'] = self.deadlines.gap_max
        summary.update(self.timer.counts())   # clock_timer.py
        # More than one publisher on an input (a second master or simulator): reported.
        summary['command_publishers'] = self.count_publishers(self.pose_sub.topic_name)
        summary['feedback_publishers'] = 1 if self.state_sub is None else \
            self.count_publishers(self.state_sub.topic_name)
        if closed is not None:  # the loop's own periods are on the grid: the timer's here
            summary['timer_period_p50'], summary['timer_period_p99'] = self.tick_periods.p50_p99()
        return summary

    def on_diagnostics(self, status):
        """Fill the controller status from the last summary (one now if there is none)."""
        summary = self.last_summary if self.last_summary is not None else self.summary()
        state = self.loop.watchdog.state
        crowded = [f'{summary[k]} publishers on {topic}' for k, topic in (
            ('command_publishers', 'delayed/command_pose'),
            ('feedback_publishers', 'joint_states')) if summary[k] > 1]
        if not self.loop.deadman.enabled(self._now()):
            crowded.append('not enabled (deadman)')
        bad = summary['constraint_violations'] > 0 or bool(crowded) or state in (
            WatchdogState.STALE_COMMAND, WatchdogState.STALE_FEEDBACK)
        status.summary(WARN if bad else OK, ', '.join([state.name, *crowded]))
        for key, value in summary.items():
            status.add(key, value)


def main(args=None):
    """Run the remote node (``ros2 run ppts_teleop remote``)."""
    exit_with(run_node(Remote, args=args, numerics=True))


if __name__ == '__main__':
    main()
