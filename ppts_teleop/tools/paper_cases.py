"""
The runs of ``paper_results``: Section IV.A's settings, one closed-loop case, its metrics.

The settings (T values, triggers, constraints, the published Table I) and :func:`run_case`,
which builds a control law (:class:`~ppts_teleop.core.controller.Controller`), the paper's
planar plant behind a SimHardware, and runs ``simulate``; :func:`case_metrics` turns a run into
the Table I figures and link statistics.
"""
import math
import time

import numpy as np

from ppts_teleop.core import planar_robot as pr
from ppts_teleop.core.comparison import ComparisonController
from ppts_teleop.core.constraints import BiasTransformation, ExpDecay
from ppts_teleop.core.controller import Controller
from ppts_teleop.core.controller_paper import PaperConfig, PaperController
from ppts_teleop.core.controller_practical import PracticalConfig, PracticalController
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.sim_hardware import SimHardware
from ppts_teleop.core.simulator import simulate
from ppts_teleop.core.trigger import EventTrigger, make_trigger

T_VALUES = (0.6, 1.0, 1.5)
MODES = ('paper', 'practical')
DT_PLANT = 1e-4      # s
DT_CONTROL = 1e-3    # s
BETA = 0.4           # trigger of Section IV.A (mode paper; recorded for practical too)
GAMMA = 50.0         # N m
# The practical mode's Table I runs use a finer trigger (more margin on the paper's 1e-4 rad
# floor); the runs with the paper's trigger, which hold the constraint too at the 3000 N m limit,
# are recorded as 'practical_paper_trigger'.
PRACTICAL_TRIGGER = (0.05, 5.0)
# Fig. 3's constraint closes at 4.7 1/s from |z1(0)| = 1.98 rad: with the URDF's 2000 N m the
# robot cannot follow it (the full run records that case too); 5000 N m is enough.
FIG3_TORQUE_LIMIT = 5000.0
# Mode 'dynamic' (docs/trigger.md): Girard's dynamic trigger, every channel refreshed at an event,
# on the practical controller with the loop gains an event-triggered hold allows: a hold of h
# periods contracts only for gain x h < 2, so budget2 = 0.3 permits holds of up to ~6 periods.
DYNAMIC_TRIGGER = {'kind': 'dynamic', 'beta': 0.1, 'gamma': 10.0, 'lam': 50.0, 'theta': 0.0011,
                   'eta_max': 0.05}
DYNAMIC_BUDGETS = (0.1, 0.3)
# CDR size (bytes) of the Float64MultiArray the remote sends (2 doubles, no layout): 36.
COMMAND_BYTES = 36
PAPER_ALPHA = 0.25   # 1/s, Section IV.A
PAPER_B = 1e-4

# Table I as published: ||e1||(T), ||e1||(T + 1 s), ||e2||(T), ||e2||(T + 1 s).
PAPER_TABLE = {
    '0.6': {'e1_T': 0.025, 'e1_T1': 1.84e-5, 'e2_T': 0.049, 'e2_T1': 5.88e-4},
    '1.0': {'e1_T': 0.024, 'e1_T1': 1.93e-5, 'e2_T': 0.089, 'e2_T1': 1.93e-4},
    '1.5': {'e1_T': 0.005, 'e1_T1': 2.86e-5, 'e2_T': 0.031, 'e2_T1': 5.19e-4},
}
QUANTITIES = (('e1_T', '‖e1‖(T)'), ('e1_T1', '‖e1‖(T+1 s)'), ('e2_T', '‖e2‖(T)'),
              ('e2_T1', '‖e2‖(T+1 s)'))


# ----------------------------------------------------------------------------- controllers

def practical_controller(T, constraint, model, torque_limit=None, budgets=None):
    """
    Build the practical controller (default config) for settling time T and a constraint.

    The default config refuses T below its ``min_settling_time`` (about 1.45 s on this robot
    from |z1(0)| <= kc(0)); Table I asks for 0.6 and 1.0 s, so the check is switched off here and
    the admissible time is reported. The torque limit is PracticalConfig.planar_paper's 3000 N m
    (the paper gives none) unless ``torque_limit`` (N m) overrides it; ``budgets`` = (budget1,
    budget2) overrides the loop gains. Returns (controller, eps bound on |z1|).
    """
    spec = {'T': T, 'kc': constraint['kc'], 'delta_kc': constraint['delta_kc'],
            'check_settling_time': False}
    if torque_limit is not None:
        spec['torque_limit'] = (torque_limit,)
    if budgets is not None:
        spec['budget1'], spec['budget2'] = budgets
    cfg = PracticalConfig.planar_paper(**spec)
    return PracticalController(cfg, model=model), float(cfg.eps)


def paper_controller(T, constraint):
    """Build the printed controller with Section IV.A's parameters and the given constraint."""
    cfg = PaperConfig.from_dict({'T': T, 'kc': constraint['kc'],
                                 'delta_kc': constraint['delta_kc']})
    return PaperController(cfg), math.sqrt(2.0 * cfg.b / cfg.alpha)


PAPER_CONSTRAINT = {'kc': (4.6, 4.5, 1e-4), 'delta_kc': ((0.4, 4.5, 1e-4),) * 2}
FIG3_CONSTRAINT = {'kc': (3.6, 4.7, 1e-4), 'delta_kc': ((0.5, 4.0, 1e-4),) * 2}


def _bias(spec):
    return BiasTransformation.from_kc_delta(ExpDecay(*spec['kc']),
                                            [ExpDecay(*d) for d in spec['delta_kc']])


# ----------------------------------------------------------------------------- runs

class Run:
    """One closed-loop run: the SimResult, the controller, the trigger and a per-step trace."""

    def __init__(self, name, T, res, ctl: Controller, trig, eps_bound, wall, trace,
                 constraint):
        self.name = name
        self.T = T
        self.res = res
        self.ctl = ctl
        self.trig = trig
        self.eps_bound = eps_bound
        self.wall = wall
        self.trace = trace
        self.constraint = constraint


def run_case(mode, T, t_end, seed, model, constraint=PAPER_CONSTRAINT, x1_0=pr.X1_0,
             x2_0=pr.X2_0, trigger=(BETA, GAMMA), dt_control=DT_CONTROL, dt_plant=DT_PLANT,
             torque_limit=None, budgets=None):
    """
    Simulate ``mode`` ('paper', 'practical' or 'comparison') from (x1_0, x2_0) to t_end (s).

    trigger: (beta, gamma N m) of the event trigger, a dict of :func:`make_trigger` arguments
    (with ``kind``), or None for an update every sample; torque_limit (N m): that of the
    practical controller (None: planar_paper's 3000 N m); budgets: its (budget1, budget2).
    """
    bias = _bias(constraint)
    if mode == 'paper':
        ctl, eps = paper_controller(T, constraint)
        ctl.record_terms = True
    elif mode == 'practical':
        ctl, eps = practical_controller(T, constraint, model, torque_limit, budgets)
    else:
        ctl, eps = ComparisonController(model=model), float('nan')
    plant = Plant(model, dt_plant, disturbance=pr.PaperDisturbance(seed=seed))
    plant.reset(x1_0, x2_0)
    hardware = SimHardware(plant, origin=0.0)
    if isinstance(trigger, dict):
        trig = make_trigger(n=2, dt=dt_control, **trigger)
    else:
        trig = EventTrigger([trigger[0]] * 2, [trigger[1]] * 2) if trigger else None
    trace = []

    def on_step(k, t, st, u):
        last = getattr(ctl, 'last', None)
        if mode == 'paper' and last:
            terms = last.get('varpi2_terms') or {}
            trace.append({'t': t, 'a1_hat': last['a1_hat'], 'a2_hat': last['a2_hat'],
                          'varpi2': float(np.linalg.norm(last['varpi2'])),
                          'terms': {g: float(np.linalg.norm(v)) for g, v in terms.items()},
                          'tau': float(np.linalg.norm(st.tau)), 'gain': last['gain_step2'],
                          'xi1': last['xi1'], 'a1_dot': last['a1_dot'],
                          'z1': float(np.linalg.norm(st.z1))})

    started = time.monotonic()
    res = simulate(ctl, hardware, pr.paper_reference, trig, t_end=t_end, dt_control=dt_control,
                   constraint=bias, on_step=on_step)
    run = Run(mode, T, res, ctl, trig, eps, time.monotonic() - started, trace, bias)
    run.trigger = trigger
    run.budgets = budgets
    return run


def _norm_at(res, name, t):
    if res.diverged_at is not None and t >= res.diverged_at - 1e-12:
        return None
    if t > res.t[-1] + 1e-9:
        return None
    value = res.norm(name, t)
    return value if math.isfinite(value) else None


def case_metrics(run, after):
    """Table I figures and run statistics of one run (after: s past T for the '_T1' entries)."""
    res, T = run.res, run.T
    out = {
        'e1_T': _norm_at(res, 'e1', T), 'e1_T1': _norm_at(res, 'e1', T + after),
        'e2_T': _norm_at(res, 'e2', T), 'e2_T1': _norm_at(res, 'e2', T + after),
        'z1_T': _norm_at(res, 'z1', T),
        'z1_max_after_T': None,
        'eps_bound': run.eps_bound,
        'constraint_violations': int(res.violations),
        'first_violation_t': res.first_violation_t,
        'events': [int(c) for c in run.trig.counts] if run.trig is not None else None,
        'steps': int(len(res.t)),
        'max_abs_u': float(np.nanmax(np.abs(res.u))),
        'diverged_at': res.diverged_at,
        'event_share': res.events_share(),
        'delta_kc_norm_T': float(np.linalg.norm(run.constraint.delta_kc(T))),
        'delta_kc_norm_T1': float(np.linalg.norm(run.constraint.delta_kc(T + after))),
        'kc_T': float(run.constraint.kc(T)),
        'after_T_s': after,
        'trigger': (dict(run.trigger) if isinstance(run.trigger, dict) else
                    list(run.trigger) if run.trigger else None),
        'wall_s': round(run.wall, 3),
    }
    out.update(link_metrics(run))
    rho = res.rho[np.isfinite(res.rho)]
    out['rho_range'] = [float(rho.min()), float(rho.max())] if rho.size else None
    if hasattr(run.ctl, 'min_settling_time'):
        out['min_settling_time'] = float(run.ctl.min_settling_time())
    if res.diverged_at is None or res.diverged_at > T:
        z = np.linalg.norm(res.z1[res.index(T):], axis=1)
        z = z[np.isfinite(z)]
        out['z1_max_after_T'] = float(z.max()) if z.size else None
    failure = getattr(run.ctl, 'failure', None)
    if failure:
        out['failure'] = {'t': failure[0], 'reason': failure[1]}
    return out


def link_metrics(run):
    """
    Return what the link carries: command share, inter-event times, bytes/s; and the margin.

    A command message (all channels) is sent on every period on which some channel fired;
    bytes are the CDR payload of ``effort_controller/commands`` (COMMAND_BYTES each).
    """
    res = run.res
    sent = res.fired.any(axis=1) if len(res.fired) else np.zeros(0, dtype=bool)
    times = res.t[sent]
    gaps = np.diff(times)
    span = len(res.t) * res.dt_control
    return {
        'command_share': float(sent.mean()) if sent.size else 0.0,
        'commands': int(sent.sum()),
        'inter_event_min': float(gaps.min()) if gaps.size else None,
        'inter_event_median': float(np.median(gaps)) if gaps.size else None,
        'command_bytes_per_s': float(sent.sum() * COMMAND_BYTES / span) if span else None,
        'constraint_margin_min': float(res.min_margin),
        'e1_max_after_T': (float(np.nanmax(np.linalg.norm(res.e1[res.index(run.T):], axis=1)))
                           if res.diverged_at is None else None),
        'budgets': list(run.budgets) if getattr(run, 'budgets', None) else None,
    }


def trigger_comparison(T_values, after, seed, model):
    """
    Periodic, static (paper's and practical's) and dynamic triggers side by side, per T.

    Two gain settings of the practical controller: its default budgets and DYNAMIC_BUDGETS.
    """
    periodic = {'kind': 'periodic', 'beta': 0.0, 'gamma': 0.0}
    cases = [('periodic', periodic, None), ('static paper', (BETA, GAMMA), None),
             ('static practical', PRACTICAL_TRIGGER, None), ('dynamic', DYNAMIC_TRIGGER, None),
             ('periodic', periodic, DYNAMIC_BUDGETS),
             ('static paper', (BETA, GAMMA), DYNAMIC_BUDGETS),
             ('static', (DYNAMIC_TRIGGER['beta'], DYNAMIC_TRIGGER['gamma']), DYNAMIC_BUDGETS),
             ('dynamic, eta_max = 0', dict(DYNAMIC_TRIGGER, eta_max=0.0), DYNAMIC_BUDGETS),
             ('dynamic', DYNAMIC_TRIGGER, DYNAMIC_BUDGETS)]
    out = {}
    for T in T_values:
        rows = {}
        for name, trigger, budgets in cases:
            run = run_case('practical', T, T + after, seed, model, trigger=trigger,
                           budgets=budgets)
            label = f'{name}, budgets {list(budgets) if budgets else "default"}'
            m = case_metrics(run, after)
            rows[label] = {k: m[k] for k in (
                'command_share', 'commands', 'inter_event_min', 'inter_event_median',
                'command_bytes_per_s', 'z1_max_after_T', 'eps_bound', 'e1_T', 'e1_max_after_T',
                'constraint_margin_min', 'constraint_violations', 'trigger', 'budgets')}
        out[f'{T:.1f}'] = rows
    return out
