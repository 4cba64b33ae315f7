"""The Section IV.A robot: pinocchio dynamics equal eq. (42); paper trajectory and disturbance."""

import math

import numpy as np

from ppts_teleop.core.planar_robot import (closed_form, paper_constraint, paper_reference,
                                           PaperDisturbance, planar_model, X1_0)

import pytest


def test_pinocchio_matches_eq42_closed_form():
    model = planar_model()
    rng = np.random.default_rng(11)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 2)
        v = rng.uniform(-5, 5, 2)
        M, C, G = closed_form(q, v)
        assert np.allclose(model.mass(q), M, atol=1e-10)
        assert np.allclose(model.coriolis(q, v) @ v, C @ v, atol=1e-10)
        assert np.allclose(model.gravity(q), G, atol=1e-10)
        assert np.allclose(model.nle(q, v), C @ v + G, atol=1e-10)
        tau = rng.normal(0, 50, 2)
        assert np.allclose(model.forward_dynamics(q, v, tau),
                           np.linalg.solve(M, tau - C @ v - G), atol=1e-9)
    assert model.gravity(np.zeros(2))[0] == pytest.approx((2 + 2) * 2 * 9.8 + 2 * 2 * 9.8)


def test_paper_reference_derivatives_and_initial_error():
    h = 1e-6
    for t in [0.0, 0.7, 2.3]:
        r, rp, rm = paper_reference(t), paper_reference(t + h), paper_reference(t - h)
        assert np.allclose(r.dx1d, (rp.x1d - rm.x1d) / (2 * h), atol=1e-6)
        assert np.allclose(r.ddx1d, (rp.dx1d - rm.dx1d) / (2 * h), atol=1e-5)
    e1 = X1_0 - paper_reference(0.0).x1d
    assert np.allclose(e1, [2.0, -2.8])
    z1 = paper_constraint().z1(0.0, e1)
    assert np.linalg.norm(z1) < paper_constraint().kc(0.0)      # kc(0) > |z1(0)|


def test_paper_disturbance_statistics_and_determinism():
    d1, d2 = PaperDisturbance(seed=5), PaperDisturbance(seed=5)
    ts = np.arange(0, 20.0, 1e-3) + 2e-4
    f = np.array([d1(t) for t in ts])
    w = f - 10 * np.stack([np.sin(8 * ts), np.sin(10 * ts)], axis=1)
    assert abs(w.mean() - 5.0) < 0.1
    assert w.var() == pytest.approx(10.0, rel=0.05)           # variance 10
    # held per 1 ms, independent of query order
    assert np.array_equal(d2(19.0002) - d1(19.0002), np.zeros(2))
    a, b = d1(3.0001), d1(3.0009)
    assert (a - b)[0] == pytest.approx(10 * (math.sin(24.0008) - math.sin(24.0072)))
    assert not np.allclose(PaperDisturbance(seed=6)(0.5), d1(0.5))
