"""Simulated 2-DoF SCARA: pinocchio forward dynamics (RK4) under a zero-order-held effort command.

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
from collections import deque
import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.nodes.params import declare_params, finite_list, Param
from ppts_teleop.nodes.runtime import exit_with, run_node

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


class SeededDisturbance:
    """f(t) = A sin(w t) + n_k (N m): n_k Gaussian, seeded, held over 1 ms intervals."""

    def __init__(self, amplitude, frequency, noise_std, seed, hold=1e-3):
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.frequency = np.asarray(frequency, dtype=float)
        self.noise_std = float(noise_std)
        self.hold = hold
        self._rng = np.random.default_rng(seed)
        self._k = -1
        self._noise = np.zeros(self.amplitude.size)

    def active(self):
        """Return True when the disturbance is not identically zero."""
        return bool(np.any(self.amplitude != 0.0) or self.noise_std > 0.0)

    def __call__(self, t):
        """Disturbance torque (N m) at plant time t (s)."""
        k = int(math.floor(t / self.hold))
        if self.noise_std > 0.0 and k != self._k:
            self._noise = self._rng.normal(0.0, self.noise_std, self.amplitude.size)
            self._k = k
        return self.amplitude * np.sin(self.frequency * t) + self._noise


class ScaraSim(Node):
    """Forward-dynamics simulation of the SCARA driven by effort commands (module doc)."""

    def __init__(self, driven=False):
        super().__init__('scara_sim')
        p = declare_params(self, PARAMS, cross_check=_cross_check)
        self.model = RobotModel.from_urdf(urdf_path(p['urdf']))
        if self.model.nq != len(JOINT_NAMES):
            raise ConfigError(f'{p["urdf"]} has {self.model.nq} joints, expected 2')
        limit = np.asarray(p['effort_limit'], dtype=float)
        self.effort_limit = limit
        disturbance = SeededDisturbance(p['disturbance_amplitude'], p['disturbance_frequency'],
                                        p['disturbance_noise_std'], p['disturbance_seed'])
        self.plant = Plant(self.model, p['integration_step'], effort_limit=limit,
                           disturbance=disturbance if disturbance.active() else None)
        self.plant.reset(p['initial_position'], p['initial_velocity'], 0.0)
        self.dt = float(p['integration_step'])
        self.max_catch_up = float(p['max_catch_up'])
        self.u = np.zeros(self.model.nq)
        self.pending = deque()  # (arrival time s, torque N m) not yet applied
        self.t_origin = None  # clock time (s) of plant time 0
        self.stats = {'commands_received': 0, 'commands_rejected': 0, 'states_published': 0,
                      'plant_steps': 0, 'late_ticks': 0, 'dropped_time': 0.0,
                      'saturated_commands': 0}
        self.state_pub = self.create_publisher(JointState, 'joint_states', 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.driven = driven
        self.decimation = p['observation_decimation'] if driven else 1
        self.ticks = 0
        if driven:
            # In-process: the remote advances the plant, hands it commands and has it publish
            # joint_states after each control tick (see remote_composed).
            self.command_sub = None
            self.timer = None
        else:
            self.command_sub = self.create_subscription(
                Float64MultiArray, 'effort_controller/commands', self.on_command, 10)
            self.timer = self.create_timer(1.0 / p['publish_rate'], self.on_tick)
        self.diag_timer = self.create_timer(1.0, self.on_diagnostics)
        self.get_logger().info(
            f'scara_sim: {self.model.name}, {p["publish_rate"]:.0f} Hz, RK4 step {self.dt:g} s, '
            f'effort limit {limit.tolist()} N m, q0 {list(p["initial_position"])} rad')

    def on_command(self, msg):
        """Accept a finite torque command of the right length, else count and keep the last."""
        self.apply(msg.data)

    def apply(self, command, at=None):
        """Hold the torque ``command`` (N m) from clock time ``at`` (s; default now) on.

        A bad command is counted and ignored.
        """
        data = np.asarray(list(command), dtype=float)
        if data.size != self.model.nq or not np.all(np.isfinite(data)):
            self.stats['commands_rejected'] += 1
            self.get_logger().warn(
                f'rejected effort command {list(command)} (need {self.model.nq} finite values); '
                f'{self.stats["commands_rejected"]} so far', throttle_duration_sec=1.0)
            return
        self.stats['commands_received'] += 1
        if np.any(np.abs(data) > self.effort_limit):
            self.stats['saturated_commands'] += 1
        # Applied from its arrival time on, also when the next tick integrates a backlog.
        arrival = self.get_clock().now().nanoseconds * 1e-9 if at is None else at
        self.pending.append((arrival, data))

    def on_tick(self):
        """Integrate the plant up to the clock's now and publish the state."""
        try:
            self._tick()
        except Exception:
            if self.context.ok():
                raise
            # Ctrl-C shut the context down while this tick was publishing: nothing to do.

    def _tick(self):
        if self.advance():
            self.publish_state()

    def advance(self, now=None):
        """Integrate the plant up to clock time ``now`` (s; default the clock's now).

        False before the clock runs.
        """
        if now is None:
            now = self.get_clock().now().nanoseconds * 1e-9
        if now <= 0.0:
            return False  # use_sim_time without /clock yet
        if self.t_origin is None or now < self.t_origin + self.plant.t - 1.0:
            self.t_origin = now - self.plant.t  # first tick, or the clock jumped back
        behind = now - (self.t_origin + self.plant.t)
        if behind > self.max_catch_up:
            self.stats['late_ticks'] += 1
            self.stats['dropped_time'] += behind - self.max_catch_up
            self.t_origin += behind - self.max_catch_up
            behind = self.max_catch_up
        steps = int(math.floor(behind / self.dt + 1e-6))
        pending = self.pending
        for _ in range(steps):
            t_step = self.t_origin + self.plant.t
            while pending and pending[0][0] <= t_step + 1e-9:
                self.u = pending.popleft()[1]
            self.plant.step(self.u)
        while pending and pending[0][0] <= now + 1e-9:
            self.u = pending.popleft()[1]
        self.stats['plant_steps'] += steps
        return True

    def state(self):
        """Return (stamp s on the node clock, q rad, v rad/s, applied effort N m) of the plant."""
        return (self.t_origin + self.plant.t, self.plant.q.copy(), self.plant.v.copy(),
                np.clip(self.u, -self.effort_limit, self.effort_limit))

    def publish_state(self):
        """Publish the plant state stamped with the simulated time it belongs to."""
        if self.t_origin is None:
            return  # the clock has not run yet
        self.ticks += 1
        if self.ticks % self.decimation:
            return  # observation only (driven in-process): decimated
        msg = JointState()
        msg.header.stamp = Time(nanoseconds=int(round((self.t_origin + self.plant.t) * 1e9)),
                                clock_type=self.get_clock().clock_type).to_msg()
        msg.name = list(JOINT_NAMES)
        msg.position = self.plant.q.tolist()
        msg.velocity = self.plant.v.tolist()
        msg.effort = np.clip(self.u, -self.effort_limit, self.effort_limit).tolist()
        self.state_pub.publish(msg)
        self.stats['states_published'] += 1

    def on_diagnostics(self):
        """Publish counters on /diagnostics."""
        status = DiagnosticStatus(name=f'{self.get_name()}: simulation', hardware_id='scara_sim')
        bad = self.stats['commands_rejected'] > 0 or self.stats['late_ticks'] > 0
        status.level = DiagnosticStatus.WARN if bad else DiagnosticStatus.OK
        status.message = 'rejected commands or late ticks' if bad else 'ok'
        values = dict(self.stats)
        values['sim_time'] = self.plant.t
        values['q'] = self.plant.q.tolist()
        values['v'] = self.plant.v.tolist()
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        out = DiagnosticArray(status=[status])
        out.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(out)


def main(args=None):
    """Run the scara_sim node (``ros2 run ppts_teleop scara_sim``)."""
    exit_with(run_node(ScaraSim, args=args))


if __name__ == '__main__':
    main()
