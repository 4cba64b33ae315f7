"""RK4 plant: agrees with a fine scipy reference, clips torque, holds u over the step."""

import numpy as np

from ppts_teleop.core.planar_robot import closed_form, planar_model
from ppts_teleop.core.plant import Plant

from scipy.integrate import solve_ivp


def test_plant_matches_scipy_reference_under_constant_torque():
    model = planar_model()
    plant = Plant(model, 1e-3)
    q0, v0 = np.array([0.3, -0.5]), np.array([1.0, 0.5])
    plant.reset(q0, v0)
    u = np.array([100.0, -20.0])
    for _ in range(500):
        plant.step(u)

    def f(t, x):
        M, C, G = closed_form(x[:2], x[2:])
        return np.concatenate([x[2:], np.linalg.solve(M, u - C @ x[2:] - G)])

    ref = solve_ivp(f, (0, 0.5), np.concatenate([q0, v0]), rtol=1e-11, atol=1e-11).y[:, -1]
    assert np.allclose(plant.q, ref[:2], atol=1e-8) and np.allclose(plant.v, ref[2:], atol=1e-7)
    assert abs(plant.t - 0.5) < 1e-12 and plant.steps == 500


def test_plant_effort_limit_and_disturbance_sign():
    model = planar_model()
    a = Plant(model, 1e-4, effort_limit=10.0)
    b = Plant(model, 1e-4)
    a.reset(np.zeros(2), np.zeros(2))
    b.reset(np.zeros(2), np.zeros(2))
    a.step([1e4, -1e4])
    b.step([10.0, -10.0])
    assert np.array_equal(a.q, b.q) and np.array_equal(a.v, b.v)
    c = Plant(model, 1e-4, disturbance=lambda t: np.array([5.0, 1.0]))
    d = Plant(model, 1e-4)
    c.reset(np.zeros(2), np.zeros(2))
    d.reset(np.zeros(2), np.zeros(2))
    c.step([5.0, 1.0])
    d.step([0.0, 0.0])
    assert np.allclose(c.v, d.v)            # f subtracts from u (eq. 42)


def test_closed_form_fast_path_equals_pinocchio():
    from ppts_teleop.core.planar_robot import PaperDisturbance
    from ppts_teleop.core.plant import _Planar2
    from ppts_teleop.core.robot_model import RobotModel, urdf_path
    model = planar_model()
    assert _Planar2.identify(model) is not None
    assert _Planar2.identify(RobotModel.from_urdf(urdf_path('scara_2dof'))) is not None
    fast = Plant(model, 1e-4, disturbance=PaperDisturbance(1))
    slow = Plant(model, 1e-4, disturbance=PaperDisturbance(1), fast=False)
    assert fast._fast is not None and slow._fast is None
    for p in (fast, slow):
        p.reset([0.4, -1.0], [1.0, -2.0])
    q_out = np.empty((300, 2))
    fast.run([200.0, -50.0], 300, q_out)
    for i in range(300):
        slow.step([200.0, -50.0])
        assert np.allclose(q_out[i], slow.q, atol=1e-12)
    assert np.allclose(fast.v, slow.v, atol=1e-10) and abs(fast.t - slow.t) < 1e-12
