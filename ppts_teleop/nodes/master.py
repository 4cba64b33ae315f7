"""
Master side: fuse both hands with the Kalman filter and command the remote at 100 Hz.

Subscribes ``haptic/left/pose`` and ``haptic/right/pose`` (PoseStamped, sensor-data QoS with
:data:`INPUT_DEPTH`, read from the serialized bytes) and fuses them with
:class:`ppts_teleop.core.kalman_fusion.HandFusion`, each sample at its header stamp: the samples
received since the last tick are taken and fused at the tick, in the order received, before the
command (no callback per message).
At ``rate`` Hz it publishes ``master/command_pose`` (PoseStamped, frame ``master``) and
``master/command_twist`` (TwistStamped, frame ``master``): the fused state at t_ref =
min(now, t_last + prediction_horizon), t_last being the stamp of the newest fused sample, with
``header.stamp`` = t_ref (so downstream can measure device-to-actuator latency).

Device frame to master frame: p_master = scale * p_device + master_offset (m), v_master =
scale * v_device (m/s); the orientation is the identity (the experiment draws positions only).

A hand silent for more than ``hand_timeout`` is dropped (logged once, counted in
``hand_dropouts``) and the other carries on; with both silent the master stops commanding and
says so (log and ``/diagnostics`` ERROR). A hand not heard since the start (or since a clock
jump reset the fusion) is waiting, not dropped (``waiting_hands``, WARN while no hand is heard).
NaN/Inf, out-of-order and too-late samples are dropped and counted. ``/diagnostics`` at 1 Hz.
"""
import functools

from geometry_msgs.msg import PoseStamped, TwistStamped

from ppts_teleop.core.cdr_fields import joy_buttons, pose_stamped
from ppts_teleop.core.clutch import Clutch
from ppts_teleop.core.kalman_fusion import SIDES
from ppts_teleop.core.master_loop import MasterLoop
from ppts_teleop.core.params.master import SCHEMA
from ppts_teleop.nodes.clock_timer import ClockTimer
from ppts_teleop.nodes.diagnostics import ERROR, FrequencyStatus, OK, Updater, WARN
from ppts_teleop.nodes.log_throttle import LogThrottle
from ppts_teleop.nodes.params import declare_params
from ppts_teleop.nodes.runtime import exit_with, run_node
from ppts_teleop.nodes.taken import never_called, served, take_all, Taken

from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Joy

INPUT_DEPTH = 50
"""Hand samples (and button messages) a reader holds between two ticks: 0.25 s at 200 Hz."""


class Master(Node):
    """Two-hand Kalman fusion and the 100 Hz command stream: ROS wiring of :class:`MasterLoop`."""

    def __init__(self):
        super().__init__('master')
        # A stalled reception hands over its backlog at once: one line per 5 s and hand.
        self._log_dropped = {side: LogThrottle(5.0) for side in ('left', 'right')}
        config = declare_params(self, SCHEMA)
        self.loop = MasterLoop(config)
        self.fusion = self.loop.fusion
        self.frame_id = config.frame_id
        self.pose_pub = self.create_publisher(PoseStamped, 'master/command_pose', 10)
        self.twist_pub = self.create_publisher(TwistStamped, 'master/command_twist', 10)
        # The hands' samples and buttons are taken at each tick, in the order they were received
        # (nodes/taken.py): the same fusion calls before each command as when each message had
        # its own callback, without a wake-up per message. Raw: the stamp and position are read
        # from the bytes (core/cdr_fields.py). The sensor-data QoS, deeper (depth is not matched).
        self._taken = Taken()
        sensor = qos_profile_sensor_data
        qos = QoSProfile(history=sensor.history, depth=INPUT_DEPTH,
                         reliability=sensor.reliability, durability=sensor.durability)
        self.subs = [self.create_subscription(PoseStamped, f'haptic/{side}/pose', never_called,
                                              qos, raw=True, callback_group=self._taken)
                     for side in SIDES]
        self.clutch = Clutch()                 # core/clutch.py: re-index without a jump
        self.clutch_button = config.clutch_button
        self.clutched = dict.fromkeys(SIDES, False)
        self.button_subs = [] if self.clutch_button < 0 else [
            self.create_subscription(Joy, f'haptic/{side}/buttons', never_called, qos,
                                     raw=True, callback_group=self._taken) for side in SIDES]
        self._inputs = [(sub, side, self.on_sample) for sub, side in zip(self.subs, SIDES)]
        self._inputs += [(sub, side, self.on_buttons)
                         for sub, side in zip(self.button_subs, SIDES)]
        self.active = ()
        self.commanding = False
        self._fused = set()     # hands active at a tick since the start or the last reset
        # Published messages are serialized at publish(): one object of each is reused.
        self._pose = PoseStamped()
        self._pose.header.frame_id = self.frame_id
        self._pose.pose.orientation.w = 1.0
        self._twist = TwistStamped()
        self._twist.header.frame_id = self.frame_id
        self._clock = self.get_clock()
        self.timer = ClockTimer(self, 1.0 / config.rate, self.on_tick)
        self.diagnostics = Updater(self, 1.0, hardware_id='master')
        self.diagnostics.add('hand fusion', self.on_diagnostics)
        counters = self.fusion.counters
        for side in SIDES:       # accepted samples per hand, counted by the fusion
            self.diagnostics.add_frequency(FrequencyStatus(
                f'haptic/{side}/pose rate', *config.hand_rate,
                count=functools.partial(lambda s: counters[s]['accepted'], side)))
        self.get_logger().info(
            f'fusing haptic/left/pose and haptic/right/pose, commanding at {config.rate:g} Hz '
            f'(hand timeout {config.hand_timeout} s)')

    @property
    def commands(self):
        """Commands published so far."""
        return self.loop.commands

    @property
    def hand_dropouts(self):
        """Hand-timeout events: a heard hand silent > hand_timeout (core/master_loop.py)."""
        return self.loop.dropouts

    def on_sample(self, side, data):
        """Fuse one serialized hand sample at its header stamp; bad samples are counted."""
        fields = pose_stamped(data)
        if fields is None:                          # not plain CDR: build the message
            msg = deserialize_message(data, PoseStamped)
            p, stamp = msg.pose.position, msg.header.stamp
            fields = ((stamp.sec * 1_000_000_000 + stamp.nanosec) * 1e-9, (p.x, p.y, p.z))
        t, position = fields                        # stamp as rclpy Time, in s
        if not self.loop.on_sample(side, t, position) and self._log_dropped[side].due():
            self.get_logger().warning(
                f'{side} sample dropped (non-finite, out of order or too late): '
                f'{self.fusion.counters[side]}')

    @property
    def subscriptions(self):
        """Subscriptions an executor serves: not the hands' (taken at each tick)."""
        return served(super().subscriptions, getattr(self, '_taken', None))

    def take_inputs(self):
        """Handle every pending hand sample and button message, in the order received."""
        batch = [(info['received_timestamp'], k, data)
                 for k, (sub, _, _) in enumerate(self._inputs) for data, info in take_all(sub)]
        batch.sort(key=lambda item: item[:2])
        inputs = self._inputs
        for _, k, data in batch:
            _, side, handle = inputs[k]
            handle(side, data)

    def on_buttons(self, side, data):
        """Press or release the clutch: held while either hand holds its clutch button."""
        buttons = joy_buttons(data)                 # from the serialized Joy
        if buttons is None:
            buttons = deserialize_message(data, Joy).buttons
        b = self.clutch_button
        self.clutched[side] = len(buttons) > b and buttons[b] == 1
        self.clutch.press(any(self.clutched.values()))

    def on_tick(self):
        """Publish the fused command, or stop commanding when both hands are silent."""
        self.take_inputs()
        resets = self.loop.clock_resets
        command = self.loop.tick(self._clock.now().nanoseconds * 1e-9)
        if self.loop.clock_resets != resets:
            self.active, self.commanding = (), False  # a reset, not a silence: waiting again
            self._fused.clear()
            self.get_logger().info('clock jump: fusion reset, waiting for the hands')
        if self.loop.active != self.active:
            self._report_hands(self.loop.active)
        if command is None:
            return
        t_ref, pos, vel = command
        pos = self.clutch.apply(pos)
        if pos is None:
            return                                  # clutched: the robot holds
        pose, twist = self._pose, self._twist
        ns = int(round(t_ref * 1e9))
        stamp = pose.header.stamp
        stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)
        position = pose.pose.position
        position.x, position.y, position.z = float(pos[0]), float(pos[1]), float(pos[2])
        twist.header.stamp = stamp
        linear = twist.twist.linear
        linear.x, linear.y, linear.z = float(vel[0]), float(vel[1]), float(vel[2])
        self.pose_pub.publish(pose)
        self.twist_pub.publish(twist)

    def _report_hands(self, active):
        """Log hand drops, returns, and the stop/restart of the commands, once each."""
        log = self.get_logger()
        for side in SIDES:
            if side in self.active and side not in active:
                others = list(active)
                log.warning(f'{side} hand silent for > {self.fusion.config.hand_timeout} s: '
                            f'dropped' + (f', carrying on with {others[0]}' if others else ''))
            elif side not in self.active and side in active and self.commanding:
                log.info(f'{side} hand ' + ('back' if side in self._fused else 'first heard'))
        if active and not self.commanding:
            log.info(f'commanding with {" and ".join(active)} hand(s)')
        elif not active and self.commanding:
            log.error('both hands silent: not commanding')
        self.commanding = bool(active)
        self.active = active
        self._fused.update(active)

    def on_diagnostics(self, status):
        """Report counts per hand, active hands and the command count."""
        waiting = self.loop.waiting
        if not self.active and len(waiting) == len(SIDES):
            status.summary(WARN, 'waiting for both hands: none heard yet')
        elif not self.active:
            status.summary(ERROR, 'both hands silent: not commanding')
        elif len(self.active) == 1:
            status.summary(WARN, f'one hand only: {self.active[0]}' + (
                f', waiting for {waiting[0]}' if waiting else ''))
        else:
            status.summary(OK, 'both hands fused')
        stats = self.fusion.stats()
        stats['active_hands'] = ','.join(self.active) or 'none'
        stats['waiting_hands'] = ','.join(waiting) or 'none'
        stats['commands'] = self.commands
        stats['clock_resets'] = self.loop.clock_resets
        stats.update(self.loop.clock.counts())
        stats['hand_dropouts'] = self.hand_dropouts
        stats.update(self.timer.counts())           # clock_timer.py
        stats['clutch'] = 'held' if self.clutch.pressed else 'released'
        stats['clutch_engagements'] = self.clutch.engagements
        for key, value in stats.items():
            status.add(key, value)


def main(args=None):
    """Run the master node (``ros2 run ppts_teleop master``)."""
    exit_with(run_node(Master, args))


__all__ = ['INPUT_DEPTH', 'Master', 'SCHEMA', 'main']
