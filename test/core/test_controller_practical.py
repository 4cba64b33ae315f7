"""
The practical PPTS controller on the Section IV.A planar robot (paper disturbance, seeded).

Every closed loop: plant RK4 at 1e-4 s, controller at 1 kHz or 100 Hz with zero-order hold, the
constraint lower < e1 < upper checked at every plant step.  Theorem 1 bounds |z1| (not e1).
"""

import functools
import math
from pathlib import Path

import numpy as np

from ppts_teleop.core.controller_practical import (ControlStep, PracticalConfig,
                                                   PracticalController)
from ppts_teleop.core.errors import ConfigError, InadmissibleSettlingTime
from ppts_teleop.core.planar_robot import (paper_reference, paper_x1d, PaperDisturbance,
                                           planar_model, X1_0, X1_0_FIG3, X2_0)
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.core.simulator import simulate
from ppts_teleop.core.trigger import EventTrigger

import pytest

LIMIT = 3000.0          # N m
EPS = 0.028             # rad, the paper's sqrt(2b/alpha)
PAPER_TRIGGER = (0.4, 50.0)
FLOOR_1KHZ = 1e-4       # rad, the paper's floor: held at 1 kHz with the paper's trigger
FLOOR_100HZ = 1e-3      # rad, held at 100 Hz with TRIGGER_100HZ
TRIGGER_100HZ = (0.02, 2.0)
LOOSE = {'kc': (0.0, 0.0, 5.0), 'delta_kc': ((0.0, 0.0, 0.0),)}   # never forces convergence


@functools.lru_cache(maxsize=None)
def _model():
    return planar_model()


def _run(T=1.0, dt=1e-3, floor=FLOOR_1KHZ, trigger=PAPER_TRIGGER, t_end=None, x10=None,
         seed=0, delay=0, check=False, **kw):
    base = {'T': T, 'eps': EPS, 'a': 5.0, 'kc': (4.6, 4.5, floor),
            'delta_kc': ((0.4, 4.5, floor),), 'dt': dt, 'torque_limit': LIMIT,
            'feedback_delay_steps': delay, 'check_settling_time': check}
    base.update(kw)
    cfg = PracticalConfig.from_dict(base)
    ctl = PracticalController(cfg, _model())
    plant = Plant(_model(), 1e-4, effort_limit=LIMIT, disturbance=PaperDisturbance(seed))
    plant.reset(X1_0 if x10 is None else np.asarray(x10), X2_0)
    trig = EventTrigger(*trigger) if trigger else None
    res = simulate(ctl, plant, paper_reference, trig, t_end=T + 1.0 if t_end is None else t_end,
                   dt_control=dt, constraint=cfg.constraint(), feedback_delay_steps=delay,
                   x1d_fn=paper_x1d)
    return res, ctl, cfg


@functools.lru_cache(maxsize=None)
def _paper_run(T):
    return _run(T=T)


# ------------------------------------------------------------------ configuration
def test_config_from_dict_like_the_remote_node_and_refusals():
    cfg = PracticalConfig.from_dict({'T': 1.0, 'eps': 0.01, 'a': 5.0, 'kc': [4.0, 4.6, 1e-3],
                                     'delta_kc': [[0.1, 4.6, 1e-3]] * 2, 'dt': 1e-3,
                                     'feedback_delay_steps': 1, 'alpha': 0.0})
    assert cfg.alpha is None and cfg.design().alpha == pytest.approx(math.log(2.0))
    assert cfg.constraint().kc(0.0) == pytest.approx(4.001)
    assert cfg.design().b == pytest.approx(math.log(2) * 1e-4 / 2)
    with pytest.raises(ConfigError, match='unknown'):
        PracticalConfig.from_dict({'T': 1.0, 'gains': 3})
    with pytest.raises(ConfigError):
        PracticalConfig.from_dict({'T': 1.0, 'a': 0.1})                  # a <= alpha
    with pytest.raises(ConfigError):
        PracticalConfig.from_dict({'budget1': 0.9, 'budget2': 0.8})      # step 2 not faster
    with pytest.raises(ConfigError):
        PracticalConfig.from_dict({'disturbance_estimate': 'magic'})
    yaml_path = Path(__file__).resolve().parents[2] / 'config' / 'controller_practical.yaml'
    from_file = PracticalConfig.from_yaml(yaml_path)
    assert from_file == PracticalConfig()                 # the YAML documents the defaults


def test_teleop_default_works_with_the_scara_model():
    model = RobotModel.from_urdf(urdf_path('scara_2dof'))
    cfg = PracticalConfig.teleop_default()
    ctl = PracticalController(cfg, model)                 # default torque limit from the URDF
    assert np.array_equal(ctl.torque_limit, model.effort_limit)
    assert ctl.min_settling_time() <= cfg.T
    plant = Plant(model, 1e-4, effort_limit=ctl.torque_limit)
    q0 = np.array([0.3, 0.8])
    plant.reset(q0 + [0.05, -0.04], np.zeros(2))

    def ref(t):
        s, c = math.sin(2 * t), math.cos(2 * t)
        return type(paper_reference(0.0))(q0 + 0.2 * np.array([s, -s]),
                                          0.4 * np.array([c, -c]), -0.8 * np.array([s, -s]))

    res = simulate(ctl, plant, ref, EventTrigger([0.05, 0.05], [0.2, 0.1]), t_end=2.0,
                   dt_control=1e-3, constraint=cfg.constraint(), feedback_delay_steps=1)
    assert res.diverged_at is None and res.violations == 0
    assert res.max_norm_after('z1', cfg.T) <= cfg.eps
    assert np.all(np.abs(res.u) <= ctl.torque_limit + 1e-9)
    assert res.events_share() < 1.0


def test_inadmissible_settling_time_is_refused_with_a_reason():
    cfg = PracticalConfig.planar_paper(T=0.2)
    with pytest.raises(InadmissibleSettlingTime, match='below the admissible'):
        PracticalController(cfg, _model())
    ctl = PracticalController(PracticalConfig.planar_paper(T=0.6, check_settling_time=False),
                              _model())
    t_min = ctl.check_start(X1_0, X2_0, paper_reference(0.0))
    assert 0.3 < t_min <= 0.6                             # the paper's T = 0.6 s is admissible
    low = PracticalController(PracticalConfig.planar_paper(T=0.3, check_settling_time=False),
                              _model())
    with pytest.raises(InadmissibleSettlingTime):
        low.check_start(X1_0, X2_0, paper_reference(0.0))
    with pytest.raises(InadmissibleSettlingTime, match='barrier'):
        low.check_start(X1_0 + 3.0, X2_0, paper_reference(0.0))


def test_exact_derivative_of_the_virtual_control():
    """varpi_2 = d upsilon1/dt along (t, x1 + x2 dt): complex step vs a central difference."""
    ctl = PracticalController(PracticalConfig.planar_paper(check_settling_time=False), _model())
    rng = np.random.default_rng(2)
    for t in [0.05, 0.4, 0.99, 1.3]:
        ref = paper_reference(t)
        x1 = ref.x1d + rng.normal(0, 0.2 * math.exp(-4.5 * t), 2) - 0.4 * math.exp(-4.5 * t)
        x2 = ref.dx1d + rng.normal(0, 0.5, 2)
        u, ud = ctl.virtual_control(t, x1, x2, ref)
        h = 1e-6
        up, _ = ctl.virtual_control(t + h, x1 + h * x2, x2, paper_reference(t + h))
        um, _ = ctl.virtual_control(t - h, x1 - h * x2, x2, paper_reference(t - h))
        fd = (up - um) / (2 * h)
        assert np.allclose(ud, fd, rtol=1e-4, atol=1e-4 * (1 + np.abs(fd).max()))


# ------------------------------------------------------------------ the paper's runs at 1 kHz
@pytest.mark.parametrize('T', [0.6, 1.0, 1.5])
def test_paper_case_1khz(T):
    res, ctl, cfg = _paper_run(T)
    assert res.diverged_at is None
    assert res.violations == 0 and res.min_margin > 0.0       # every plant step inside
    assert res.norm('z1', T) <= EPS                           # Theorem 1: |z1(T)| <= sqrt(2b/a)
    assert res.max_norm_after('z1', T) <= EPS                 # ... and stays there
    assert np.all(np.abs(res.u) <= LIMIT + 1e-9)
    assert res.events_share() < 1.0                           # fewer commands than steps
    # e1 is not what the theorem bounds: with z1 -> 0, e1 -> -delta_kc
    d_T = cfg.constraint().delta_kc(T)
    assert res.norm('e1', T) == pytest.approx(np.linalg.norm(d_T), rel=0.05, abs=2e-4)


def test_paper_case_trigger_and_between_events():
    res, _, _ = _paper_run(1.0)
    beta, gamma = PAPER_TRIGGER
    gap = np.abs(res.tau - res.u)
    assert np.all(gap[~res.fired] < beta * np.abs(res.u[~res.fired]) + gamma)
    held = ~res.fired[1:]
    assert np.array_equal(res.u[1:][held], res.u[:-1][held])  # u changes only at events


# ------------------------------------------------------------------ what T does
def _t_min(x10):
    ctl = PracticalController(PracticalConfig.planar_paper(check_settling_time=False, **LOOSE),
                              _model())
    return ctl.start_margin(x10, X2_0, paper_reference(0.0))[2]


@pytest.mark.parametrize('x10', [X1_0, X1_0_FIG3], ids=['x0_paper', 'x0_fig3'])
def test_loose_constraint_every_admissible_T_reaches_the_eps_ball(x10):
    t_min = _t_min(x10)
    for T in (t_min, 0.5 * (t_min + 1.0), 1.0, 1.5):
        res, ctl, cfg = _run(T=T, x10=x10, t_end=T + 0.2, check=False, **LOOSE)
        ctl.check_start(x10, X2_0, paper_reference(0.0))          # admissible
        assert res.violations == 0 and res.diverged_at is None
        assert res.max_norm_after('z1', T) <= EPS, T
        assert np.all(np.abs(res.u) <= LIMIT + 1e-9)


# ------------------------------------------------------------------ 100 Hz
def test_100hz_at_its_floor():
    res, ctl, _ = _run(T=1.0, dt=1e-2, floor=FLOOR_100HZ, trigger=TRIGGER_100HZ, t_end=3.0)
    assert res.diverged_at is None and res.violations == 0
    assert res.norm('z1', 1.0) <= EPS and res.max_norm_after('z1', 1.0) <= EPS
    assert np.all(np.abs(res.u) <= LIMIT + 1e-9)
    assert res.events_share() < 1.0


def test_100hz_with_the_paper_trigger_needs_a_higher_floor():
    """With beta = 0.4, gamma = 50 N m at 100 Hz: 5e-2 rad holds, |z1| after T then exceeds eps."""
    res, _, _ = _run(T=1.0, dt=1e-2, floor=5e-2, trigger=PAPER_TRIGGER, t_end=3.0)
    assert res.violations == 0 and res.events_share() < 1.0
    bad, _, _ = _run(T=1.0, dt=1e-2, floor=3e-2, trigger=PAPER_TRIGGER, t_end=3.0)
    assert bad.violations > 0


# ------------------------------------------------------------------ departures switched off
def _broken(res):
    return res.violations > 0 or res.diverged_at is not None


def test_departure_known_input_gain_off_breaks_the_transient():
    res, _, _ = _run(t_end=0.6, known_input_gain=False)
    assert _broken(res) and res.first_violation_t < 0.5


def test_departure_velocity_shaping_off_breaks_the_transient():
    res, ctl, _ = _run(t_end=0.6, velocity_shaping=False)
    assert _broken(res) and res.first_violation_t < 0.5
    assert res.saturation_share(LIMIT) > 0.1


def test_departure_model_based_off_loses_the_100hz_floor():
    res, _, _ = _run(dt=1e-2, floor=FLOOR_100HZ, trigger=None, t_end=1.5, model_based=False)
    assert _broken(res)


def test_departure_gain_budget_off_loses_the_100hz_floor():
    res, _, _ = _run(dt=1e-2, floor=FLOOR_100HZ, trigger=None, t_end=1.5, gain_budget=False)
    assert _broken(res)


def test_departure_conditional_adaptation_off_winds_up():
    res, _, _ = _run(dt=1e-2, floor=FLOOR_100HZ, trigger=None, t_end=1.5,
                     conditional_adaptation=False)
    assert _broken(res)


def test_departure_disturbance_estimate_off_loses_the_100hz_floor():
    res, _, _ = _run(dt=1e-2, floor=FLOOR_100HZ, trigger=None, t_end=3.0,
                     disturbance_estimate='off')
    assert _broken(res)


def test_departure_delay_compensation_off_with_one_sample_of_delay():
    """One sample of feedback delay (the DDS hop): the predictor holds even the 1e-4 floor."""
    good, _, _ = _run(floor=FLOOR_1KHZ, delay=1, t_end=2.5)
    assert not _broken(good) and good.max_norm_after('z1', 1.0) <= EPS
    for mode in ('none', 'derate'):
        bad, _, _ = _run(floor=1e-3, delay=1, t_end=2.5, delay_compensation=mode)
        assert _broken(bad), mode


def test_departure_exact_derivative_off_eats_the_margin():
    """At 1 kHz the backward difference of upsilon1 only costs margin (no break measured)."""
    good, _, _ = _paper_run(1.0)
    bad, _, _ = _run(T=1.0, exact_derivative=False)
    assert bad.max_norm_after('z1', 1.5) > 1.2 * good.max_norm_after('z1', 1.5)


def test_control_step_fields():
    ctl = PracticalController(PracticalConfig.planar_paper(check_settling_time=False), _model())
    ctl.reset(0.0)
    st = ctl.step(0.0, X1_0, X2_0, paper_reference(0.0))
    assert isinstance(st, ControlStep)
    assert np.allclose(st.e1, [2.0, -2.8]) and np.allclose(st.z1, st.e1 + st.delta_kc)
    assert st.kc == pytest.approx(4.6001) and np.allclose(st.upper - st.lower, 2 * st.kc)
    assert st.rho == pytest.approx(5.0 + 2 * math.log(2) / (1 + 0.05 ** 2))  # sigma(0) = 1
    assert st.sigma == pytest.approx(1.0) and np.all(np.abs(st.tau) <= LIMIT)
