"""scara_sim: its states obey the model's forward dynamics; bad commands survive; clean exits."""
import math

from diagnostic_msgs.msg import DiagnosticArray
from harness import config, NodeProcess, wait_for
import numpy as np

from ppts_teleop.core.plant import Plant
from ppts_teleop.core.robot_model import RobotModel, urdf_path

import pytest
from ros_probe import Probe
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

TAU = [2.0, -0.8]
DT = 1e-4


def stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def sim_diagnostics(bucket):
    for _, msg in reversed(bucket):
        for status in msg.status:
            if status.hardware_id == 'scara_sim':
                return {kv.key: kv.value for kv in status.values}
    return None


@pytest.mark.ros
@pytest.mark.slow
def test_constant_effort_follows_the_forward_dynamics_and_bad_commands_are_rejected():
    # One command held for > 0.5 s: the command watchdog (braking after 0.3 s) is off here.
    params = {'initial_position': [0.2, 1.0], 'max_catch_up': 1.0, 'command_timeout': 0.0}
    with Probe() as probe, NodeProcess('scara_sim', params_file=config('scara_sim.yaml'),
                                       params=params) as sim:
        states = probe.subscribe('joint_states', JointState)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        pub = probe.publisher('effort_controller/commands', Float64MultiArray)
        assert probe.wait_count('joint_states', 50, 20.0) >= 50, sim.output()
        assert np.allclose(states[-1][1].position, [0.2, 1.0])
        assert np.allclose(states[-1][1].velocity, [0.0, 0.0])

        def applied():
            pub.publish(Float64MultiArray(data=TAU))
            return np.allclose(states[-1][1].effort, TAU)
        assert wait_for(applied, 10.0, interval=0.2)
        start = len(states)
        assert probe.wait_count('joint_states', start + 800, 20.0) >= start + 800
        run = [m for _, m in states[start:] if np.allclose(m.effort, TAU)]

        # Bad commands: rejected, counted, the held command is unchanged.
        pub.publish(Float64MultiArray(data=[math.nan, 0.0]))
        pub.publish(Float64MultiArray(data=[1.0, 2.0, 3.0]))
        assert wait_for(lambda: (sim_diagnostics(diags) or {}).get('commands_rejected') == '2',
                        6.0), sim.output()
        assert np.allclose(states[-1][1].effort, TAU)
        assert sim.alive()
        code = sim.interrupt()
    assert code == 0

    # The same RK4 from the state of one message reproduces the state of a later one.
    model = RobotModel.from_urdf(urdf_path('scara_2dof.urdf'))
    a, b = run[0], run[-1]
    steps = int(round((stamp(b) - stamp(a)) / DT))
    assert steps > 5000
    plant = Plant(model, DT, effort_limit=[40.0, 20.0])
    plant.reset(a.position, a.velocity)
    for _ in range(steps):
        plant.step(TAU)
    assert np.allclose(plant.q, b.position, atol=1e-9)
    assert np.allclose(plant.v, b.velocity, atol=1e-9)
    assert np.linalg.norm(np.asarray(b.velocity) - np.asarray(a.velocity)) > 0.1  # it moved

    # Work-energy: the change of kinetic energy is the work of the applied torque, summed over
    # the plant's own steps from a to b (the states the probe received may have gaps: the
    # trapezoid over a lost run of them is off by more than the tolerance).
    def kinetic(q, v):
        v = np.asarray(v)
        return 0.5 * v @ model.mass(np.asarray(q)) @ v
    plant.reset(a.position, a.velocity)
    power = [float(np.dot(TAU, plant.v))]
    for _ in range(steps):
        plant.step(TAU)
        power.append(float(np.dot(TAU, plant.v)))
    work = float(np.sum(0.5 * (np.array(power[1:]) + np.array(power[:-1])) * DT))
    assert kinetic(b.position, b.velocity) - kinetic(a.position, a.velocity) == \
        pytest.approx(work, rel=2e-3)


@pytest.mark.ros
def test_invalid_parameters_are_refused_with_a_reason():
    with NodeProcess('scara_sim', params={'publish_rate': 1000.0,
                                          'integration_step': 0.002}) as sim:
        code = sim.wait(30.0)
        out = sim.output()
    assert code == 2, out
    assert 'integration_step' in out
    with NodeProcess('scara_sim', params={'initial_position': [0.0]}) as sim:
        code = sim.wait(30.0)
        out = sim.output()
    assert code == 2 and 'initial_position' in out, out


@pytest.mark.ros
def test_the_tick_takes_the_commands_each_held_from_its_arrival():
    """No callback per command: the tick takes them, held from the DDS reception (wall clock)."""
    import time

    import rclpy
    from rclpy.time import Time

    from ppts_teleop.nodes.scara_sim import ScaraSim

    rclpy.init()
    sim = ScaraSim()
    try:
        assert sim.command_sub is not None and sim.command_sub not in sim.subscriptions
        pub = sim.create_publisher(Float64MultiArray, 'effort_controller/commands', 10)
        deadline = time.monotonic() + 10.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        sent = []
        for k in range(2):
            sent.append(time.time_ns())
            pub.publish(Float64MultiArray(data=[1.0 + k, 0.5]))
            time.sleep(0.05)
        time.sleep(0.3)                   # delivered to the reader (reliable, depth 10)
        assert sim.hardware.stats['commands_received'] == 0      # no callback ran
        now = sim._now()
        sim.take_commands(now)
        pending = list(sim.hardware.pending)
        assert [data.tolist() for _, data in pending] == [[1.0, 0.5], [2.0, 0.5]]
        for (arrival, _), published in zip(pending, sent):
            assert published * 1e-9 <= arrival <= now          # its reception, not the tick
        assert pending[0][0] < pending[1][0]                    # in their order of arrival
        # simulated time: the reception is a wall-clock time, so the tick's time is taken
        clock = sim.get_clock()
        clock._set_ros_time_is_active(True)
        clock.set_ros_time_override(Time(nanoseconds=5 * 10 ** 9, clock_type=clock.clock_type))
        pub.publish(Float64MultiArray(data=[3.0, 0.5]))
        time.sleep(0.3)
        sim.take_commands(5.0)
        assert sim.hardware.pending[-1][0] == 5.0
        assert sim.hardware.stats['commands_received'] == 3
    finally:
        sim.destroy_node()
        rclpy.try_shutdown()
