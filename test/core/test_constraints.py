"""Tests of ExpDecay, the bias transformation (Remark 7) and the EBLF (eqs. 13-14)."""

import math

import numpy as np

from ppts_teleop.core.constraints import BiasTransformation, ExpDecay
from ppts_teleop.core.eblf import eblf, xi1
from ppts_teleop.core.errors import ConfigError, DomainError
from ppts_teleop.core.planar_robot import paper_constraint

import pytest


def test_expdecay_derivatives():
    f = ExpDecay(4.6, 4.5, 1e-4)
    assert f.value(0.0) == pytest.approx(4.6001)
    for t in [0.0, 0.3, 1.0]:
        h = 1e-5
        assert f.d1(t) == pytest.approx((f.value(t + h) - f.value(t - h)) / (2 * h), rel=1e-6)
        assert f.d2(t) == pytest.approx((f.d1(t + h) - f.d1(t - h)) / (2 * h), rel=1e-6)
        assert f.d3(t) == pytest.approx((f.d2(t + h) - f.d2(t - h)) / (2 * h), rel=1e-6)
        assert f.all(t) == pytest.approx((f.value(t), f.d1(t), f.d2(t), f.d3(t)))
    assert ExpDecay.from_any({'amplitude': 1, 'rate': 2, 'floor': 3}) == ExpDecay(1, 2, 3)
    assert ExpDecay.from_any([1, 2, 3]) == ExpDecay(1, 2, 3)
    with pytest.raises(ConfigError):
        ExpDecay(1.0, -1.0, 0.0)


def test_bias_transformation_maps_back_exactly():
    bt = paper_constraint()
    rng = np.random.default_rng(3)
    for t in [0.0, 0.4, 1.3]:
        e1 = rng.normal(size=2)
        z1 = bt.z1(t, e1)
        assert np.array_equal(bt.e1(t, z1), z1 - bt.delta_kc(t))
        assert np.allclose(bt.e1(t, z1), e1, rtol=0, atol=1e-15)
        lo, up = bt.bounds(t)
        kc = bt.kc(t)
        assert np.allclose(up - lo, 2 * kc) and np.allclose(-(up + lo) / 2, bt.delta_kc(t))


def test_from_bounds_asymmetric_and_symmetric():
    lo = [ExpDecay(-2.0, 3.0, -0.01), ExpDecay(-1.0, 3.0, -0.02)]
    up = [ExpDecay(1.0, 3.0, 0.01), ExpDecay(1.0, 3.0, 0.02)]
    bt = BiasTransformation.from_bounds(lo, up)
    t = 0.2
    half = [(u.value(t) - lw.value(t)) / 2 for lw, u in zip(lo, up)]
    assert bt.kc(t) == pytest.approx(min(half))
    assert bt.delta_kc(t) == pytest.approx([-(u.value(t) + lw.value(t)) / 2
                                            for lw, u in zip(lo, up)])
    # |z1| < kc implies the user's bounds
    z = np.array([0.7, -0.7]) * bt.kc(t) / math.sqrt(0.98)
    e1 = bt.e1(t, z * 0.999)
    blo, bup = bt.bounds(t)
    assert np.all(blo < e1) and np.all(e1 < bup)
    sym = BiasTransformation.from_bounds([ExpDecay(-1.0, 2.0, -0.1)] * 2,
                                         [ExpDecay(1.0, 2.0, 0.1)] * 2)
    for t in [0.0, 0.5, 3.0]:
        assert np.all(sym.delta_kc(t) == 0.0) and np.all(sym.delta_kc_d1(t) == 0.0)


def test_paper_bounds_values():
    bt = paper_constraint()
    lo, up = bt.bounds(0.0)
    assert up == pytest.approx([4.2, 4.2]) and lo == pytest.approx([-5.0002, -5.0002])
    lo, up = bt.bounds(10.0)
    assert up == pytest.approx([0.0, 0.0], abs=1e-12) and lo == pytest.approx([-2e-4] * 2)


def test_eblf_and_xi1():
    kc = 2.0
    z = np.array([0.0, 0.0])
    assert eblf(z, kc) == 0.0 and xi1(z, kc) == pytest.approx(1.0)
    z = np.array([0.3, -0.4])
    zz = 0.25
    assert eblf(z, kc) == pytest.approx(0.5 * 4 * (math.exp(zz / (4 - zz)) - 1))
    assert eblf(z, kc) >= zz / 2                       # V_E >= |z1|^2 / 2
    assert xi1(z, kc) == pytest.approx(16 * math.exp(zz / 3.75) / 3.75 ** 2)
    # xi1 is the gradient factor: dV_E/dz1 = xi1 z1 at fixed kc
    h = 1e-7
    g = (eblf(z + [h, 0], kc) - eblf(z - [h, 0], kc)) / (2 * h)
    assert g == pytest.approx(xi1(z, kc) * z[0], rel=1e-6)
    with pytest.raises(DomainError):
        eblf(np.array([2.0, 0.0]), kc)
    with pytest.raises(DomainError):
        xi1(np.array([1.5, 1.5]), kc)
