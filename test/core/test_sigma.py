"""Tests of sigma(t) (eq. 2, Remark 3), the damped reciprocal and Theorem 1's comparison system."""

import math

import numpy as np

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.sigma import comparison_solution, damped_reciprocal, LN2, PPTSDesign, Sigma

import pytest


@pytest.mark.parametrize('T', [0.3, 0.6, 1.0, 1.5])
def test_sigma_remark3_properties(T):
    s = Sigma(T, LN2 / T, t0=0.2)
    ts = np.linspace(0.2, s.t_T - 1e-9, 2001)
    vals = np.array([s.value(t) for t in ts])
    assert np.all(vals > 0.0)                      # i) positive
    assert np.all(np.diff(vals) < 0.0)             # i) decreasing
    assert s.value(s.t_T - 1e-9) < 1e-8            # ii) -> 0 at t_T
    assert vals[0] == pytest.approx(1.0)           # alpha = ln2/T gives sigma(t0) = 1
    x = np.array([1e-3, 1e-6, 1e-9])
    assert np.all(np.abs(x * np.log(x)) < [7e-3, 1.4e-5, 2.1e-8])  # iii) sigma ln sigma -> 0
    assert s.value(s.t_T) == 1.0 and s.value(s.t_T + 1.0) == pytest.approx(math.exp(LN2 / T))


def test_sigma_rate_matches_finite_difference_and_right_derivative():
    s = Sigma(1.0, 0.5)
    for t in [0.0, 0.3, 0.9, 1.2, 2.0]:
        h = 1e-6
        fd = (s.value(t + h) - s.value(t - h)) / (2 * h)
        assert s.rate(t) == pytest.approx(fd, rel=1e-6)
    assert s.rate(1.0) == pytest.approx(0.5)       # right derivative at t_T
    assert s.rate(1.0 - 1e-12) == pytest.approx(-0.5)


def test_damped_reciprocal_and_rho():
    assert damped_reciprocal(2.0, 1e-3) == pytest.approx(0.5, rel=1e-6)
    assert damped_reciprocal(0.0, 0.1) == 0.0
    assert damped_reciprocal(1e-4, 0.1) == pytest.approx(1e-4 / 0.01, rel=1e-5)
    x = np.array([1.0, 0.01])
    assert np.allclose(damped_reciprocal(x, 0.1), x / (x * x + 0.01))
    d = PPTSDesign.from_spec(1.0, 0.028, 5.0)
    assert d.rho(1.5) == pytest.approx(5.0 + d.alpha)    # |sigma'|/sigma = alpha after t_T
    # the damped reciprocal keeps rho bounded at t_T; the plain one does not
    peak = max(d.rho(t, 0.05) for t in np.linspace(0.9, 1.1, 4001))
    assert peak < 5.0 + d.alpha * 1.1 / (2 * 0.05)
    assert d.rho(1.0 - 1e-7) > 1e5


def test_design_rule_and_refusals():
    d = PPTSDesign.from_spec(0.6, 0.028, 5.0)
    assert d.alpha == pytest.approx(LN2 / 0.6)
    assert math.sqrt(2 * d.b / d.alpha) == pytest.approx(0.028)
    with pytest.raises(ConfigError):
        PPTSDesign.from_spec(1.0, 0.028, 5.0, alpha=0.8)     # alpha > ln2/T
    with pytest.raises(ConfigError):
        PPTSDesign.from_spec(1.0, 0.028, 0.5)                 # a <= alpha
    with pytest.raises(ConfigError):
        PPTSDesign.from_spec(-1.0, 0.028, 5.0)
    with pytest.raises(ConfigError):
        PPTSDesign.from_spec(1.0, 0.0, 5.0)


@pytest.mark.parametrize('T,a,V0', [(0.6, 5.0, 10.0), (1.0, 1.0, 0.5), (1.5, 5.0, 100.0),
                                    (1.0, 20.0, 3.0)])
@pytest.mark.parametrize('c_share', [0.0, 0.5, 0.99])
def test_theorem1_comparison_system(T, a, V0, c_share):
    """
    V' = -(a + |sigma'|/sigma) V + b/sigma + c with c = c_share * b < b (Theorem 1: b > c).

    c enters as a constant additive term on the right-hand side.  The exact solution reaches
    V(t_T) = b/alpha in the limit (the 1/sigma terms dominate as sigma -> 0), so the grid value
    at t_T carries an O(dt) discretisation excess; it must shrink with dt.  Before t_T, V obeys
    eq. (41) and after t_T V < b/alpha (eq. 7).
    """
    d = PPTSDesign.from_spec(T, 0.05, a)
    c = c_share * d.b
    bound = d.b / d.alpha
    excess = []
    for dt in (4e-5, 2e-5):
        ts, V = comparison_solution(d, V0, c=c, t_end=T + 1.0, dt=dt)
        k = int(np.searchsorted(ts, T - 1e-12))
        excess.append(V[k] / bound - 1.0)
        assert V[k] <= bound * (1 + 5e-3)
        assert np.all(V[k + int(0.01 / dt):] < bound)
        assert np.all(V > 0)
        sig = d.sigma()
        pre = ts[:k]
        eq41 = np.array([sig.value(t) * math.exp(-a * t) * V0 / sig.value(0.0)
                         + math.exp(-a * (t - T)) * (sig.value(t) + 1) * bound for t in pre])
        assert np.all(V[:k] <= eq41 * (1 + 1e-9))
    assert excess[1] <= max(0.6 * excess[0], 1e-9)
