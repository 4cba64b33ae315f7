"""
Simulated 2-DoF SCARA: pinocchio forward dynamics (RK4) under a zero-order-held effort command.

Subscribes ``effort_controller/commands`` (std_msgs/Float64MultiArray, one torque per joint in
N m; wrong length or non-finite commands are rejected and counted, the previous command is
kept). Publishes ``joint_states`` (sensor_msgs/JointState: position rad, velocity rad/s, effort =
the applied actuator torque N m) at ``publish_rate`` and ``/diagnostics`` at 1 Hz.

A command is applied from the time it arrives (zero-order hold); a late tick that integrates a
backlog switches to it at the plant step of its arrival, not retroactively. The commands are
taken by the tick before it integrates (nodes/taken.py), each held from its arrival: the DDS
reception time on the wall clock (the time of rcl's wall clock), the tick's time on simulated
time. So no callback (a wake-up of the thread, its dearest cost: docs/performance.md, phase 11)
runs per command. The hold is watched
(core/command_watchdog.py): with no valid command for ``command_timeout`` (node clock) the plant
brakes, effort -``brake_damping`` v clipped to the limits, until the next valid command (also
before the first one); counted (``command_timeouts``), WARN on ``/diagnostics`` ("no effort
command for X s: braking"). The remote re-sends its held command after ``command_keepalive`` of
silence, so only a dead or cut-off remote lets the timeout pass. Driven in-process (composed) there
is no link and no watchdog.
Simulated time follows the node clock (``use_sim_time`` works): at every timer tick the plant is
integrated with fixed steps ``integration_step`` up to the clock's now, and the state is stamped
with the simulated time it belongs to. A late tick catches up at most ``max_catch_up`` seconds;
older backlog is dropped and counted (the simulation then runs slower than the clock).
"""
import numpy as np

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.params.remote import SCHEMA as REMOTE_SCHEMA
from ppts_teleop.core.params.scara_sim import SCHEMA
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.core.sim_hardware import SimHardware
from ppts_teleop.nodes.clock_timer import ClockTimer
from ppts_teleop.nodes.diagnostics import FrequencyStatus, OK, Updater, WARN
from ppts_teleop.nodes.log_throttle import LogThrottle
from ppts_teleop.nodes.params import declare_params
from ppts_teleop.nodes.runtime import exit_with, run_node
from ppts_teleop.nodes.taken import never_called, served, take_all, Taken

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

JOINT_NAMES = ('scara_joint1', 'scara_joint2')


class ScaraSim(Node):
    """
    ROS face of a :class:`SimHardware`: effort commands in, joint_states out (module doc).

    driven: the hardware is advanced by a composed remote's closed loop (remote_composed),
    which has :meth:`publish_state` publish the state of its last period after each of its
    runs; this node then neither subscribes to commands nor integrates.
    """

    def __init__(self, driven=False):
        super().__init__('scara_sim')
        self._log_rejected = LogThrottle(1.0)   # log_throttle.py
        p = declare_params(self, SCHEMA, on_change=self.on_parameters,
                           known=REMOTE_SCHEMA.by_name if driven else ())
        self.model = RobotModel.from_urdf(urdf_path(p.urdf))
        if self.model.nq != len(JOINT_NAMES):
            raise ConfigError(f'{p.urdf} has {self.model.nq} joints, expected 2')
        self.hardware = SimHardware.from_params(self.model, p, brake=not driven)
        self.plant = self.hardware.plant
        self.effort_limit = np.asarray(p.effort_limit, dtype=float)
        self.dt = float(p.integration_step)
        self.states_published = 0
        self._clock = self.get_clock()
        self._state = JointState(name=list(JOINT_NAMES))  # reused: publish() serializes
        self.state_pub = self.create_publisher(JointState, 'joint_states', 10)
        self.driven = driven
        self.decimation = p.observation_decimation if driven else 1
        self.ticks = 0
        self._taken = Taken()      # the commands: taken by the tick, never an executor callback
        if driven:
            self.command_sub = None
            self.timer = None
        else:
            self.command_sub = self.create_subscription(
                Float64MultiArray, 'effort_controller/commands', never_called, 10,
                callback_group=self._taken)
            self.timer = ClockTimer(self, 1.0 / p.publish_rate, self.on_tick)
        self.diagnostics = Updater(self, 1.0, hardware_id='scara_sim')
        self.diagnostics.add('simulation', self.on_diagnostics)
        if not driven:   # effort commands come on events only: no lower bound
            stats = self.hardware.stats
            self.diagnostics.add_frequency(FrequencyStatus(
                'effort_controller/commands rate', 0.0, p.publish_rate,
                count=lambda: stats['commands_received'] + stats['commands_rejected']))
        self.get_logger().info(
            f'scara_sim: {self.model.name}, {p.publish_rate:.0f} Hz, RK4 step {self.dt:g} s, '
            f'effort limit {self.effort_limit.tolist()} N m, '
            f'q0 {list(p.initial_position)} rad')

    def on_parameters(self, config, names):
        """Apply a valid parameter set (max_catch_up; the others are read-only)."""
        self.hardware.max_catch_up = config.max_catch_up
        self.get_logger().info(f'max_catch_up now {config.max_catch_up} s')

    @property
    def subscriptions(self):
        """Subscriptions an executor serves: not the commands (taken at each tick)."""
        return served(super().subscriptions, getattr(self, '_taken', None))

    def _now(self):
        return self._clock.now().nanoseconds * 1e-9

    def take_commands(self, now):
        """Hold each command that came since the last tick from its arrival (module doc)."""
        taken = take_all(self.command_sub, raw=False)
        if taken:
            wall = not self._clock.ros_time_is_active
            for msg, info in taken:
                arrival = info['received_timestamp'] * 1e-9 if wall else now
                self.on_command(msg, min(arrival, now))

    def on_command(self, msg, arrival):
        """Hold a finite torque command of the right length from ``arrival`` (s), else count it."""
        if not self.hardware.write(msg.data, at=arrival) and self._log_rejected.due():
            self.get_logger().warn(
                f'rejected effort command {list(msg.data)} (need {self.model.nq} finite '
                f'values); {self.hardware.stats["commands_rejected"]} so far')

    def on_tick(self):
        """Take the commands, integrate the plant up to the clock's now, publish the state."""
        try:
            now = self._now()
            if now <= 0.0:
                return  # use_sim_time without /clock yet
            self.take_commands(now)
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

    def on_diagnostics(self, status):
        """Report the hardware counters and the plant state."""
        values = dict(self.hardware.stats, **self.hardware.clock.counts())
        bad = values['commands_rejected'] > 0 or values['late_ticks'] > 0
        messages = ['rejected commands or late ticks'] if bad else []
        watchdog = self.hardware.watchdog
        if watchdog.braking and watchdog.last is not None:
            bad = True
            messages.append(f'no effort command for {watchdog.age(self.plant.t):.3f} s: braking')
        elif watchdog.braking:
            messages.append('no effort command yet: braking')
        status.summary(WARN if bad else OK, ', '.join(messages) or 'ok')
        values['braking'] = watchdog.braking
        values['command_timeouts'] = watchdog.timeouts
        values['states_published'] = self.states_published
        if self.timer is not None:
            values.update(self.timer.counts())      # clock_timer.py
        values['sim_time'] = self.plant.t
        values['q'] = self.plant.q.tolist()
        values['v'] = self.plant.v.tolist()
        for key, value in values.items():
            status.add(key, value)


def main(args=None):
    """Run the scara_sim node (``ros2 run ppts_teleop scara_sim``)."""
    exit_with(run_node(ScaraSim, args=args, numerics=True))


if __name__ == '__main__':
    main()
