"""The printed controller (mode ``paper``): exact varpi2, readings, and its measured divergence."""

from decimal import Decimal, localcontext

import numpy as np

from ppts_teleop.core import planar_robot as pr
from ppts_teleop.core.controller_paper import (directional_derivative, PaperConfig,
                                               PaperController, Step1Signals, upsilon1_bar,
                                               VARPI_GROUPS)
from ppts_teleop.core.eblf import xi1
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.simulator import simulate
from ppts_teleop.core.trigger import EventTrigger

import pytest


def _state(offset, seed=3):
    """Return the inputs of upsilon1_bar and their rates at t = 0.3 s of the T = 0.6 s run."""
    rng = np.random.default_rng(seed)
    cfg = PaperConfig(T=0.6)
    ctl = PaperController(cfg)
    t = 0.3
    bt = cfg.constraint()
    kc, dkc, ddkc = bt.kc_all(t)
    delta, d_delta, dd_delta = bt.delta_all(t)
    sg, rho, drho, sinv, dsinv = ctl._time_signals(t)
    ref = pr.paper_reference(t)
    x1 = ref.x1d - delta + offset                       # z1 = offset
    values = {'x1': x1, 'x1d': ref.x1d, 'dx1d': ref.dx1d, 'delta': delta, 'd_delta': d_delta,
              'kc': kc, 'dkc': dkc, 'rho': rho, 'sinv': sinv, 'a1_hat': 1.3,
              'theta1_hat': 0.2 * rng.standard_normal((2, 4))}
    rates = {'x1': rng.standard_normal(2), 'x1d': ref.dx1d, 'dx1d': ref.ddx1d, 'delta': d_delta,
             'd_delta': dd_delta, 'kc': dkc, 'dkc': ddkc, 'rho': drho, 'sinv': dsinv,
             'a1_hat': 40.0, 'theta1_hat': rng.standard_normal((2, 4))}
    return cfg, values, rates


def _decimal_reference(cfg, values, rates, h='1e-24'):
    """Central difference of upsilon1_bar in 60-digit Decimal arithmetic (error ~1e-48)."""
    def dec(v):
        if np.ndim(v) == 0:
            return Decimal(float(v))
        return np.vectorize(lambda x: Decimal(float(x)), otypes=[object])(np.asarray(v))

    with localcontext() as ctx:
        ctx.prec = 60
        hd = Decimal(h)
        consts = tuple(Decimal(x) for x in (cfg.eps1, cfg.iota1, cfg.b))

        def f(sign):
            arg = {k: dec(v) + sign * hd * dec(rates[k]) for k, v in values.items()}
            x1 = arg.pop('x1')
            ubar, _ = upsilon1_bar(x1, Step1Signals(**arg), consts,
                                   lambda x: x.sqrt(), lambda x: x.exp())
            return ubar

        d = (f(1) - f(-1)) / (2 * hd)
        return np.array([float(x) for x in d])


@pytest.mark.parametrize('offset', [np.array([0.3, -0.2]), np.array([2e-6, -1e-6])])
def test_varpi2_by_complex_step_equals_high_precision_derivative(offset):
    cfg, values, rates = _state(offset)
    consts = (cfg.eps1, cfg.iota1, cfg.b)
    cs = directional_derivative(values, rates, consts, cfg.complex_step)
    ref = _decimal_reference(cfg, values, rates)
    assert np.allclose(cs, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    # the groups add up to the whole derivative (it is linear in the rates)
    parts = sum(directional_derivative(values, rates, consts, cfg.complex_step, keys)
                for g, keys in VARPI_GROUPS.items() if g != 'all')
    assert np.allclose(parts, cs, rtol=1e-9)


def test_small_finite_differences_fail_near_z1_zero():
    # upsilon1_bar is almost a step across z1 = 0 (eps1 = 1e-5): a 1e-6 difference is useless
    cfg, values, rates = _state(np.array([2e-6, -1e-6]))
    consts = (cfg.eps1, cfg.iota1, cfg.b)
    ref = _decimal_reference(cfg, values, rates)

    def f(sign, h):
        arg = {k: v + sign * h * rates[k] for k, v in values.items()}
        x1 = arg.pop('x1')
        return upsilon1_bar(x1, Step1Signals(**arg), consts, np.sqrt, np.exp)[0]

    fd = (f(1, 1e-6) - f(-1, 1e-6)) / 2e-6
    assert np.max(np.abs(fd - ref)) > 0.25 * np.max(np.abs(ref))  # measured: 49 %


def test_upsilon1_bar_uses_the_eblf_gain_of_eq_14():
    cfg, values, rates = _state(np.array([0.5, -0.4]))
    arg = dict(values)
    x1 = arg.pop('x1')
    _, parts = upsilon1_bar(x1, Step1Signals(**arg), (cfg.eps1, cfg.iota1, cfg.b),
                            np.sqrt, np.exp)
    assert parts['xi1'] == pytest.approx(xi1(parts['z1'], values['kc']), rel=1e-12)
    # R5: f1 = 0, so the b1 block of psi1 is identically zero
    assert np.all(parts['psi1'][:2] == 0.0)


def test_rho_with_damped_reciprocal_stays_between_a_and_its_peak():
    cfg = PaperConfig(T=0.6)
    ctl = PaperController(cfg)
    ts = np.linspace(0.0, 1.6, 1601)
    rho = np.array([ctl._time_signals(t)[1] for t in ts])
    # |sigma'| sigma/(sigma^2 + iota^2) <= alpha (1 + sigma) / (2 iota) before t_T
    assert rho.min() >= cfg.a
    assert rho.max() <= cfg.a + cfg.alpha * (1 + 0.17) / (2 * cfg.iota_sigma)
    # the analytic rho' agrees with a central difference away from t_T
    for t in (0.2, 0.5, 1.0):
        h = 1e-6
        fd = (ctl._time_signals(t + h)[1] - ctl._time_signals(t - h)[1]) / (2 * h)
        assert ctl._time_signals(t)[2] == pytest.approx(fd, rel=1e-6)


def _run(T=0.6, dt_control=1e-3, dt_plant=1e-4, t_end=0.05, trigger=True, **cfg):
    ctl = PaperController(PaperConfig(T=T, **cfg))
    ctl.record_terms = True
    plant = Plant(pr.planar_model(), dt_plant, disturbance=pr.PaperDisturbance(seed=0))
    plant.reset(pr.X1_0, pr.X2_0)
    log = []

    def on_step(k, t, st, u):
        log.append(dict(ctl.last))

    trig = EventTrigger([0.4, 0.4], [50.0, 50.0]) if trigger else None
    res = simulate(ctl, plant, pr.paper_reference, trig, t_end=t_end, dt_control=dt_control,
                   constraint=pr.paper_constraint(), on_step=on_step)
    return res, ctl, log


@pytest.mark.parametrize('T', [0.6, 1.0, 1.5])
def test_printed_controller_diverges_within_milliseconds_at_1khz(T):
    res, ctl, _ = _run(T)
    # measured: |u| passes 1e9 N m at t = 3 ms for every T (plant 1e-4 s, controller 1 kHz)
    assert res.diverged_at is not None and res.diverged_at <= 0.005
    assert np.max(np.abs(res.u[-1])) > 1e9
    assert ctl.failure is None            # z1 was still inside the barrier: torque blew up first
    assert res.violations == 0


def test_divergence_mechanism_estimate_term_of_varpi2_and_step2_gain():
    res, ctl, log = _run(0.6, t_end=0.002)
    first = log[0]
    terms = {g: np.linalg.norm(v) for g, v in first['varpi2_terms'].items()}
    # at t = 0 the a1_hat' term of varpi2 dominates every other source by > 5x
    others = max(v for g, v in terms.items() if g != 'a1_hat')
    assert terms['a1_hat'] > 1e4 and terms['a1_hat'] > 5.0 * others
    assert first['a1_dot'] > 500.0
    # a2_hat jumps from 1 to > 100 in one sample and the step-2 linear gain exceeds 1e12
    assert log[1]['a2_hat'] > 100.0
    assert log[1]['gain_step2'] > 1e12


def test_finer_sampling_only_delays_the_divergence():
    res, _, _ = _run(0.6, dt_control=1e-4, dt_plant=1e-5, t_end=0.02)
    assert res.diverged_at is not None and 0.003 < res.diverged_at < 0.02


def test_without_the_x2_term_z1_leaves_the_barrier():
    res, ctl, _ = _run(0.6, t_end=0.05, varpi_includes_x2=False)
    assert res.diverged_at is not None and res.diverged_at <= 0.01
    assert ctl.failure is not None and 'EBLF' in ctl.failure[1]


def test_config_validation():
    with pytest.raises(ConfigError):
        PaperConfig(T=3.0)  # alpha = 0.25 > ln2 / 3
    with pytest.raises(ConfigError):
        PaperConfig.from_dict({'T': 1.0, 'gain': 2.0})
    with pytest.raises(ConfigError):
        PaperConfig(eps1=0.0)
    cfg = PaperConfig.from_dict({'T': 1, 'kc': {'amplitude': 3.6, 'rate': 4.7, 'floor': 1e-4}})
    assert cfg.T == 1.0 and cfg.kc == (3.6, 4.7, 1e-4)
    assert cfg.constraint().kc(0.0) == pytest.approx(3.6001)
    one = PaperConfig.from_dict({'delta_kc': [0.5, 4.0, 1e-4]})
    assert one.delta_kc == ((0.5, 4.0, 1e-4), (0.5, 4.0, 1e-4))
    with pytest.raises(ConfigError):
        PaperConfig.from_dict({'delta_kc': [[0.5, 4.0, 1e-4]] * 3})


def test_control_step_carries_the_transformation_of_remark_7():
    ctl = PaperController(PaperConfig(T=1.0))
    ctl.reset(0.0)
    ref = pr.paper_reference(0.0)
    st = ctl.step(0.0, pr.X1_0, pr.X2_0, ref)
    bt = pr.paper_constraint()
    assert np.allclose(st.e1, pr.X1_0 - ref.x1d)
    assert np.allclose(st.z1, st.e1 + bt.delta_kc(0.0))
    assert st.kc == pytest.approx(bt.kc(0.0))
    lo, up = bt.bounds(0.0)
    assert np.allclose(st.lower, lo) and np.allclose(st.upper, up)
    assert st.sigma == pytest.approx(np.exp(0.25) - 1.0)
    assert np.all(np.isfinite(st.tau)) and ctl.failure is None
