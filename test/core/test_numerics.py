"""
The compiled numerics agree with the NumPy/pinocchio reference (to 1e-12, or exactly).

Seeded random states for each kernel, every option the controller kernel covers, and a long
closed loop (controller, trigger, plant, constraint) run on both paths.  Also: the path switch
(PPTS_NUMERICS, ``compiled``, ``forced``) and the on-disk cache of every kernel.
"""
from collections import deque
import functools

import numpy as np

from ppts_teleop.core import (constraints, controller_kernel, dynamics2, numerics,
                              reference_generator)
from ppts_teleop.core.constraints import BiasTransformation, ExpDecay
from ppts_teleop.core.controller_practical import PracticalConfig, PracticalController
from ppts_teleop.core.feedback_predictor import FeedbackPredictor
from ppts_teleop.core.planar_robot import (paper_reference, paper_x1d, PaperDisturbance,
                                           planar_model, X1_0, X2_0)
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.reference import Reference
from ppts_teleop.core.reference_generator import ReferenceConfig, ReferenceGenerator
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.core.simulator import simulate
from ppts_teleop.core.trigger import EventTrigger

import pytest

TOL = 1e-12
pytestmark = pytest.mark.skipif(not numerics.available(), reason='numba is not installed')


@functools.lru_cache(maxsize=None)
def _planar():
    return planar_model()


@functools.lru_cache(maxsize=None)
def _scara():
    return RobotModel.from_urdf(urdf_path('scara_2dof'))


def _close(a, b, tol=TOL):
    """Tell whether |a - b| <= tol (1 + |b|) elementwise (relative when large, absolute near 0)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= tol * (1.0 + np.abs(b))))


def _assert_steps_agree(sa, sb, tol=TOL):
    for name in ('tau', 'z1', 'e1', 'e2', 'kc', 'delta_kc', 'lower', 'upper', 'rho', 'sigma'):
        assert _close(getattr(sa, name), getattr(sb, name), tol), name
    assert sorted(sa.extra) == sorted(sb.extra)
    for name in sb.extra:
        assert _close(sa.extra[name], sb.extra[name], tol), name


CASES = {
    'planar_paper': ('planar', {'torque_limit': (3000.0,)}),
    'teleop_delay_predict': ('scara', {'feedback_delay_steps': 1}),
    'delay_3_derate': ('scara', {'feedback_delay_steps': 3, 'delay_compensation': 'derate'}),
    'no_budget_no_shaping': ('planar', {'torque_limit': (3000.0,), 'gain_budget': False,
                                        'velocity_shaping': False}),
    'backward_difference': ('planar', {'torque_limit': (3000.0,), 'exact_derivative': False}),
    'projection_direction': ('planar', {'torque_limit': (3000.0,), 'direction_preserving': True,
                                        'disturbance_estimate': 'projection'}),
    'estimate_off_always_adapt': ('scara', {'disturbance_estimate': 'off',
                                            'conditional_adaptation': False}),
    'per_joint_delta': ('scara', {'delta_kc': ((0.1, 4.6, 1e-3), (0.2, 3.0, 2e-3))}),
}


@pytest.mark.parametrize('case', sorted(CASES))
def test_controller_kernel_agrees_with_the_reference_on_random_states(case):
    """Random seeded states, 600 steps, applied commands fed back: every output to 1e-12."""
    robot, overrides = CASES[case]
    model = _planar() if robot == 'planar' else _scara()
    cfg = PracticalConfig.teleop_default(check_settling_time=False, **overrides)
    fast = PracticalController(cfg, model, compiled=True)
    ref = PracticalController(cfg, model, compiled=False)
    assert fast.compiled and not ref.compiled
    rng = np.random.default_rng(sum(map(ord, case)))
    amp = np.array([1.0, 0.8])
    for k in range(600):
        t = 1e-3 * k + (0.3 if k > 300 else 0.0)        # also after T, and a jump in time
        x1 = rng.uniform(-1.0, 1.0, 2) * (2.0 if k % 50 == 0 else 0.05)
        x2 = rng.uniform(-1.0, 1.0, 2)
        r = Reference(amp * np.sin(t), amp * np.cos(t), -amp * np.sin(t))
        sa, sb = fast.step(t, x1, x2, r), ref.step(t, x1, x2, r)
        _assert_steps_agree(sa, sb)
        u = sb.tau * (0.5 if k % 7 == 0 else 1.0)        # the trigger holds something else
        fast.applied(u)
        ref.applied(u)
    assert fast.steps == ref.steps == 600
    if not cfg.direction_preserving:     # (scaled into the limit: |tau| = lim to round-off)
        assert fast.saturated == ref.saturated
    assert _close(fast.f_hat, ref.f_hat)
    fast.reset(0.0)
    ref.reset(0.0)
    _assert_steps_agree(fast.step(0.0, X1_0, X2_0, paper_reference(0.0)),
                        ref.step(0.0, X1_0, X2_0, paper_reference(0.0)))


def test_a_kept_step_keeps_its_values():
    """The compiled step refills its last output only when no caller holds it or its arrays."""
    model = _planar()
    cfg = PracticalConfig.planar_paper(T=1.0)
    ctl = PracticalController(cfg, model, compiled=True)
    assert ctl.compiled
    fields = ('tau', 'z1', 'e1', 'e2', 'kc', 'delta_kc', 'lower', 'upper', 'rho', 'sigma')

    def values(st):
        return [np.asarray(getattr(st, f)).tolist() for f in fields] + [
            {k: np.asarray(v).tolist() for k, v in st.extra.items()}]

    states = [(0.001 * k, X1_0 + 0.01 * k, X2_0 - 0.02 * k, paper_reference(0.001 * k))
              for k in range(40)]
    dropped = []
    for t, x1, x2, ref in states:           # nothing kept: one output refilled each period
        dropped.append(values(ctl.step(t, x1, x2, ref)))
    buffer = id(ctl._out)   # (a new buffer is made while the old one lives: another id)
    ctl.step(*states[1])
    assert id(ctl._out) == buffer                   # none held: refilled
    first = ctl.step(*states[0])
    before = values(first)
    ctl.step(*states[1])
    assert id(ctl._out) != buffer and values(first) == before   # held: a new output
    ctl.reset(0.0)
    kept, taus, extras, views = [], [], [], []
    for k, (t, x1, x2, ref) in enumerate(states):
        st = ctl.step(t, x1, x2, ref)
        kind = k % 4
        if kind == 0:
            kept.append((k, st))                    # the step
        elif kind == 1:
            taus.append((k, st.tau))                # one of its arrays
        elif kind == 2:
            extras.append((k, st.extra))            # its diagnostics
        else:
            views.append((k, st.z1[1:]))            # a view of one of its arrays
        del st
    assert all(values(st) == dropped[k] for k, st in kept)
    assert all(tau.tolist() == dropped[k][0] for k, tau in taus)
    assert all({n: np.asarray(v).tolist() for n, v in e.items()} == dropped[k][-1]
               for k, e in extras)
    assert all(v.tolist() == dropped[k][1][1:] for k, v in views)


def test_configurations_outside_the_kernel_use_the_reference():
    cfg = PracticalConfig.planar_paper(known_input_gain=False, check_settling_time=False)
    assert not PracticalController(cfg, _planar(), compiled=True).compiled
    cfg = PracticalConfig.planar_paper(model_based=False, check_settling_time=False)
    assert not PracticalController(cfg, _planar(), compiled=True).compiled


class _Shadow:
    """The compiled controller in the loop, the reference fed the same inputs beside it."""

    def __init__(self, cfg, model, tol):
        self.fast = PracticalController(cfg, model, compiled=True)
        self.ref = PracticalController(cfg, model, compiled=False)
        self.tol = tol
        self.worst = 0.0
        self.steps = 0

    def reset(self, t0):
        self.fast.reset(t0)
        self.ref.reset(t0)

    def applied(self, u):
        self.fast.applied(u)
        self.ref.applied(u)

    def step(self, t, x1, x2, ref):
        sa, sb = self.fast.step(t, x1, x2, ref), self.ref.step(t, x1, x2, ref)
        _assert_steps_agree(sa, sb, self.tol)
        # Each step from the same state: the integrator f_hat would otherwise add up the
        # round-off of z2 = x2 - upsilon1 (a small difference of large values).
        self.fast._ks[controller_kernel.S_FHAT:controller_kernel.S_FHAT + 2] = self.ref.f_hat
        self.worst = max(self.worst, float(np.max(np.abs(sa.tau - sb.tau)
                                                  / (1.0 + np.abs(sb.tau)))))
        self.steps += 1
        return sa


def _closed_loop(compiled, t_end=3.0, delay=0, tol=TOL):
    """compiled: True, False, or None (the shadow pair, to tol, on the compiled plant)."""
    model = _planar()
    with numerics.forced(compiled is not False):
        cfg = PracticalConfig.planar_paper(T=1.0, feedback_delay_steps=delay)
        ctl = _Shadow(cfg, model, tol) if compiled is None else PracticalController(cfg, model)
        plant = Plant(model, 1e-4, effort_limit=3000.0, disturbance=PaperDisturbance(0))
        constraint = cfg.constraint()
    plant.reset(X1_0, X2_0)
    res = simulate(ctl, plant, paper_reference, EventTrigger(0.4, 50.0), t_end=t_end,
                   dt_control=1e-3, constraint=constraint, feedback_delay_steps=delay,
                   x1d_fn=paper_x1d)
    return res, ctl, plant, constraint


@pytest.mark.parametrize('delay, tol', [(0, TOL), (1, 1e-10)])
def test_along_a_long_closed_loop_every_step_agrees_with_the_reference(delay, tol):
    """
    Section IV.A, 3 s: the reference controller fed the compiled loop's inputs, to 1e-12.

    With one sample of delay each path predicts the state with its own model (closed form,
    pinocchio ABA; they agree to one ulp, see the predictor test) and the loop gain turns that
    ulp into more: d tau / d x1 reaches M xi_cap, about 1e7 N m/rad, so 1e-10 there.
    """
    res, shadow, plant, constraint = _closed_loop(None, delay=delay, tol=tol)
    assert shadow.steps == 3001 and shadow.worst <= tol
    assert plant.compiled and constraint.compiled and res.violations == 0


def test_long_closed_loops_on_each_path_stay_together():
    """
    Run both paths end to end for 3 s: the same events.

    Round-off, amplified by the loop gain (d tau / d x2 = M k2, about 2e4 N m s), leaves x1
    within 1e-10 rad. How much round-off there is depends on the CPU: NumPy's vectorised
    exp/log (chosen by the CPU's instruction set) and LLVM's differ by an ulp on some machines.
    Seen: x1 within 1e-11 rad on one machine, 1.2e-11 rad on another (x2 1.2e-8 rad/s, u
    8.8e-5 N m of 3000), hence a factor of about 10 over the largest seen.
    """
    fast, ctl, plant, constraint = _closed_loop(True)
    ref, ctl_ref, plant_ref, constraint_ref = _closed_loop(False)
    assert ctl.compiled and plant.compiled and constraint.compiled
    assert not (ctl_ref.compiled or plant_ref.compiled or constraint_ref.compiled)
    assert np.array_equal(fast.fired, ref.fired) and fast.fired.sum() > 1000
    for name, tol in (('x1', 1e-10), ('z1', 1e-10), ('x2', 1e-7), ('u', 1e-3),
                      ('lower', TOL), ('upper', TOL), ('kc', TOL), ('rho', TOL)):
        assert np.max(np.abs(getattr(fast, name) - getattr(ref, name))) <= tol, name
    assert fast.violations == ref.violations == 0
    assert abs(fast.min_margin - ref.min_margin) <= 1e-11


@pytest.mark.parametrize('kind', ['none', 'paper', 'callable'])
def test_plant_kernel_is_bit_identical(kind):
    """Same floating-point operations in the same order: equal, not just close."""
    def make(compiled):
        dist = {'none': None, 'paper': PaperDisturbance(3),
                'callable': lambda t: np.array([np.sin(3.0 * t), 2.0])}[kind]
        plant = Plant(_planar(), 1e-4, effort_limit=80.0, disturbance=dist, compiled=compiled)
        plant.reset([0.4, -1.0], [1.0, -2.0], t=0.01)
        return plant
    fast, ref = make(True), make(False)
    assert fast.compiled and not ref.compiled
    qa, qb = np.empty((10, 2)), np.empty((10, 2))
    rng = np.random.default_rng(7)
    for _ in range(200):
        u = rng.uniform(-120.0, 120.0, 2)
        fast.run(u, 10, qa)
        ref.run(u, 10, qb)
        assert np.array_equal(qa, qb)
        fast.step(u)
        ref.step(u)
        fast.run(u, 3)
        ref.run(u, 3)
        assert np.array_equal(fast.q, ref.q) and np.array_equal(fast.v, ref.v)
    assert fast.t == ref.t and fast.steps == ref.steps == 2800
    assert np.array_equal(fast.last_u, ref.last_u) and np.all(np.abs(fast.last_u) <= 80.0)


def test_closed_form_mass_and_nle_match_pinocchio():
    for model in (_planar(), _scara()):
        k = dynamics2.Planar2.identify(model).k
        rng = np.random.default_rng(11)
        for _ in range(20):
            q, v = rng.uniform(-3.0, 3.0, 2), rng.uniform(-5.0, 5.0, 2)
            M, nle = dynamics2.mass_nle2(k, q[0], q[1], v[0], v[1])
            assert _close(M, model.mass(q)) and _close(nle, model.nle(q, v), 1e-11)


def test_predictor_kernel_agrees_with_pinocchio():
    fast = FeedbackPredictor(_scara(), max_step=1e-3, command_delay=2e-4, compiled=True)
    ref = FeedbackPredictor(_scara(), max_step=1e-3, command_delay=2e-4, compiled=False)
    assert fast.compiled and not ref.compiled
    rng = np.random.default_rng(5)
    for _ in range(200):
        q, v, tau = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2), rng.uniform(-20, 20, 2)
        sent = deque(((1e-3 * i, rng.uniform(-20, 20, 2)) for i in range(64)), maxlen=64)
        stamp = 0.0625 - rng.uniform(0.0, 0.006)
        qa, va = fast.predict(q, v, tau, stamp, 0.0625, sent)
        qb, vb = ref.predict(q, v, tau, stamp, 0.0625, sent)
        assert _close(qa, qb) and _close(va, vb, 1e-11)


def test_reference_generator_kernel_agrees_with_the_reference():
    gens = [ReferenceGenerator(ReferenceConfig(), 2, compiled=c) for c in (True, False)]
    assert gens[0].compiled and not gens[1].compiled
    rng = np.random.default_rng(2)
    stamp = 0.0
    for k in range(1, 3000):
        if k % 10 == 0:
            stamp += 0.01
            q = rng.uniform(-1.0, 1.0, 2)
            arrival = stamp + 0.05 + rng.uniform(0.0, 0.01)
            for gen in gens:
                gen.add_sample(stamp, arrival, q)
        if gens[0].ready:
            a, b = (gen.step(1e-3 * k) for gen in gens)
            assert _close(a.x1d, b.x1d) and _close(a.dx1d, b.dx1d) and _close(a.ddx1d, b.ddx1d)
            assert gens[0].stamp_in_use == gens[1].stamp_in_use
    assert np.all(np.abs(gens[0].state[1]) <= ReferenceConfig().v_max)


def test_constraint_kernels_agree_with_the_reference():
    decays = (ExpDecay(4.6, 4.5, 1e-4), [ExpDecay(0.4, 4.5, 1e-4), ExpDecay(0.3, 3.0, 2e-4)])
    fast = BiasTransformation.from_kc_delta(*decays, compiled=True)
    ref = BiasTransformation.from_kc_delta(*decays, compiled=False)
    assert fast.compiled and not ref.compiled
    ts = np.linspace(0.0, 3.0, 301)
    for a, b in zip(fast.bounds_many(ts), ref.bounds_many(ts)):
        assert _close(a, b)
    for t in ts[::7]:
        assert _close(fast.delta_kc(t), ref.delta_kc(t))
        assert fast.delta_kc_values(t) == fast.delta_kc(t).tolist()
        assert _close(np.array(ref.delta_kc_values(t)), ref.delta_kc(t))
        for a, b in zip(fast.bounds(t), ref.bounds(t)):
            assert _close(a, b)
    # the scalar kc and delta_kc of the compiled path are the kernel's arithmetic, to the bit
    for t in np.linspace(0.0, 40.0, 4001):
        lower, upper = fast.bounds(t)
        kc, delta = fast.kc(t), fast.delta_kc_values(t)
        assert lower.tolist() == [-kc - d for d in delta]
        assert upper.tolist() == [kc - d for d in delta]


def test_the_switch(monkeypatch):
    """PPTS_NUMERICS=reference, compiled=False and forced(False) select the reference."""
    cfg = PracticalConfig.planar_paper(check_settling_time=False)
    assert PracticalController(cfg, _planar()).compiled
    assert not PracticalController(cfg, _planar(), compiled=False).compiled
    with numerics.forced(False):
        assert not Plant(_planar(), 1e-4).compiled
        with numerics.forced(True):
            assert Plant(_planar(), 1e-4).compiled
    monkeypatch.setenv(numerics.ENV, 'reference')
    assert not numerics.compiled_default()
    assert not PracticalController(cfg, _planar()).compiled
    assert not Plant(_planar(), 1e-4).compiled
    assert PracticalController(cfg, _planar(), compiled=True).compiled


def test_every_kernel_is_cached_on_disk():
    """Each kernel (nopython) has an on-disk cache, so a node loads it instead of compiling."""
    numerics.warm_up()
    kernels = [dynamics2.midpoint2, dynamics2.rk4_run2, dynamics2.rk4_brake2, dynamics2.rk4_step2,
               controller_kernel.practical_step2, constraints._exp_bounds,
               reference_generator._filter_step]
    for fn in kernels:
        assert fn.nopython_signatures, fn                   # compiled in nopython mode
        assert type(fn._cache).__name__ == 'FunctionCache', fn
        assert fn.stats.cache_hits or fn.stats.cache_misses, fn


# A fresh interpreter: warm_up() alone, then the remote's and the plant's loops on the shipped
# params (a replay); prints each kernel's signatures after each.
_COVERAGE = """
import importlib, json, pkgutil, sys
from pathlib import Path
import ppts_teleop.core
from ppts_teleop.core import numerics
for info in pkgutil.walk_packages(ppts_teleop.core.__path__, 'ppts_teleop.core.'):
    importlib.import_module(info.name)
def signatures():
    return {k.py_func.__qualname__: sorted(map(str, k.signatures)) for k in numerics.KERNELS}
before = signatures()
numerics.warm_up()
warm = signatures()
from ppts_teleop.core.operator import OperatorConfig, OperatorHand
from ppts_teleop.core.teleop_pipeline import HandSample, TeleopPipeline
from ppts_teleop.tools.replay import pipeline_params
hands = [OperatorHand(OperatorConfig(seed=k + 1)) for k in range(2)]
samples = [HandSample(k / 200 + 3e-4, side, k / 200, tuple(hand.sample(k / 200)))
           for k in range(400) for side, hand in zip(('left', 'right'), hands)]
result = TeleopPipeline(*pipeline_params(Path(sys.argv[1]))).run(samples, t_end=2.5)
json.dump({'before': before, 'warm': warm, 'run': signatures(),
           'periods': len(result.t)}, sys.stdout)
"""


def test_warm_up_compiles_every_kernel_a_node_calls():
    """
    After warm_up() alone every kernel has its signature, and a replay adds none.

    A kernel left out of warm_up() is compiled in a node's first control period that calls it
    (0.35 s for the reference filter on a cold cache: a stall of the remote's first tracking
    periods, thousands of violating periods in a fresh clone's first demo).
    """
    import json
    import subprocess
    import sys
    from pathlib import Path

    config = Path(__file__).resolve().parents[2] / 'config'
    out = subprocess.run([sys.executable, '-c', _COVERAGE, str(config)], check=True,
                         capture_output=True, text=True, timeout=600).stdout
    seen = json.loads(out)
    assert len(seen['warm']) >= 13                    # every module's kernels were imported
    assert all(not sigs for sigs in seen['before'].values())
    # (a kernel called only by other kernels keeps no signature of its own once loaded)
    for name in ('practical_step2', 'rk4_run2', 'rk4_brake2', '_exp_bounds', '_filter_step'):
        assert seen['warm'][name], name
    assert seen['periods'] > 1500                      # the replay ran its control periods
    compiled_by_the_run = {name: sigs for name, sigs in seen['run'].items()
                           if sigs != seen['warm'][name]}
    assert compiled_by_the_run == {}
