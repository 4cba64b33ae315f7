"""SCARA kinematics: FK(IK(p)) = p, clamping onto the usable annulus, limits, bad input."""
import math

import numpy as np

from ppts_teleop.core.errors import ConfigError, DomainError
from ppts_teleop.core.scara import Scara, WorkspaceMap

import pytest


@pytest.fixture(scope='module')
def scara():
    return Scara()


def test_link_lengths_come_from_the_urdf(scara):
    assert scara.l1 == pytest.approx(0.225)
    assert scara.l2 == pytest.approx(0.175)
    assert scara.r_max == pytest.approx(0.40)
    # The elbow limit (2.6 rad) sets the inner radius, not |l1 - l2|.
    r_fold = math.sqrt(0.225 ** 2 + 0.175 ** 2 + 2 * 0.225 * 0.175 * math.cos(2.6))
    assert scara.r_min == pytest.approx(r_fold)


def test_fk_of_ik_over_the_reachable_workspace(scara):
    checked = 0
    for r in np.linspace(scara.r_lo, scara.r_hi, 15):
        for phi in np.linspace(-1.2, 1.2, 21):
            p = np.array([r * math.cos(phi), r * math.sin(phi)])
            res = scara.ik(p)
            assert not res.clamped
            assert np.max(np.abs(scara.fk(res.q) - p)) < 1e-9
            assert np.all(res.q >= scara.lower) and np.all(res.q <= scara.upper)
            assert res.q[1] > 0.0  # the elbow branch asked for
            checked += 1
    assert checked == 315


def test_fk_many_agrees_with_fk(scara):
    """The vectorised closed form gives pinocchio's tool positions to round-off."""
    qs = np.random.default_rng(3).uniform(-3.0, 3.0, (200, 2))
    expected = np.array([scara.fk(q) for q in qs])
    np.testing.assert_allclose(scara.fk_many(qs), expected, rtol=0.0, atol=1e-12)
    assert scara.fk_many(np.zeros((0, 2))).shape == (0, 2)


def test_other_elbow_branch(scara):
    res = scara.ik([0.3, 0.05], elbow=-1)
    assert res.q[1] < 0.0
    assert np.allclose(scara.fk(res.q), [0.3, 0.05], atol=1e-9)


@pytest.mark.parametrize('p,reason,radius', [
    ((0.8, 0.1), 'radius_max', 0.39),
    ((0.05, 0.0), 'radius_min', None),
    ((0.0, 0.0), 'radius_min', None),
])
def test_unreachable_targets_are_clamped_onto_the_boundary(scara, p, reason, radius):
    res = scara.ik(p)
    assert res.clamped and res.reason == reason
    r = float(np.hypot(*scara.fk(res.q)))
    assert r == pytest.approx(radius if radius is not None else scara.r_lo, abs=1e-9)
    if np.hypot(*p) > 0:
        # Radial clamp: same direction as the request.
        direction = np.asarray(p) / np.hypot(*p)
        assert np.allclose(scara.fk(res.q) / r, direction, atol=1e-9)
    assert res.residual < 1e-9


def test_joint1_limit_is_respected(scara):
    res = scara.ik([-0.3, -0.05])  # behind the robot: q1 would be beyond -2.3/+2.3 rad
    assert res.clamped and res.reason == 'joint1_limit'
    assert abs(res.q[0]) == pytest.approx(2.3)
    assert np.allclose(scara.fk(res.q), res.reached)


def test_margin_keeps_away_from_the_singularity(scara):
    res = scara.ik([10.0, 0.0])
    assert scara.manipulability(res.q) > 0.1 * scara.l1 * scara.l2
    assert abs(res.q[1]) > 0.4


@pytest.mark.parametrize('bad', [(math.nan, 0.1), (0.2, math.inf), (0.1,)])
def test_bad_input_is_a_domain_error(scara, bad):
    with pytest.raises(DomainError):
        scara.ik(bad)


def test_nan_joint_position_is_a_domain_error(scara):
    with pytest.raises(DomainError):
        scara.fk([math.nan, 0.0])


def test_jacobian_matches_finite_differences(scara):
    q = np.array([0.3, 1.1])
    h = 1e-7
    J_fd = np.column_stack([(scara.fk(q + h * e) - scara.fk(q - h * e)) / (2 * h)
                            for e in np.eye(2)])
    assert np.allclose(scara.jacobian(q), J_fd, atol=1e-7)
    v = np.array([0.1, -0.05])
    assert np.allclose(scara.jacobian(q) @ scara.joint_velocity(q, v), v, atol=1e-6)


def test_workspace_map():
    wmap = WorkspaceMap(scale=2.0, yaw=math.pi / 2, offset=(0.25, 0.0))
    assert np.allclose(wmap.position([0.09, 0.0, 0.3]), [0.25, 0.18])
    assert np.allclose(wmap.velocity([0.0, 0.1]), [-0.2, 0.0])
    with pytest.raises(DomainError):
        wmap.position([math.nan, 0.0, 0.0])
    with pytest.raises(ConfigError):
        WorkspaceMap(scale=0.0)
    with pytest.raises(ConfigError):
        Scara(margin=0.2)


def test_paper_circle_is_inside_the_usable_workspace(scara):
    wmap = WorkspaceMap()
    for phi in np.linspace(0, 2 * math.pi, 73):
        res = scara.ik(wmap.position([0.09 * math.cos(phi), 0.09 * math.sin(phi)]))
        assert not res.clamped
        assert 0.5 < res.q[1] < 2.5
