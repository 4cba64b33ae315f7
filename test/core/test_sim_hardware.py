"""The simulated hardware: plant steps under held commands, limits, rejection, catch-up."""
import math

import numpy as np

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.params.scara_sim import SCHEMA as SIM
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.core.sim_hardware import check_substeps, SeededDisturbance, SimHardware

import pytest

DT = 1e-4
LIMIT = [40.0, 20.0]
Q0, V0 = [0.2, 1.0], [0.1, -0.3]


@pytest.fixture(scope='module')
def model():
    """Return the shipped SCARA."""
    return RobotModel.from_urdf(urdf_path('scara_2dof.urdf'))


def _plant(model, disturbance=None):
    plant = Plant(model, DT, effort_limit=LIMIT, disturbance=disturbance)
    plant.reset(Q0, V0)
    return plant


def test_advance_steps_is_the_plant_under_the_clipped_held_command(model):
    """Bit for bit the plant's own RK4 under the command clipped to the limits."""
    hw = SimHardware(_plant(model), origin=0.0)
    assert hw.write([55.0, -3.0])
    q_sub = np.empty((10, 2))
    hw.advance_steps(10, q_sub)
    ref = _plant(model)
    for i in range(10):
        ref.step([40.0, -3.0])
        np.testing.assert_array_equal(q_sub[i], ref.q)
    reading = hw.read()
    np.testing.assert_array_equal(reading.q, ref.q)
    np.testing.assert_array_equal(reading.dq, ref.v)
    np.testing.assert_array_equal(reading.effort, [40.0, -3.0])
    assert reading.t == pytest.approx(10 * DT)
    assert hw.stats['saturated_commands'] == 1 and hw.stats['plant_steps'] == 10


def test_bad_commands_are_rejected_and_the_held_one_kept(model):
    """Wrong length or non-finite: False, counted, the previous command stays."""
    hw = SimHardware(_plant(model), origin=0.0)
    assert hw.write([2.0, -0.8])
    assert not hw.write([math.nan, 0.0])
    assert not hw.write([1.0, 2.0, 3.0])
    assert not hw.write([math.inf, -math.inf])
    assert hw.stats['commands_rejected'] == 3 and hw.stats['commands_received'] == 1
    np.testing.assert_array_equal(hw.read().effort, [2.0, -0.8])


def test_a_pending_command_switches_in_at_the_plant_step_of_its_time(model):
    """Zero-order hold from the command's time on, also inside one long advance."""
    hw = SimHardware(_plant(model), origin=5.0)
    hw.write([1.0, 1.0], at=5.0)
    hw.write([-2.0, 0.5], at=5.00035)       # due at the step starting at 5.0004
    assert hw.advance(5.001) == 10
    ref = _plant(model)
    for i in range(10):
        ref.step([1.0, 1.0] if i < 4 else [-2.0, 0.5])
    np.testing.assert_allclose(hw.read().q, ref.q, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(hw.command, [-2.0, 0.5])
    assert hw.read().t == pytest.approx(5.001)


def test_catch_up_is_bounded_and_the_first_advance_sets_the_origin(model):
    """A backlog beyond max_catch_up is dropped and counted; the clock maps to plant time."""
    hw = SimHardware(_plant(model), max_catch_up=0.002)
    assert hw.advance(100.0) == 0 and hw.origin == 100.0
    assert hw.advance(100.01) == 20          # 10 ms behind: 2 ms integrated
    assert hw.stats['late_ticks'] == 1
    assert hw.stats['dropped_time'] == pytest.approx(0.008)
    assert hw.read().t == pytest.approx(100.01)
    assert hw.plant.t == pytest.approx(0.002)


def test_seeded_disturbance_and_from_params(model):
    """Same seed, same torques; a zero disturbance is left out of the plant."""
    a = SeededDisturbance([1.0, 0.5], [8.0, 10.0], 0.2, seed=3)
    b = SeededDisturbance([1.0, 0.5], [8.0, 10.0], 0.2, seed=3)
    ts = np.arange(0.0, 0.01, 2.5e-4)
    fa = np.array([a(t) for t in ts])
    np.testing.assert_array_equal(fa, [b(t) for t in ts])
    swing = [np.sin(8.0 * ts[1]), 0.5 * np.sin(10.0 * ts[1])]   # the noise is held 1 ms
    np.testing.assert_allclose(fa[1] - fa[0], swing)
    assert not SeededDisturbance([0.0, 0.0], [1.0, 1.0], 0.0, 0).active()
    p = {'integration_step': DT, 'effort_limit': LIMIT, 'initial_position': Q0,
         'initial_velocity': V0, 'disturbance_amplitude': [0.0, 0.0],
         'disturbance_frequency': [8.0, 10.0], 'disturbance_noise_std': 0.0,
         'disturbance_seed': 0}
    assert SimHardware.from_params(model, SIM.build(p)).plant.disturbance is None
    p['disturbance_amplitude'] = [1.0, 0.0]
    hw = SimHardware.from_params(model, SIM.build(p), origin=0.0)
    assert isinstance(hw.plant.disturbance, SeededDisturbance)
    np.testing.assert_array_equal(hw.read().q, Q0)


def test_check_substeps():
    """The control period must be a whole number of plant steps."""
    assert check_substeps(1e-3, 1e-4) == 10
    with pytest.raises(ConfigError):
        check_substeps(1e-3, 3e-4)
