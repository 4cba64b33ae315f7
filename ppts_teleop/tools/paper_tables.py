"""
The text of ``paper_results``: Table I side by side, the trigger table and the summary.

Markdown from the metrics :mod:`ppts_teleop.tools.paper_cases` computes, and the JSON clean-up
(non-finite floats written as null).
"""
import math

import numpy as np

from ppts_teleop.core.comparison import ComparisonConfig, FiniteTimePerformance
from ppts_teleop.tools.paper_cases import (BETA, DT_CONTROL, DT_PLANT, DYNAMIC_BUDGETS,
                                           DYNAMIC_TRIGGER, FIG3_TORQUE_LIMIT, GAMMA, PAPER_TABLE,
                                           PRACTICAL_TRIGGER, QUANTITIES)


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


def jsonable(x):
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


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
