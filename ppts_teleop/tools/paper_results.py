"""
``paper_results --out DIR``: Section IV.A of the paper re-run for Table I and Figs. 1-3.

Runs the 2-DoF planar robot (eq. 42, plant RK4 at 1e-4 s, controller at 1 kHz, the paper's seeded
disturbance) for mode ``paper`` (the printed law, paper trigger beta = 0.4, gamma = 50 N m) and
mode ``practical`` (the sampled controller with its default configuration and the paper's
constraint, trigger beta = 0.05, gamma = 5 N m; the paper's trigger is recorded too), T = 0.6,
1.0 and 1.5 s, mode ``dynamic`` (the practical controller at budgets 0.1/0.3 with Girard's
dynamic trigger, docs/trigger.md) and the triggers side by side (``trigger_comparison``), plus
the Fig. 3 comparison against the finite-time prescribed-performance law, and writes
``table1.json``, ``table1.md``, ``summary.md`` and PNG figures into DIR.  ROS
arguments (from ``--ros-args`` on) are ignored; Ctrl-C exits 0.  ``--quick`` (for tests) stops
0.2 s after T and skips the extra runs.
"""
import argparse
import json
import math
from pathlib import Path
import sys
import time

import numpy as np

from ppts_teleop.core import planar_robot as pr
from ppts_teleop.core.comparison import (ComparisonConfig, ComparisonController,
                                         FiniteTimePerformance)
from ppts_teleop.core.controller_paper import PaperConfig, PaperController
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.sim_hardware import SimHardware
from ppts_teleop.core.simulator import simulate
from ppts_teleop.core.trigger import EventTrigger, make_trigger
from ppts_teleop.tools.launcher import strip_ros_args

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


def parse_args(argv):
    """Command line of the tool (ROS arguments stripped)."""
    parser = argparse.ArgumentParser(prog='paper_results', description=__doc__.splitlines()[0])
    parser.add_argument('--out', default='paper_results', help='output folder')
    parser.add_argument('--quick', action='store_true',
                        help='short horizons (T + 0.2 s instead of T + 1 s), no 10 kHz rerun')
    parser.add_argument('--seed', type=int, default=0, help='disturbance seed (default 0)')
    parser.add_argument('--no-plots', action='store_true', help='only the tables and summary')
    return parser.parse_args(strip_ros_args(sys.argv[1:] if argv is None else argv))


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
    from ppts_teleop.core.controller_practical import PracticalConfig, PracticalController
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
    from ppts_teleop.core.constraints import BiasTransformation, ExpDecay
    return BiasTransformation.from_kc_delta(ExpDecay(*spec['kc']),
                                            [ExpDecay(*d) for d in spec['delta_kc']])


# ----------------------------------------------------------------------------- runs

class Run:
    """One closed-loop run: the SimResult, the controller, the trigger and a per-step trace."""

    def __init__(self, name, T, res, ctl, trig, eps_bound, wall, trace, constraint):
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


def trigger_markdown(comparison):
    """Return the trigger comparison as a markdown table."""
    lines = ['| T (s) | trigger, gains | command share | inter-event min / median (ms) | '
             'bytes/s | max ‖z1‖ after T (ε) | ‖e1(T)‖ | min margin (rad) | violations |',
             '|---|---|---|---|---|---|---|---|---|']
    for key, rows in comparison.items():
        for label, m in rows.items():
            mn, md = (None if v is None else v * 1e3
                      for v in (m['inter_event_min'], m['inter_event_median']))
            lines.append(f'| {key} | {label} | {_fmt(m["command_share"])} | {_fmt(mn)} / '
                         f'{_fmt(md)} | {_fmt(m["command_bytes_per_s"])} | '
                         f'{_fmt(m["z1_max_after_T"])} ({_fmt(m["eps_bound"])}) | '
                         f'{_fmt(m["e1_T"])} | {_fmt(m["constraint_margin_min"])} | '
                         f'{m["constraint_violations"]} |')
    return '\n'.join(lines) + '\n'


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


# ----------------------------------------------------------------------------- tables

def _fmt(v):
    if v is None:
        return '—'
    if v == 0 or 1e-3 <= abs(v) < 1e3:
        return f'{v:.3g}'
    return f'{v:.2e}'


def table_markdown(table, after):
    """Table I side by side: published | mode ``paper`` | mode ``practical``."""
    t1 = 'T+1 s' if after == 1.0 else f'T+{after:g} s'
    lines = ['| T (s) | quantity | paper (published) | `paper` mode | `practical` mode |',
             '|---|---|---|---|---|']
    for key in table['paper']:
        for q, label in QUANTITIES:
            label = label.replace('T+1 s', t1)
            pub = PAPER_TABLE[key][q]
            lines.append(f'| {key} | {label} | {_fmt(pub)} | {_fmt(table["paper"][key][q])} | '
                         f'{_fmt(table["practical"][key][q])} |')
    return '\n'.join(lines) + '\n'


# ----------------------------------------------------------------------------- figures

def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def plot_fig1(runs, path, title):
    """Fig. 1 style: e1 per joint against the asymmetric bounds, e2 per joint, one row per T."""
    plt = _plt()
    fig, axes = plt.subplots(len(runs), 4, figsize=(17, 3.6 * len(runs)), squeeze=False)
    for row, run in zip(axes, runs):
        res = run.res
        short = res.t[-1] < 0.1               # a run that stopped within 100 ms: plot in ms
        scale, unit = (1e3, 'ms') if short else (1.0, 's')
        t = res.t * scale
        for j in range(2):
            ax = row[j]
            ax.plot(t, res.e1[:, j], 'b.-' if short else 'b', lw=1.2, label=f'e1{j + 1}')
            ax.plot(t, res.lower[:, j], 'r--', lw=1, label='lower bound')
            ax.plot(t, res.upper[:, j], 'g--', lw=1, label='upper bound')
            ax.set_yscale('symlog', linthresh=1e-4)
            if not short:
                ax.axvline(run.T, color='k', lw=0.6, ls=':')
            ax.set_title(f'T = {run.T} s: e1{j + 1} (rad), symlog')
            ax.set_xlabel(f't ({unit})')
            ax.legend(fontsize=7, loc='upper right')
            ax2 = row[2 + j]
            ax2.plot(t, res.e2[:, j], 'm.-' if short else 'm', lw=1.0)
            ax2.set_yscale('symlog', linthresh=1e-3)
            if not short:
                ax2.axvline(run.T, color='k', lw=0.6, ls=':')
            ax2.set_title(f'T = {run.T} s: e2{j + 1} (rad/s), symlog')
            ax2.set_xlabel(f't ({unit})')
        if res.diverged_at is not None:
            row[0].annotate(f'diverged at {res.diverged_at * 1e3:.1f} ms', (0.3, 0.5),
                            xycoords='axes fraction', color='r')
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_fig2(run, path):
    """Fig. 2 style: trigger instants and inter-event intervals per joint (T = 0.6 s)."""
    plt = _plt()
    fig, (a, b) = plt.subplots(2, 1, figsize=(11, 7))
    for j, times in enumerate(run.trig.event_times):
        times = np.asarray(times)
        a.vlines(times, j + 0.6, j + 1.4, color=f'C{j}', lw=0.6)
        if times.size > 1:
            b.plot(times[1:], np.diff(times) * 1e3, '.', ms=3, color=f'C{j}',
                   label=f'joint {j + 1}: {times.size} events')
    a.set_yticks([1, 2])
    a.set_yticklabels(['joint 1', 'joint 2'])
    a.axvline(run.T, color='k', lw=0.6, ls=':')
    trig = run.trigger
    beta, gamma = (trig['beta'], trig['gamma']) if isinstance(trig, dict) else trig
    kind = f"{trig['kind']} " if isinstance(trig, dict) else ''
    a.set_title(f'mode {run.name}: {kind}trigger instants (beta = {beta}, gamma = {gamma} N m), '
                f'T = {run.T} s, {run.res.events_share():.0%} of the samples carry an update')
    a.set_xlabel('t (s)')
    b.set_yscale('log')
    b.set_ylabel('inter-event interval (ms)')
    b.set_xlabel('t (s)')
    b.axvline(run.T, color='k', lw=0.6, ls=':')
    b.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_fig3(practical, comparisons, path):
    """Fig. 3 style: practical PPTS against the comparison law, x1(0) = [2, -1], T = 1 s."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(14, 8))
    for j in range(2):
        ax = axes[0, j]
        res = practical.res
        ax.plot(res.t, res.e1[:, j], 'b', lw=1.3, label='practical PPTS')
        for run, style in comparisons:
            r = run.res
            ax.plot(r.t, r.e1[:, j], style, lw=1.1, label=run.name)
        if comparisons:
            r = comparisons[0][0].res
            ax.plot(r.t, r.kc, ':', color='gray', lw=1, label='funnel ±h of the comparison')
            ax.plot(r.t, -r.kc, ':', color='gray', lw=1)
        ax.plot(res.t, res.lower[:, j], 'r--', lw=1, label='asymmetric bounds')
        ax.plot(res.t, res.upper[:, j], 'r--', lw=1)
        ax.set_yscale('symlog', linthresh=1e-4)
        ax.axvline(1.0, color='k', lw=0.6, ls=':')
        ax.set_title(f'(a) e1{j + 1} (rad), symlog')
        ax.set_xlabel('t (s)')
        ax.legend(fontsize=7)
        ax = axes[1, j]
        ax.plot(res.t, np.abs(res.u[:, j]), 'b', lw=1.0, label='practical PPTS')
        for run, style in comparisons:
            r = run.res
            ax.plot(r.t, np.abs(r.u[:, j]), style, lw=0.9, label=run.name)
        ax.set_yscale('log')
        ax.set_ylim(1e-1, 1e7)
        ax.set_title(f'(b) |u{j + 1}| (N m)')
        ax.set_xlabel('t (s)')
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_paper_divergence(runs, path):
    """Mode ``paper``: torque, estimates and the sources of varpi2 up to the divergence."""
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    for i, run in enumerate(runs):
        if not run.trace:
            continue
        ms = np.array([r['t'] for r in run.trace]) * 1e3
        col = f'C{i}'
        axes[0].semilogy(ms, [r['tau'] for r in run.trace], 'o-', color=col,
                         label=f'|tau|, T = {run.T}')
        axes[0].semilogy(ms, [r['gain'] for r in run.trace], 's:', color=col,
                         label=f'step-2 gain a2^2|v2|^2/eps, T = {run.T}')
        axes[1].semilogy(ms, [abs(r['a2_hat']) for r in run.trace], 'o-', color=col,
                         label=f'|a2_hat|, T = {run.T}')
        axes[1].semilogy(ms, [r['a1_hat'] for r in run.trace], 's--', color=col,
                         label=f'a1_hat, T = {run.T}')
    first = runs[0]
    if first.trace:
        ms = np.array([r['t'] for r in first.trace]) * 1e3
        axes[2].semilogy(ms, [r['varpi2'] for r in first.trace], 'ko-', lw=2, label='|varpi2|')
        for g in first.trace[0]['terms']:
            axes[2].semilogy(ms, [max(r['terms'][g], 1e-3) for r in first.trace], 'x--',
                             label=f'from {g}')
    axes[0].set_title('|tau| (N m) and the linear-region gain of eq. (36)')
    axes[1].set_title('gain estimates (eqs. 21, 38)')
    axes[2].set_title(f'sources of varpi2 (rad/s^2), T = {first.T} s')
    for ax in axes:
        ax.set_xlabel('t (ms)')
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# ----------------------------------------------------------------------------- summary

def summary_markdown(table, fig3, extra, after, wall, quick, mech=None):
    """Write what matches Table I, what does not, and why (markdown text)."""
    p, q = table['paper'], table['practical']
    lines = ['# Section IV.A re-run: Table I and Figs. 1-3', '',
             f'Plant RK4 at {DT_PLANT:g} s, controller at {1 / DT_CONTROL:g} Hz, event trigger '
             f'beta = {BETA}, gamma = {GAMMA} N m for mode paper and beta = '
             f'{PRACTICAL_TRIGGER[0]}, gamma = {PRACTICAL_TRIGGER[1]} N m for mode practical, '
             'disturbance N(5, 10) seeded '
             '(mean 5, variance 10, held 1 ms); '
             + (f'QUICK run: the T+1 columns are at T+{after:g} s; ' if quick else '')
             + f'wall time {wall:.1f} s.', '', '## Table I', '', table_markdown(table, after), '',
             '## Mode `paper` (the printed law)', '']
    for key, m in p.items():
        fail = m.get('failure', {}).get('reason', 'torque above 1e9 N m')
        lines.append(f'- T = {key} s: diverged at {_fmt(m["diverged_at"])} s after {m["steps"]} '
                     f'controller steps, max |u| = {_fmt(m["max_abs_u"])} N m ({fail}).')
    if mech:
        a, b = mech[0], mech[1]
        top = max((g for g in a['terms'] if g != 'a1_hat'), key=lambda g: a['terms'][g])
        lines += ['', 'Mechanism (T = 0.6 s, paper_divergence.png, docs/paper_mode.md): at t = 0, '
                  f'xi1 = {a["xi1"]:.3g} and |z1| = {a["z1"]:.3g} rad make a1_hat\' = '
                  f'{a["a1_dot"]:.3g} 1/s (eq. 21); upsilon1_bar is proportional to a1_hat, so '
                  f'the a1_hat\' part of varpi2 is {a["terms"]["a1_hat"]:.3g} rad/s^2 (next: '
                  f'{top}, {a["terms"][top]:.3g}); eq. (38) then lifts a2_hat from '
                  f'{a["a2_hat"]:.3g} to {b["a2_hat"]:.3g} in one sample and the linear-region '
                  f'gain of eq. (36), a2_hat^2 |upsilon2|^2 / eps, goes from {a["gain"]:.3g} to '
                  f'{b["gain"]:.3g}: tau acts as a relay no 1 kHz loop can follow, and the '
                  'leakage-only laws wind up. Finer sampling only delays it.', '']
    lines += ['## Mode `practical`', '']
    for key, m in q.items():
        lines.append(f'- T = {key} s: ‖e1(T)‖ = {_fmt(m["e1_T"])}, ‖z1(T)‖ = {_fmt(m["z1_T"])} '
                     f'(bound eps = {_fmt(m["eps_bound"])}), max ‖z1‖ after T = '
                     f'{_fmt(m["z1_max_after_T"])}, constraint violations = '
                     f'{m["constraint_violations"]}, events = {m["events"]} of {m["steps"]} '
                     f'steps, max |u| = {_fmt(m["max_abs_u"])} N m.')
    some = next(iter(q.values()))
    if 'min_settling_time' in some:
        lines.append(f"- The practical controller's own admissibility check puts the smallest "
                     f'T it can honour from |z1(0)| <= kc(0) at {_fmt(some["min_settling_time"])} '
                     's on this robot; T = 0.6 and 1.0 s are run with the check off.')
    for key, m in extra.items():
        lines.append(f"- with the paper's trigger (beta = {BETA}, gamma = {GAMMA} N m), "
                     f'T = {key} s: {m["constraint_violations"]} '
                     f'violating plant steps, ‖e1(T)‖ = {_fmt(m["e1_T"])}, ‖e2(T+{after:g} s)‖ '
                     f'= {_fmt(m["e2_T1"])}, max ‖z1‖ after T = {_fmt(m["z1_max_after_T"])}, '
                     f'events {m["events"]} of {m["steps"]} steps.')
    lines += ['', '## What matches and what does not', '']
    for key in p:
        m = q[key]
        floor = m['delta_kc_norm_T']
        pub = PAPER_TABLE[key]['e1_T']
        reach = max(0.0, floor - m['eps_bound']) if m['eps_bound'] else floor
        verdict = ('out of reach for z1 → 0' if pub < floor else 'compatible with z1 → 0')
        lines.append(f'- T = {key} s: ‖Δkc(T)‖ = √2·Δkc(T) = {_fmt(floor)}; with z1 → 0, '
                     f'e1 → −Δkc so ‖e1(T)‖ → {_fmt(floor)}; the published {_fmt(pub)} is '
                     f'{verdict} (triangle inequality: ‖e1‖ ≥ ‖Δkc‖ − ‖z1‖ ≥ {_fmt(reach)} '
                     f'with ‖z1‖ ≤ eps). Measured `practical`: {_fmt(m["e1_T"])}.')
    lines.append(f'- T + {after:g} s: the published ‖e1(T+1 s)‖ ≈ 2e-5 is below ‖Δkc‖ there '
                 f'({", ".join(_fmt(q[k]["delta_kc_norm_T1"]) for k in q)}): it would need '
                 'z1 ≈ Δkc, i.e. the controller regulating e1 rather than z1 — not what the '
                 'transformation z1 = e1 + Δkc with a z1-regulating law gives.')
    ranges = ', '.join(f'T = {k}: [{_fmt(m["rho_range"][0])}, {_fmt(m["rho_range"][1])}]'
                       for k, m in q.items() if m.get('rho_range'))
    lines.append('- The settling time: in the `practical` runs ‖e1(T)‖ is set by Δkc(T) (the '
                 'constraint decays at 4.5 1/s) rather than by the PPTS design; with the damped '
                 f'reciprocal of Remark 5, rho stays bounded ({ranges} 1/s), with no gain peak '
                 'at t_T.')
    if fig3:
        lines += ['', '## Fig. 3 (x1(0) = [2, −1], second constraint set, T = 1 s)', '',
                  f'The practical controller runs with a {FIG3_TORQUE_LIMIT:g} N m torque limit '
                  'here: the constraint closes at 4.7 1/s from |z1(0)| = 1.98 rad, faster than '
                  "the URDF's 2000 N m can follow (that case is listed too).", '']
        for name, m in fig3.items():
            lines.append(f'- {name}: ‖e1(1 s)‖ = {_fmt(m["e1_T"])}, violations of the asymmetric '
                         f'constraint = {m["constraint_violations"]} plant steps (first at '
                         f'{_fmt(m["first_violation_t"])} s), diverged at '
                         f'{_fmt(m["diverged_at"])} s, max |u| = {_fmt(m["max_abs_u"])} N m.')
        cfg = ComparisonConfig()
        h = FiniteTimePerformance(cfg.gamma1, cfg.gamma2, cfg.mu, cfg.T)
        stops = ', '.join(f'{_fmt(h.value(m["diverged_at"]))} rad at {_fmt(m["diverged_at"])} s'
                          for name, m in fig3.items() if '[6]' in name and m['diverged_at'])
        lines.append('- The comparison law (docs/paper_mode.md: the closest published '
                     'construction, not [6] itself) follows its funnel h(t) and stops when the '
                     f'funnel has narrowed to h = {stops}: its barrier stiffness ~1/h² outruns '
                     'the sample rate and the low gains leave it almost undamped.')
    return '\n'.join(lines) + '\n'


def triggers_section(dynamic, comparison):
    """Summary section of mode ``dynamic`` and the trigger comparison (markdown text)."""
    d = DYNAMIC_TRIGGER
    lines = ['', '## Mode `dynamic` (docs/trigger.md)', '',
             f"Girard's dynamic trigger (beta = {d['beta']}, gamma = {d['gamma']} N m, lambda = "
             f"{d['lam']:g} 1/s, theta = {d['theta']:g} s, eta_max = {d['eta_max']:g} N m s: "
             f"between events |tau - u| < beta|u| + {d['gamma'] + d['eta_max'] / d['theta']:.3g}"
             f' N m), every channel refreshed at an event, practical controller with budgets '
             f'{list(DYNAMIC_BUDGETS)}.', '']
    for key, m in dynamic.items():
        lines.append(f'- T = {key} s: command share {_fmt(m["command_share"])}, inter-event '
                     f'min / median {_fmt(m["inter_event_min"])} / '
                     f'{_fmt(m["inter_event_median"])} s, {_fmt(m["command_bytes_per_s"])} '
                     f'bytes/s, max ‖z1‖ after T = {_fmt(m["z1_max_after_T"])} (eps = '
                     f'{_fmt(m["eps_bound"])}), ‖e1(T)‖ = {_fmt(m["e1_T"])}, min margin '
                     f'{_fmt(m["constraint_margin_min"])} rad, violations '
                     f'{m["constraint_violations"]}.')
    if comparison:
        lines += ['', '## Triggers side by side', '', trigger_markdown(comparison)]
    return '\n'.join(lines) + '\n'


# ----------------------------------------------------------------------------- main

def _say(msg):
    print(msg, flush=True)


def produce(out, quick=False, seed=0, plots=True, log=_say):
    """Run everything and write the files into ``out``; return the table dict."""
    log(f'paper_results: Section IV.A into {out} ({"quick" if quick else "full"} run)')
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    after = 0.2 if quick else 1.0
    model = pr.planar_model()
    runs = {m: [] for m in MODES}
    table = {m: {} for m in MODES}
    triggers = {'paper': (BETA, GAMMA), 'practical': PRACTICAL_TRIGGER}
    for mode in MODES:
        for T in T_VALUES:
            run = run_case(mode, T, T + after, seed, model, trigger=triggers[mode])
            runs[mode].append(run)
            table[mode][f'{T:.1f}'] = case_metrics(run, after)
            log(f'{mode} T={T}: diverged_at={run.res.diverged_at} wall={run.wall:.1f}s')
    table['dynamic'] = {}
    for T in T_VALUES:
        run = run_case('practical', T, T + after, seed, model, trigger=DYNAMIC_TRIGGER,
                       budgets=DYNAMIC_BUDGETS)
        run.name = 'dynamic'
        runs.setdefault('dynamic', []).append(run)
        table['dynamic'][f'{T:.1f}'] = case_metrics(run, after)
    comparison = trigger_comparison(T_VALUES, after, seed, model) if not quick else {}
    log(f'trigger runs done ({time.monotonic() - started:.1f}s)')
    extra = {}
    if not quick:
        for T in T_VALUES:
            run = run_case('practical', T, T + after, seed, model, trigger=(BETA, GAMMA))
            extra[f'{T:.1f}'] = case_metrics(run, after)
    fig3 = {}
    fig3_runs = []
    fig3_end = 1.0 + after
    prac3 = run_case('practical', 1.0, fig3_end, seed, model, FIG3_CONSTRAINT, pr.X1_0_FIG3,
                     trigger=PRACTICAL_TRIGGER, torque_limit=FIG3_TORQUE_LIMIT)
    fig3['practical PPTS (1 kHz)'] = case_metrics(prac3, after)
    if not quick:
        urdf = run_case('practical', 1.0, fig3_end, seed, model, FIG3_CONSTRAINT, pr.X1_0_FIG3,
                        trigger=PRACTICAL_TRIGGER, torque_limit=2000.0)
        fig3['practical PPTS, 2000 N m (the URDF limit, 1 kHz)'] = case_metrics(urdf, after)
    comp = run_case('comparison', 1.0, fig3_end, seed, model, FIG3_CONSTRAINT, pr.X1_0_FIG3,
                    trigger=None)
    comp.name = 'finite-time PPC [6] (1 kHz)'
    fig3[comp.name] = case_metrics(comp, after)
    fig3_runs.append((comp, 'C1-'))
    if not quick:
        comp10 = run_case('comparison', 1.0, fig3_end, seed, model, FIG3_CONSTRAINT,
                          pr.X1_0_FIG3, trigger=None, dt_control=1e-4, dt_plant=1e-5)
        comp10.name = 'finite-time PPC [6] (10 kHz)'
        fig3[comp10.name] = case_metrics(comp10, after)
        fig3_runs.append((comp10, 'C2--'))
    log(f'fig3 runs done ({time.monotonic() - started:.1f}s)')
    payload = {'paper': table['paper'], 'practical': table['practical'],
               'dynamic': table['dynamic'], 'trigger_comparison': comparison,
               'practical_paper_trigger': extra, 'published': PAPER_TABLE, 'fig3': fig3,
               'settings': {'dt_plant': DT_PLANT, 'dt_control': DT_CONTROL,
                            'trigger_paper': [BETA, GAMMA],
                            'trigger_practical': list(PRACTICAL_TRIGGER),
                            'trigger_dynamic': DYNAMIC_TRIGGER,
                            'budgets_dynamic': list(DYNAMIC_BUDGETS),
                            'command_bytes': COMMAND_BYTES,
                            'seed': seed, 'quick': quick, 'after_T_s': after}}
    (out / 'table1.json').write_text(json.dumps(_jsonable(payload), indent=1) + '\n')
    (out / 'table1.md').write_text(table_markdown(table, after))
    if plots:
        plot_fig1(runs['practical'], out / 'fig1_practical.png',
                  'Fig. 1 style, mode practical: e1 against the asymmetric bounds, e2')
        plot_fig1(runs['paper'], out / 'fig1_paper.png',
                  'Fig. 1 style, mode paper (printed law): until divergence')
        plot_fig2(runs['practical'][0], out / 'fig2_trigger.png')
        plot_fig2(runs['dynamic'][0], out / 'fig2_trigger_dynamic.png')
        plot_fig3(prac3, fig3_runs, out / 'fig3_comparison.png')
        plot_paper_divergence(runs['paper'], out / 'paper_divergence.png')
    wall = time.monotonic() - started
    mech = runs['paper'][0].trace if len(runs['paper'][0].trace) > 1 else None
    (out / 'summary.md').write_text(summary_markdown(_jsonable(table), _jsonable(fig3),
                                                     _jsonable(extra), after, wall, quick,
                                                     mech)
                                    + triggers_section(_jsonable(table['dynamic']),
                                                       _jsonable(comparison)))
    log(f'wrote {out} in {wall:.1f} s')
    return payload


def main(argv=None):
    """Entry point of ``ros2 run ppts_teleop paper_results``; exit status 0 on Ctrl-C."""
    try:
        args = parse_args(argv)
        produce(args.out, quick=args.quick, seed=args.seed, plots=not args.no_plots)
    except KeyboardInterrupt:
        return 0
    return 0


if __name__ == '__main__':
    sys.exit(main())
