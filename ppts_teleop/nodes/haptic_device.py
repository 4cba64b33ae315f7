"""
One Omega.7 haptic device held by a simulated operator hand (paper Section IV.B).

Publishes ``haptic/<side>/pose`` (geometry_msgs/PoseStamped, sensor-data QoS, positions in metres
in the device frame ``haptic_<side>``, identity orientation) at ``rate`` Hz. Each sample is the
operator model of :mod:`ppts_teleop.core.operator` evaluated at the node-clock time of the timer
tick, and ``header.stamp`` is that time, so the stamp is the true sample time even when the timer
runs late. The drawing starts (t = 0 of the operator) at the first tick with a valid clock, so
``use_sim_time`` works. During a scripted dropout window the device publishes nothing.

Why 200 Hz by default: the real Omega.7 driver streams at up to 4 kHz, but the master fuses and
commands at 100 Hz; 200 Hz gives every master period two fresh samples per hand and samples the
8-12 Hz tremor well above Nyquist, at about 10 % of one core per device process (measured by
bench_relay), where 1 kHz would cost about half a core each on a 2-core machine.

Buttons: ``haptic/<side>/buttons`` (sensor_msgs/Joy, sensor-data QoS) carries the device's
button states ``[enable, clutch]`` (1 pressed, 0 not; the ``buttons`` parameter) with every
``BUTTONS_EVERY``-th sample's stamp (50 Hz at 200 Hz), for a remote whose ``enable_topic`` is it
(``enable_button`` 0) and a master's clutch. The shipped bags have no buttons: the remote needs
the enable input only when an ``enable_topic`` is configured.

``/diagnostics`` at 1 Hz: samples published, dropout state.
"""
from geometry_msgs.msg import PoseStamped

from ppts_teleop.core.operator import OperatorHand
from ppts_teleop.core.params.haptic_device import operator_config, SCHEMA
from ppts_teleop.nodes.clock_timer import ClockTimer
from ppts_teleop.nodes.diagnostics import FrequencyStatus, OK, Updater, WARN
from ppts_teleop.nodes.params import declare_params
from ppts_teleop.nodes.runtime import exit_with, run_node

from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Joy

BUTTONS_EVERY = 4  # samples per buttons message


class HapticDevice(Node):
    """Timer-driven publisher of one simulated hand's handle pose."""

    def __init__(self):
        super().__init__('haptic_device')
        config = declare_params(self, SCHEMA)
        self.side = config.side
        self.hand = OperatorHand(operator_config(config))         # ConfigError: exit 2
        self.frame_id = f'haptic_{self.side}'
        self.pub = self.create_publisher(PoseStamped, f'haptic/{self.side}/pose',
                                         qos_profile_sensor_data)
        self.buttons_pub = self.create_publisher(Joy, f'haptic/{self.side}/buttons',
                                                 qos_profile_sensor_data)
        self.buttons = Joy(buttons=[int(v) for v in config.buttons])
        self.buttons.header.frame_id = self.frame_id
        self.t0 = None              # node-clock time (ns) of the first sample
        self._clock = self.get_clock()
        self.published = 0
        self.silent_ticks = 0
        self.msg = PoseStamped()
        self.msg.header.frame_id = self.frame_id
        self.msg.pose.orientation.w = 1.0
        self.timer = ClockTimer(self, 1.0 / config.rate, self.on_tick)
        self.diagnostics = Updater(self, 1.0, hardware_id=self.frame_id)
        self.diagnostics.add(f'haptic device {self.side}', self.on_diagnostics)
        self.diagnostics.add_frequency(FrequencyStatus(   # its own output: the timer keeps up
            f'haptic/{self.side}/pose rate', config.rate, config.rate,
            count=lambda: self.published + self.silent_ticks))
        self.get_logger().info(
            f'{self.side} hand: {config.rate:g} Hz on haptic/{self.side}/pose, circle radius '
            f'{config.radius} m, period {config.period} s, seed {config.seed}')

    def on_tick(self):
        """Sample the hand at the clock's now and publish it, stamped with that time."""
        ns = self._clock.now().nanoseconds
        if ns == 0:
            return                                        # simulated clock not started yet
        if self.t0 is None:
            self.t0 = ns
        t = (ns - self.t0) * 1e-9
        if self.hand.silent(t):
            self.silent_ticks += 1
            return
        msg = self.msg
        stamp = msg.header.stamp
        stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)     # as Time.to_msg()
        position = msg.pose.position
        position.x, position.y, position.z = self.hand.sample(t).tolist()
        self.pub.publish(msg)
        if self.published % BUTTONS_EVERY == 0:
            self.buttons.header.stamp = stamp
            self.buttons_pub.publish(self.buttons)
        self.published += 1

    def on_diagnostics(self, status):
        """Report the sample count and the dropout state."""
        now = self._clock.now().nanoseconds
        t = (now - self.t0) * 1e-9 if self.t0 is not None else 0.0
        silent = self.t0 is not None and self.hand.silent(t)
        status.summary(WARN if silent else OK, 'scripted dropout' if silent else 'streaming')
        status.add('published', self.published)
        status.add('silent_ticks', self.silent_ticks)
        for key, value in self.timer.counts().items():     # clock_timer.py
            status.add(key, value)
        status.add('t_since_start_s', f'{t:.3f}')


def main(args=None):
    """Run the haptic device node (``ros2 run ppts_teleop haptic_device``)."""
    exit_with(run_node(HapticDevice, args))


__all__ = ['HapticDevice', 'SCHEMA', 'main', 'operator_config']
