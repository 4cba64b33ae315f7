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
import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped

from ppts_teleop.core.operator import OperatorConfig, OperatorHand, PLANES
from ppts_teleop.nodes.params import declare_params, finite_list, Param, positive
from ppts_teleop.nodes.runtime import exit_with, run_node

from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Joy

BUTTONS_EVERY = 4  # samples per buttons message


def _windows(value):
    if len(value) % 2:
        return f'dropouts needs pairs t_a, t_b, got {len(value)} values'
    pairs = list(zip(value[0::2], value[1::2]))
    for a, b in pairs:
        if not (math.isfinite(a) and math.isfinite(b)) or b < a:
            return f'dropout window ({a}, {b}) must be finite with t_a <= t_b'
    return None


def _buttons(value):
    if len(value) != 2 or any(v not in (0, 1) for v in value):
        return f'buttons must be [enable, clutch], each 0 or 1, got {list(value)}'
    return None


def _band(value):
    if len(value) != 2 or not 0.0 < value[0] <= value[1]:
        return f'tremor_band must be [low, high] Hz with 0 < low <= high, got {list(value)}'
    return None


PARAMS = [
    Param('side', 'left', 'which hand and device', choices=('left', 'right'), read_only=True),
    Param('rate', 200.0, 'sample and publish rate (Hz)', lo=0.0, hi=2000.0,
          check=positive('rate'), read_only=True),
    Param('seed', 0, 'seeds tremor, drift and sensor noise', lo=0, hi=2**31 - 1,
          read_only=True),
    Param('radius', 0.09, 'circle radius (m)', lo=0.0, hi=0.5, check=positive('radius'),
          read_only=True),
    Param('period', 4.0, 'time of one revolution (s)', lo=0.0, hi=600.0,
          check=positive('period'), read_only=True),
    Param('centre', [0.0, 0.0, 0.0], 'circle centre in the device frame (m)',
          check=finite_list(3, 'centre'), read_only=True),
    Param('start_phase', 0.0, 'start angle on the circle (rad)', lo=-10.0, hi=10.0,
          read_only=True),
    Param('plane', 'xy', 'device axes of the circle', choices=tuple(PLANES), read_only=True),
    Param('direction', 1, 'drawing direction: 1 counter-clockwise, -1 clockwise',
          choices=(1, -1), read_only=True),
    Param('ramp_time', 1.0, 'smooth start: radius and speed ramp (s)', lo=0.0, hi=60.0,
          read_only=True),
    Param('speed_variation', 0.1, 'relative drawing-speed modulation', lo=0.0, hi=0.9,
          read_only=True),
    Param('speed_variation_freq', 0.3, 'frequency of that modulation (Hz)', lo=0.0, hi=10.0,
          check=positive('speed_variation_freq'), read_only=True),
    Param('speed_phase', 0.0, 'phase of that modulation (rad)', lo=-10.0, hi=10.0,
          read_only=True),
    Param('tremor_amplitude', 0.0003, 'tremor RMS per axis (m)', lo=0.0, hi=0.01,
          read_only=True),
    Param('tremor_band', [8.0, 12.0], 'tremor frequency band (Hz)', check=_band,
          read_only=True),
    Param('drift_amplitude', 0.001, 'slow drift amplitude per axis (m)', lo=0.0, hi=0.05,
          read_only=True),
    Param('drift_freq', 0.05, 'drift frequency (Hz)', lo=0.0, hi=5.0,
          check=positive('drift_freq'), read_only=True),
    Param('offset', [0.0, 0.0, 0.0], 'constant offset of this hand (m)',
          check=finite_list(3, 'offset'), read_only=True),
    Param('noise_std', 0.0005, 'sensor noise std per axis (m)', lo=0.0, hi=0.01,
          read_only=True),
    Param('dropouts', [0.0, 0.0], 'silent windows [t_a, t_b, ...] since the start (s)',
          check=_windows, read_only=True),
    Param('buttons', [1, 0], 'button states published: [enable (deadman), clutch], 1 = pressed',
          check=_buttons, read_only=True),
]

_OPERATOR_KEYS = ('seed', 'radius', 'period', 'centre', 'start_phase', 'plane', 'direction',
                  'ramp_time', 'speed_variation', 'speed_variation_freq', 'speed_phase',
                  'tremor_amplitude',
                  'tremor_band', 'drift_amplitude', 'drift_freq', 'offset', 'noise_std')


def operator_config(values):
    """Build the OperatorConfig from the node's parameter values (dict)."""
    kwargs = {key: values[key] for key in _OPERATOR_KEYS}
    for key in ('centre', 'offset', 'tremor_band'):
        kwargs[key] = tuple(float(v) for v in kwargs[key])
    windows = list(values['dropouts'])
    kwargs['dropouts'] = tuple((a, b) for a, b in zip(windows[0::2], windows[1::2]) if b > a)
    return OperatorConfig(**kwargs)


class HapticDevice(Node):
    """Timer-driven publisher of one simulated hand's handle pose."""

    def __init__(self):
        super().__init__('haptic_device')
        values = declare_params(self, PARAMS)
        self.side = values['side']
        self.hand = OperatorHand(operator_config(values))         # ConfigError: exit 2
        self.frame_id = f'haptic_{self.side}'
        self.pub = self.create_publisher(PoseStamped, f'haptic/{self.side}/pose',
                                         qos_profile_sensor_data)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.buttons_pub = self.create_publisher(Joy, f'haptic/{self.side}/buttons',
                                                 qos_profile_sensor_data)
        self.buttons = Joy(buttons=[int(v) for v in values['buttons']])
        self.buttons.header.frame_id = self.frame_id
        self.t0 = None
        self.published = 0
        self.silent_ticks = 0
        self.msg = PoseStamped()
        self.msg.header.frame_id = self.frame_id
        self.msg.pose.orientation.w = 1.0
        self.timer = self.create_timer(1.0 / values['rate'], self.on_tick)
        self.diag_timer = self.create_timer(1.0, self.on_diagnostics)
        self.get_logger().info(
            f'{self.side} hand: {values["rate"]:g} Hz on haptic/{self.side}/pose, circle radius '
            f'{values["radius"]} m, period {values["period"]} s, seed {values["seed"]}')

    def on_tick(self):
        """Sample the hand at the clock's now and publish it, stamped with that time."""
        now = self.get_clock().now()
        if now.nanoseconds == 0:
            return                                        # simulated clock not started yet
        if self.t0 is None:
            self.t0 = now
        t = (now - self.t0).nanoseconds * 1e-9
        if self.hand.silent(t):
            self.silent_ticks += 1
            return
        x, y, z = self.hand.sample(t)
        msg = self.msg
        msg.header.stamp = now.to_msg()
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x), float(y), \
            float(z)
        self.pub.publish(msg)
        if self.published % BUTTONS_EVERY == 0:
            self.buttons.header.stamp = msg.header.stamp
            self.buttons_pub.publish(self.buttons)
        self.published += 1

    def on_diagnostics(self):
        """Publish the sample count and the dropout state."""
        now = self.get_clock().now()
        t = (now - self.t0).nanoseconds * 1e-9 if self.t0 is not None else 0.0
        silent = self.t0 is not None and self.hand.silent(t)
        status = DiagnosticStatus(
            name=f'{self.get_name()}: haptic device {self.side}', hardware_id=self.frame_id,
            level=DiagnosticStatus.WARN if silent else DiagnosticStatus.OK,
            message='scripted dropout' if silent else 'streaming')
        status.values = [KeyValue(key='published', value=str(self.published)),
                         KeyValue(key='silent_ticks', value=str(self.silent_ticks)),
                         KeyValue(key='t_since_start_s', value=f'{t:.3f}')]
        array = DiagnosticArray(status=[status])
        array.header.stamp = now.to_msg()
        self.diag_pub.publish(array)


def main(args=None):
    """Run the haptic device node (``ros2 run ppts_teleop haptic_device``)."""
    exit_with(run_node(HapticDevice, args))


__all__ = ['HapticDevice', 'PARAMS', 'main', 'operator_config']
