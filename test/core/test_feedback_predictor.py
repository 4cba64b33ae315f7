"""Feedback predictor: the measured state carried to the control time with the commands sent."""
import math

import numpy as np

from ppts_teleop.core.errors import DomainError
from ppts_teleop.core.feedback_predictor import FeedbackPredictor
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.robot_model import RobotModel, urdf_path

import pytest


@pytest.fixture(scope='module')
def model():
    return RobotModel.from_urdf(urdf_path('scara_2dof.urdf'))


def run_plant(model, q, v, segments):
    """Fine RK4 reference: ``segments`` = [(duration s, torque)]."""
    plant = Plant(model, 1e-5)
    plant.reset(q, v)
    for duration, tau in segments:
        for _ in range(int(round(duration / 1e-5))):
            plant.step(tau)
    return plant.q, plant.v


def test_constant_torque_matches_the_plant(model):
    q0, v0, tau = np.array([-0.7, 1.8]), np.array([0.5, -0.8]), np.array([1.5, -0.4])
    pred = FeedbackPredictor(model, max_step=1e-3)
    q, v = pred.predict(q0, v0, tau, 10.0, 10.003)
    q_ref, v_ref = run_plant(model, q0, v0, [(0.003, tau)])
    assert np.allclose(q, q_ref, atol=1e-8) and np.allclose(v, v_ref, atol=1e-6)
    # Without prediction the 3 ms old state is off by about v * age.
    assert np.linalg.norm(q0 - q_ref) > 1e-3


def test_commands_sent_switch_the_torque_at_their_application_time(model):
    q0, v0 = np.array([-0.7, 1.8]), np.zeros(2)
    first, second = np.array([1.0, 0.5]), np.array([-2.0, 1.0])
    pred = FeedbackPredictor(model, max_step=2.5e-4, command_delay=5e-4)
    sent = [(0.0005, np.array([9.0, 9.0])),  # applied at 1 ms, before the stamp: ignored
            (0.0015, second)]                # applied at 2 ms
    q, v = pred.predict(q0, v0, first, 0.001, 0.004, sent)
    q_ref, v_ref = run_plant(model, q0, v0, [(0.001, first), (0.002, second)])
    assert np.allclose(q, q_ref, atol=1e-8) and np.allclose(v, v_ref, atol=1e-6)


def test_horizon_is_bounded_and_counted(model):
    pred = FeedbackPredictor(model, max_age=0.01)
    q0, v0, tau = np.array([0.0, 1.0]), np.array([1.0, 0.0]), np.zeros(2)
    q, _ = pred.predict(q0, v0, tau, 0.0, 1.0)
    assert pred.horizon_clamped == 1
    assert np.linalg.norm(q - q0) < 0.02  # 10 ms at about 1 rad/s, not 1 s
    q, v = pred.predict(q0, v0, tau, 1.0, 1.0)
    assert np.array_equal(q, q0) and np.array_equal(v, v0)


def test_non_finite_input_is_a_domain_error(model):
    pred = FeedbackPredictor(model)
    with pytest.raises(DomainError):
        pred.predict([math.nan, 0.0], [0.0, 0.0], [0.0, 0.0], 0.0, 0.001)
