"""Comparison controller of Fig. 3: finite-time funnel, fractional terms, closed loop."""

import numpy as np

from ppts_teleop.core import planar_robot as pr
from ppts_teleop.core.comparison import (ComparisonConfig, ComparisonController,
                                         FiniteTimePerformance, sig_power)
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.simulator import simulate

import pytest


def test_performance_function_reaches_mu_exactly_at_T_and_stays():
    h = FiniteTimePerformance(4.0, 5.0 / 7.0, 0.001, 1.0)
    assert h.value(0.0) == 4.0
    assert h.value(1.0) == pytest.approx(0.001, abs=1e-15)
    assert h.value(1.7) == 0.001 and h.d1(1.7) == 0.0
    assert h.d1(1.0) == 0.0 and h.d2(1.0) == 0.0    # C2 at T for gamma2 = 5/7 >= 1/2
    ts = np.linspace(0.0, 1.5, 301)
    assert np.all(np.diff([h.value(t) for t in ts]) <= 0.0)
    # the finite-time ODE h' = -c (h - mu)^gamma2, and h' h'' consistent with differences
    c = h.rate_constant()
    for t in (0.1, 0.5, 0.9):
        assert h.d1(t) == pytest.approx(-c * (h.value(t) - 0.001) ** (5.0 / 7.0), rel=1e-12)
        d = 1e-6
        assert h.d1(t) == pytest.approx((h.value(t + d) - h.value(t - d)) / (2 * d), rel=1e-7)
        assert h.d2(t) == pytest.approx((h.d1(t + d) - h.d1(t - d)) / (2 * d), rel=1e-6)
    # started at t0 it is shifted in time
    h2 = FiniteTimePerformance(4.0, 5.0 / 7.0, 0.001, 1.0, t0=0.5)
    assert h2.value(0.5) == 4.0 and h2.value(1.5) == pytest.approx(0.001, abs=1e-15)


def test_sig_power_is_odd_c1_and_complex_step_exact():
    rho, sw = 9.0 / 11.0, 1e-3
    x = np.array([-2.0, -0.3, 0.3, 2.0])
    assert np.allclose(sig_power(x, rho, sw), np.sign(x) * np.abs(x) ** rho, rtol=1e-14)
    assert np.allclose(sig_power(-x, rho, sw), -sig_power(x, rho, sw))
    # value and slope continuous at the switch
    lo, hi = sw * (1 - 1e-9), sw * (1 + 1e-9)
    assert sig_power(lo, rho, sw) == pytest.approx(sig_power(hi, rho, sw), rel=1e-8)
    h = 1e-30
    for v in (0.5 * sw, 2 * sw, -3.0):
        slope = sig_power(v + 1j * h, rho, sw).imag / h
        exact = rho * abs(v) ** (rho - 1) if abs(v) >= sw else (
            (2 - rho) * sw ** (rho - 1) + 2 * (rho - 1) * sw ** (rho - 2) * abs(v))
        assert slope == pytest.approx(exact, rel=1e-12)
    # finite slope at 0 (the singularity of d|x|^rho/dx is removed)
    assert np.isfinite(sig_power(0.0 + 1j * h, rho, sw).imag / h)


def test_config_validation():
    with pytest.raises(ConfigError):
        ComparisonConfig(gamma2=1.2)
    with pytest.raises(ConfigError):
        ComparisonConfig(gamma1=0.0005)
    with pytest.raises(ConfigError):
        ComparisonConfig.from_dict({'K3': 1.0})
    assert ComparisonConfig.from_dict({'K1': 3}).K1 == 3.0


def _run(disturbance, t_end, dt_control=1e-3, dt_plant=1e-4):
    model = pr.planar_model()
    ctl = ComparisonController(model=model)
    plant = Plant(model, dt_plant, disturbance=disturbance)
    plant.reset(pr.X1_0_FIG3, pr.X2_0)
    res = simulate(ctl, plant, pr.paper_reference, None, t_end=t_end, dt_control=dt_control,
                   constraint=pr.fig3_constraint())
    return res, ctl


@pytest.mark.parametrize('seed', [None, 0])
def test_finite_time_convergence_inside_the_funnel_on_the_planar_robot(seed):
    dist = None if seed is None else pr.PaperDisturbance(seed=seed)
    res, ctl = _run(dist, 0.9)
    assert res.diverged_at is None and ctl.funnel_exits == 0
    # |e1_j| < h(t) at every sample, and the funnel (4 rad -> 2.3e-3 rad at 0.9 s) is followed
    assert np.all(np.abs(res.e1) < res.kc[:, None])
    assert res.norm('e1', 0.9) < 1e-4
    assert res.norm('e1', 0.5) < FiniteTimePerformance(4.0, 5 / 7, 1e-3, 1.0).value(0.5)
    # measured: the asymmetric constraint of Fig. 3 (not part of this law) held up to 0.9 s
    assert res.violations == 0


def test_sampled_funnel_breaks_when_it_narrows_below_the_sample_rate():
    # measured: at 1 kHz the barrier stiffness ~1/h^2 outruns the sample once h < ~1.2e-3 rad
    res, ctl = _run(pr.PaperDisturbance(seed=0), 1.3)
    assert res.diverged_at is not None and 0.9 < res.diverged_at < 1.0
    assert ctl.funnel_exits >= 1
