"""Tests of the relative-threshold event trigger (eqs. 9-11)."""

import numpy as np

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.trigger import DynamicEventTrigger, EventTrigger, make_trigger
from ppts_teleop.core.trigger_static import EVENT_HISTORY

import pytest


def test_trigger_holds_between_events_and_bounds_the_gap():
    rng = np.random.default_rng(7)
    beta, gamma = np.array([0.4, 0.1]), np.array([50.0, 5.0])
    trig = EventTrigger(beta, gamma)
    dt = 1e-3
    prev_u = None
    for k in range(3000):
        t = k * dt
        tau = np.array([300 * np.sin(3 * t), 40 * np.cos(7 * t)]) + rng.normal(0, 2, 2)
        u, fired = trig.update(t, tau)
        if k == 0:
            assert fired.all() and np.array_equal(u, tau)
        else:
            assert np.array_equal(u[~fired], prev_u[~fired])        # eq. 9: held
            assert np.array_equal(u[fired], tau[fired])             # updated to tau(t_k)
            gap = np.abs(tau - u)
            assert np.all(gap < beta * np.abs(u) + gamma)           # eq. 11
        prev_u = u.copy()
    st = trig.stats()
    assert st['samples'] == 3000
    assert all(c == len(ts) for c, ts in zip(st['counts'], trig.event_times))
    assert all(m >= dt - 1e-12 for m in st['min_inter_event'])        # >= one control period
    assert 0 < st['event_share'] < 1
    assert st['counts'][0] < st['counts'][1]                          # looser channel fires less


def test_a_long_run_keeps_a_bounded_history_and_counts_every_event():
    # A live remote fires for hours: the event times kept for the median are the last
    # EVENT_HISTORY; the counts and the minimum inter-event time still cover every event.
    trig = EventTrigger(0.0, 0.0, n=2)            # periodic: every change fires
    times = [0.0, 1e-4] + [1e-4 + 1e-3 * k for k in range(1, EVENT_HISTORY + 500)]
    for k, t in enumerate(times):
        trig.update(t, np.array([k, -k], dtype=float))
    st = trig.stats()
    assert st['counts'] == [len(times)] * 2 and st['any_events'] == len(times)
    assert all(len(kept) == EVENT_HISTORY for kept in trig.event_times)
    assert list(trig.event_times[0]) == times[-EVENT_HISTORY:]
    assert st['min_inter_event'] == [1e-4 - 0.0] * 2        # the first gap, no longer kept
    assert st['median_inter_event'] == pytest.approx([1e-3] * 2, rel=1e-9)


def test_trigger_zero_threshold_fires_on_every_change_and_reset():
    trig = EventTrigger(0.0, 0.0, n=2)
    for k in range(5):
        _, fired = trig.update(k * 1e-3, np.array([k, -k], dtype=float))
        assert fired.all()
    _, fired = trig.update(0.005, np.array([4.0, -4.0]))
    assert fired.all()                                    # |tau-u| >= 0 always fires
    trig.reset()
    assert trig.samples == 0 and np.all(trig.counts == 0)
    with pytest.raises(ConfigError):
        EventTrigger(-0.1, 1.0)


# ----------------------------------------------------------------------------- dynamic trigger

def _noisy_torques(rng, k, dt=1e-3):
    t = k * dt
    return np.array([300 * np.sin(3 * t), 40 * np.cos(7 * t)]) + rng.normal(0, 4, 2)


@pytest.mark.parametrize('lam', [5.0, 50.0, 400.0])
def test_dynamic_eta_stays_nonnegative_and_the_implied_static_bound_holds(lam):
    rng = np.random.default_rng(3)
    dt = 1e-3
    theta = np.expm1(lam * dt) / lam            # the smallest theta the sampled rule admits
    beta, gamma, eta_max = np.array([0.1, 0.05]), np.array([5.0, 2.0]), 0.02
    trig = make_trigger('dynamic', beta, gamma, lam, theta, eta_max, n=2, dt=dt)
    gamma_bar = gamma + eta_max / theta
    assert np.allclose(trig.gap_gamma, gamma_bar)
    prev_u, last_event = None, None
    for k in range(4000):
        tau = _noisy_torques(rng, k)
        u, fired = trig.update(k * dt, tau)
        assert np.all(trig.eta >= 0.0) and np.all(trig.eta <= eta_max + 1e-15)
        if k == 0:
            assert fired.all()
            prev_u = u.copy()
            continue
        if fired.any():
            assert fired.all() and np.array_equal(u, tau)          # every channel refreshed
            seen = beta * np.abs(prev_u) + gamma - np.abs(tau - prev_u)
            assert np.any(trig.eta + theta * seen <= 0.0)           # Girard's condition held
            assert last_event is None or k - last_event >= 1       # >= one period apart
            last_event = k
        else:
            assert np.array_equal(u, prev_u)                        # eq. 9: held
            gap = np.abs(tau - u)
            assert np.all(gap < beta * np.abs(u) + gamma_bar)       # eq. 11 with gamma'
            # Girard's rule: eta(t_k) + theta * margin > 0 on every channel, no event
            assert np.all(trig.eta + theta * (beta * np.abs(u) + gamma - gap) > 0.0)
        prev_u = u.copy()
    assert trig.eta_clips == 0                                      # never needed the clip
    st = trig.stats()
    assert all(m >= dt - 1e-12 for m in st['min_inter_event'])
    static = EventTrigger(beta, gamma)
    rng = np.random.default_rng(3)
    for k in range(4000):
        static.update(k * dt, _noisy_torques(rng, k))
    assert trig.any_events < static.any_events                     # the credit eta is used


def test_dynamic_with_no_credit_is_the_static_rule_and_parameters_are_checked():
    rng = np.random.default_rng(11)
    dyn = DynamicEventTrigger([0.1, 0.1], [3.0, 1.0], 50.0, 0.0011, 0.0, refresh_all=False)
    static = EventTrigger([0.1, 0.1], [3.0, 1.0])
    for k in range(2000):
        tau = _noisy_torques(rng, k)
        u1, f1 = dyn.update(k * 1e-3, tau)
        u2, f2 = static.update(k * 1e-3, tau)
        assert np.array_equal(f1, f2) and np.array_equal(u1, u2)
    assert np.all(dyn.eta == 0.0)
    with pytest.raises(ConfigError):
        DynamicEventTrigger(0.1, 1.0, 50.0, 0.0009, 0.01, dt=1e-3)   # theta < (e^{lam dt}-1)/lam
    for bad in ((0.0, 0.01, 0.1), (50.0, 0.0, 0.1), (50.0, 0.01, -1.0), (50.0, 0.01, np.inf)):
        with pytest.raises(ConfigError):
            DynamicEventTrigger(0.1, 1.0, *bad)
    with pytest.raises(ConfigError):
        make_trigger('sometimes', 0.1, 1.0)
    with pytest.raises(ConfigError):
        make_trigger('dynamic', 0.1, 1.0, 50.0, None, 0.01)          # theta missing
    periodic = make_trigger('periodic', 0.4, 50.0, n=2)
    for k in range(10):
        _, fired = periodic.update(k * 1e-3, np.array([1.0, 1.0]))   # no change: still fires
        assert fired.all()


def _closed_loop(trigger, budgets=None, T=1.0):
    from ppts_teleop.core.constraints import BiasTransformation, ExpDecay
    from ppts_teleop.core.controller_practical import PracticalConfig, PracticalController
    from ppts_teleop.core import planar_robot as pr
    from ppts_teleop.core.plant import Plant
    from ppts_teleop.core.simulator import simulate

    kc, delta = (4.6, 4.5, 1e-4), (0.4, 4.5, 1e-4)
    spec = {'T': T, 'kc': kc, 'delta_kc': (delta, delta), 'check_settling_time': False}
    if budgets:
        spec['budget1'], spec['budget2'] = budgets
    cfg = PracticalConfig.planar_paper(**spec)
    model = pr.planar_model()
    plant = Plant(model, 1e-4, disturbance=pr.PaperDisturbance(seed=0))
    plant.reset(pr.X1_0, pr.X2_0)
    bias = BiasTransformation.from_kc_delta(ExpDecay(*kc), [ExpDecay(*delta)] * 2)
    res = simulate(PracticalController(cfg, model=model), plant, pr.paper_reference, trigger,
                   t_end=T + 1.0, dt_control=1e-3, constraint=bias)
    return res, cfg.eps


def test_dynamic_trigger_cuts_the_commands_of_the_seeded_closed_loop():
    """Section IV.A planar robot, seed 0, 1 kHz, the paper's 1e-4 rad floors, T = 1 s."""
    lows = (0.1, 0.3)
    runs = {
        'periodic': _closed_loop(make_trigger('periodic', 0, 0, n=2)),
        'static paper': _closed_loop(EventTrigger([0.4] * 2, [50.0] * 2)),
        'static, low gains': _closed_loop(EventTrigger([0.1] * 2, [10.0] * 2), lows),
        'dynamic, low gains': _closed_loop(
            make_trigger('dynamic', 0.1, 10.0, 50.0, 0.0011, 0.05, n=2, dt=1e-3), lows),
    }
    sent = {name: int(res.fired.any(axis=1).sum()) for name, (res, _) in runs.items()}
    for name, (res, eps) in runs.items():
        assert res.violations == 0, name
        assert res.max_norm_after('z1', 1.0) <= eps, name
    assert sent['periodic'] == len(runs['periodic'][0].t)
    assert sent['static paper'] > 0.6 * sent['periodic']       # the relay limit cycle
    assert sent['dynamic, low gains'] < 0.2 * sent['periodic']
    assert sent['dynamic, low gains'] < 0.7 * sent['static, low gains']
    fired_at = np.flatnonzero(runs['dynamic, low gains'][0].fired.any(axis=1))
    assert np.diff(fired_at).min() >= 1 and np.median(np.diff(fired_at)) >= 4
