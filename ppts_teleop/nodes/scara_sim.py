"""
Simulated 2-DoF SCARA: pinocchio forward dynamics (RK4) under a zero-order-held effort command.

Subscribes ``effort_controller/commands`` (std_msgs/Float64MultiArray, one torque per joint in
N m; wrong length or non-finite commands are rejected and counted, the previous command is
kept). Publishes ``joint_states`` (sensor_msgs/JointState: position rad, velocity rad/s, effort =
the applied actuator torque N m) at ``publish_rate`` and ``/diagnostics`` at 1 Hz.

A command is applied from the time it arrives (zero-order hold); a late tick that integrates a
backlog switches to it at the plant step of its arrival, not retroactively.
Simulated time follows the node clock (``use_sim_time`` works): at every timer tick the plant is
integrated with fixed steps ``integration_step`` up to the clock's now, and the state is stamped
with the simulated time it belongs to. A late tick catches up at most ``max_catch_up`` seconds;
older backlog is dropped and counted (the simulation then runs slower than the clock).
"""
import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.core.sim_hardware import SimHardware
from ppts_teleop.nodes.params import declare_params, finite_list, Param
from ppts_teleop.nodes.runtime import exit_with, run_node

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

JOINT_NAMES = ('scara_joint1', 'scara_joint2')


def _limits(value):
    if len(value) != 2:
        return f'effort_limit needs 2 values, got {len(value)}'
    if any(not (math.isfinite(float(v)) and v > 0.0) for v in value):
        return f'effort_limit values must be finite and > 0, got {list(value)}'
    return None


PARAMS = [
    Param('urdf', 'scara_2dof.urdf', 'robot model in ppts_teleop/urdf/', read_only=True),
    Param('publish_rate', 1000.0, 'joint_states rate and integration tick (Hz)', lo=10.0,
          hi=5000.0),
    Param('integration_step', 1e-4, 'fixed RK4 step of the plant (s)', lo=1e-6, hi=1e-3),
    Param('max_catch_up', 0.02, 'largest backlog one late tick integrates (s)', lo=1e-3, hi=1.0),
    Param('initial_position', [-0.75, 1.81], 'initial joint angles (rad)',
          check=finite_list(2, 'initial_position')),
    Param('initial_velocity', [0.0, 0.0], 'initial joint velocities (rad/s)',
          check=finite_list(2, 'initial_velocity')),
    Param('effort_limit', [40.0, 20.0], 'actuator torque limits (N m), the URDF values',
          check=_limits),
    Param('disturbance_amplitude', [0.0, 0.0],
          'amplitude of the sinusoidal disturbance torque f(t) per joint (N m)',
          check=finite_list(2, 'disturbance_amplitude')),
    Param('disturbance_frequency', [8.0, 10.0], 'angular frequency of f(t) per joint (rad/s)',
          check=finite_list(2, 'disturbance_frequency')),
    Param('disturbance_noise_std', 0.0,
          'standard deviation of a Gaussian disturbance torque held 1 ms (N m)', lo=0.0,
          hi=100.0),
    Param('disturbance_seed', 0, 'seed of the disturbance noise', lo=0, hi=2**31 - 1),
    Param('observation_decimation', 1, 'driven in-process (remote_composed), joint_states is '
          'for tools only: publish every N-th state; run separately it is the control path, '
          'never decimated', lo=1, hi=100000, read_only=True),
]


def _cross_check(values):
    steps = (1.0 / values['publish_rate']) / values['integration_step']
    if steps < 1.0 - 1e-9:
        return (f'integration_step {values["integration_step"]} s is longer than the publish '
                f'period {1.0 / values["publish_rate"]} s')
    return None


class ScaraSim(Node):
    """
    ROS face of a :class:`SimHardware`: effort commands in, joint_states out (module doc).

    driven: the hardware is advanced by a composed remote's closed loop (remote_composed),
    which has :meth:`publish_state` publish the state of its last period after each of its
    runs; this node then neither subscribes to commands nor integrates.
    """

    def __init__(self, driven=False):
        super().__init__('scara_sim')
        p = declare_params(self, PARAMS, cross_check=_cross_check)
        self.model = RobotModel.from_urdf(urdf_path(p['urdf']))
        if self.model.nq != len(JOINT_NAMES):
            raise ConfigError(f'{p["urdf"]} has {self.model.nq} joints, expected 2')
        self.hardware = SimHardware.from_params(self.model, p)
        self.plant = self.hardware.plant
        self.effort_limit = np.asarray(p['effort_limit'], dtype=float)
        self.dt = float(p['integration_step'])
        self.states_published = 0
        self._clock = self.get_clock()
        self._state = JointState(name=list(JOINT_NAMES))  # reused: publish() serializes
        self.state_pub = self.create_publisher(JointState, 'joint_states', 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.driven = driven
        self.decimation = p['observation_decimation'] if driven else 1
        self.ticks = 0
        if driven:
            self.command_sub = None
            self.timer = None
        else:
            self.command_sub = self.create_subscription(
                Float64MultiArray, 'effort_controller/commands', self.on_command, 10)
            self.timer = self.create_timer(1.0 / p['publish_rate'], self.on_tick)
        self.diag_timer = self.create_timer(1.0, self.on_diagnostics)
        self.get_logger().info(
            f'scara_sim: {self.model.name}, {p["publish_rate"]:.0f} Hz, RK4 step {self.dt:g} s, '
            f'effort limit {self.effort_limit.tolist()} N m, '
            f'q0 {list(p["initial_position"])} rad')

    def _now(self):
        return self._clock.now().nanoseconds * 1e-9

    def on_command(self, msg):
        """Hold a finite torque command of the right length from its arrival on, else count it."""
        if not self.hardware.write(msg.data, at=self._now()):
            self.get_logger().warn(
                f'rejected effort command {list(msg.data)} (need {self.model.nq} finite '
                f'values); {self.hardware.stats["commands_rejected"]} so far',
                throttle_duration_sec=1.0)

    def on_tick(self):
        """Integrate the plant up to the clock's now and publish the state."""
        try:
            now = self._now()
            if now <= 0.0:
                return  # use_sim_time without /clock yet
            self.hardware.advance(now)
            self.publish_state()
        except Exception:
            if self.context.ok():
                raise
            # Ctrl-C shut the context down while this tick was publishing: nothing to do.

    def publish_state(self, reading=None):
        """Publish ``reading`` (default: the hardware's now), stamped with the time of it."""
        if reading is None:
            reading = self.hardware.read()
        if reading.t != reading.t:
            return  # the clock has not run yet (NaN time)
        self.ticks += 1
        if self.ticks % self.decimation:
            return  # observation only (driven in-process): decimated
        msg = self._state
        stamp = msg.header.stamp
        stamp.sec, stamp.nanosec = divmod(int(round(reading.t * 1e9)), 1_000_000_000)
        msg.position = reading.q.tolist()
        msg.velocity = reading.dq.tolist()
        msg.effort = reading.effort.tolist()
        self.state_pub.publish(msg)
        self.states_published += 1

    def on_diagnostics(self):
        """Publish counters on /diagnostics."""
        status = DiagnosticStatus(name=f'{self.get_name()}: simulation', hardware_id='scara_sim')
        values = dict(self.hardware.stats)
        bad = values['commands_rejected'] > 0 or values['late_ticks'] > 0
        status.level = DiagnosticStatus.WARN if bad else DiagnosticStatus.OK
        status.message = 'rejected commands or late ticks' if bad else 'ok'
        values['states_published'] = self.states_published
        values['sim_time'] = self.plant.t
        values['q'] = self.plant.q.tolist()
        values['v'] = self.plant.v.tolist()
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        out = DiagnosticArray(status=[status])
        out.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(out)


def main(args=None):
    """Run the scara_sim node (``ros2 run ppts_teleop scara_sim``)."""
    exit_with(run_node(ScaraSim, args=args, numerics=True))


if __name__ == '__main__':
    main()
