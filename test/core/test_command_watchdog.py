"""The plant's command watchdog: hold for command_timeout, then brake (-D v), both plant paths."""
import math

import numpy as np

from ppts_teleop.core.command_watchdog import brake_decay, BrakeConfig
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.params.scara_sim import SCHEMA as SIM
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.core.sim_hardware import SeededDisturbance, SimHardware

import pytest

DT = 1e-4
LIMIT = np.array([40.0, 20.0])
D = np.array([5.0, 2.0])
TIMEOUT = 0.3
Q0, V0 = [0.2, 1.0], [0.8, -1.5]
U = [1.5, -0.4]


@pytest.fixture(scope='module')
def model():
    """Return the shipped SCARA."""
    return RobotModel.from_urdf(urdf_path('scara_2dof.urdf'))


def _plant(model, compiled=None, v0=V0):
    plant = Plant(model, DT, effort_limit=LIMIT, compiled=compiled)
    plant.reset(Q0, v0)
    return plant


def _hardware(model, compiled=None, v0=V0, origin=0.0):
    return SimHardware(_plant(model, compiled, v0), origin=origin,
                       brake=BrakeConfig(TIMEOUT, tuple(D)))


def _energy(model, q, v):
    return 0.5 * v @ model.mass(q) @ v


@pytest.mark.parametrize('compiled', [False, True])
def test_the_held_command_runs_command_timeout_then_the_plant_brakes(model, compiled):
    """Bit for bit: U for 0.3 s (3000 steps), then clip(-D v) per step; both plant paths."""
    hw = _hardware(model, compiled)
    assert hw.write(U)
    q_sub = np.empty((10, 2))
    ref = _plant(model, compiled)
    for k in range(500):    # 0.5 s in control periods of 1 ms, as ClosedLoop runs it
        hw.advance_steps(10, q_sub)
        for i in range(10):
            if ref.steps < 3000:
                ref.run(U, 1)
            else:
                ref.run(np.clip(-D * ref.v, -LIMIT, LIMIT), 1)
            np.testing.assert_array_equal(q_sub[i], ref.q)
        reading = hw.read()
        braking = ref.steps > 3000
        assert hw.watchdog.braking == braking, k
        np.testing.assert_array_equal(reading.dq, ref.v)
        np.testing.assert_array_equal(reading.effort, ref.last_u if braking else U)
    assert hw.watchdog.timeouts == 1
    assert hw.watchdog.age(hw.plant.t) == pytest.approx(0.5)


def test_the_compiled_and_the_python_plant_brake_alike(model):
    """The numba kernel and the NumPy reference loop give the same braked trajectory."""
    runs = []
    for compiled in (False, True):
        hw = _hardware(model, compiled)
        hw.write(U)
        hw.advance(0.6)
        runs.append(hw.read())
    assert runs[0].t == runs[1].t
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs[0].dq, runs[1].dq, rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs[0].effort, runs[1].effort, rtol=0, atol=1e-12)


@pytest.mark.parametrize('kind', ['none', 'kernel_table', 'python_callable'])
def test_the_compiled_brake_runs_many_steps_as_the_brake_of_each_step(model, kind):
    """
    Bit for bit: the kernel's braked stretch (Plant.run_braking) against clip(-D v) per step.

    From 10, -12 rad/s (|D v| = 50, 24 N m: clipped to the limits at first), with a disturbance
    (none, the kernel's sinusoid + noise table, a Python callable) and a command that arrives
    off the plant's grid in the middle of the braking; both paths.
    """
    def disturbance():
        if kind == 'none':
            return None
        seeded = SeededDisturbance([0.7, -0.3], [9.0, 4.0], 0.2, seed=3)
        return seeded if kind == 'kernel_table' else (lambda t: seeded(t))

    def plant(compiled):
        p = Plant(model, DT, effort_limit=LIMIT, disturbance=disturbance(), compiled=compiled)
        p.reset(Q0, [10.0, -12.0])
        return p

    ref = plant(True)
    runs = []
    for compiled in (True, False):
        hw = SimHardware(plant(compiled), origin=0.0, brake=BrakeConfig(TIMEOUT, tuple(D)))
        hw.write(U, at=0.12345)             # a command in the middle of the braking
        q_sub = np.empty((10, 2))
        rows, efforts = [], []
        for _ in range(500):
            hw.advance_steps(10, q_sub)
            rows.append(q_sub.copy())
            efforts.append(hw.read().effort.copy())
        runs.append((np.concatenate(rows), np.array(efforts), hw.watchdog.timeouts))
    # the reference: braking until the command's step, U for command_timeout, braking again
    switch = int(math.ceil(0.12345 / DT - 1e-9))
    q_ref, e_ref = np.empty((5000, 2)), np.empty((500, 2))
    for i in range(5000):
        if switch <= i < switch + int(round(TIMEOUT / DT)):
            ref.run(U, 1)
            effort = np.asarray(U)
        else:
            effort = np.clip(-D * ref.v, -LIMIT, LIMIT)
            ref.run(effort, 1)
        q_ref[i] = ref.q
        if i % 10 == 9:
            e_ref[i // 10] = effort
    assert np.any(np.abs(-D * np.array([10.0, -12.0])) > LIMIT)   # the clip is exercised
    for q, efforts, timeouts in runs:
        np.testing.assert_array_equal(q, q_ref)
        np.testing.assert_array_equal(efforts, e_ref)
        assert timeouts == 1


def test_the_brake_kernel_needs_the_compiled_plant(model):
    """Plant.run_braking is the compiled path; the reference brakes step by step."""
    with pytest.raises(ConfigError):
        _plant(model, compiled=False).run_braking(np.array([5.0, 2.0, 40.0, 20.0]), 10)


def test_braking_dissipates_the_kinetic_energy_at_least_at_rate_two_mu(model):
    """
    Unclipped, dE/dt = -v'Dv <= -2 mu E: E(t) <= E(t_b) exp(-2 mu (t - t_b)) (module doc).

    From 3 rad/s on both joints (|D v| = 15, 6 N m: within the limits), sampled every 1 ms.
    """
    mu, m_min = brake_decay(model, tuple(D))
    assert mu > 14.0    # 1/s: the defaults stop the arm with a time constant below 0.07 s
    hw = SimHardware(_plant(model, v0=[3.0, -3.0]), origin=0.0,
                     brake=BrakeConfig(TIMEOUT, tuple(D)))
    e0 = _energy(model, hw.plant.q, hw.plant.v)    # before the first command: braking at once
    for k in range(1, 501):
        hw.advance(k * 1e-3)
        reading = hw.read()
        e = _energy(model, reading.q, reading.dq)
        assert e <= e0 * math.exp(-2.0 * mu * reading.t), k
    # |v|^2 <= 2 E / m_min: the speed bound that follows.
    reading = hw.read()
    assert np.linalg.norm(reading.dq) <= math.sqrt(2.0 * e0 / m_min) * math.exp(-mu * reading.t)
    assert np.linalg.norm(reading.dq) < 1e-2     # rad/s, from 4.2 rad/s in 0.5 s
    assert hw.watchdog.timeouts == 0   # no command ever came: braking, but no timeout


def test_before_the_first_command_at_rest_it_stays_at_rest(model):
    """No command yet: the brake of a robot at rest is zero, it does not move."""
    hw = _hardware(model, v0=[0.0, 0.0], origin=7.0)
    hw.advance(7.5)
    reading = hw.read()
    assert hw.watchdog.braking and hw.watchdog.timeouts == 0
    np.testing.assert_array_equal(reading.q, Q0)
    np.testing.assert_array_equal(reading.effort, [0.0, 0.0])


def test_a_command_ends_braking_at_its_step_and_is_held_command_timeout_again(model):
    """On the caller's clock (origin 5 s): pending commands switch in at their plant step."""
    hw = _hardware(model, origin=5.0)
    hw.write(U, at=5.0)
    hw.advance(5.4)                         # braking since 5.3
    assert hw.watchdog.braking and hw.watchdog.timeouts == 1
    assert not hw.write([math.nan, 0.0])    # rejected: no valid command, still braking
    hw.write([0.5, 0.5], at=5.45)
    hw.advance(5.5)
    assert not hw.watchdog.braking
    np.testing.assert_array_equal(hw.read().effort, [0.5, 0.5])
    assert hw.watchdog.age(hw.plant.t) == pytest.approx(0.05)
    hw.advance(5.7499)
    assert not hw.watchdog.braking          # 0.2999 s after it
    hw.advance(5.76)
    assert hw.watchdog.braking and hw.watchdog.timeouts == 2


def test_a_command_written_again_changes_nothing(model):
    """The keep-alive's case: the same values again restart the timer, the plant is the same."""
    a, b = _hardware(model), _hardware(model)
    a.write(U)
    b.write(U)
    for k in range(1, 401):
        if k % 100 == 0:
            b.write(list(U))              # a keep-alive every 0.1 s
        a.advance(k * 1e-3)
        b.advance(k * 1e-3)
    assert a.watchdog.braking and not b.watchdog.braking
    a2 = SimHardware(_plant(model), origin=0.0)   # watchdog off: U held
    a2.write(U)
    a2.advance(0.4)
    np.testing.assert_array_equal(b.read().q, a2.read().q)
    np.testing.assert_array_equal(b.read().dq, a2.read().dq)


def test_off_by_default_and_in_the_in_process_loops(model):
    """No brake: the plain zero-order hold (ClosedLoop, simulate, the replay)."""
    hw = SimHardware(_plant(model), origin=0.0)
    hw.write(U)
    hw.advance(2.0)
    assert not hw.watchdog.on and not hw.watchdog.braking
    np.testing.assert_array_equal(hw.read().effort, U)
    p = SIM.build({'integration_step': DT})
    assert p.command_timeout == 0.3 and p.brake_damping == (5.0, 2.0)
    assert not SimHardware.from_params(model, p).watchdog.on
    assert SimHardware.from_params(model, p, brake=True).watchdog.config == \
        BrakeConfig(0.3, (5.0, 2.0))
    with pytest.raises(ConfigError):
        BrakeConfig(-1.0)
    with pytest.raises(ConfigError):
        BrakeConfig(0.3, (0.0, 1.0))
