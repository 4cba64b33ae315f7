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
from pathlib import Path
import sys
import time

from ppts_teleop.core import planar_robot as pr
from ppts_teleop.tools.interrupt import exit_zero_on_interrupt
from ppts_teleop.tools.launcher import strip_ros_args
from ppts_teleop.tools.paper_cases import (BETA, case_metrics, COMMAND_BYTES, DT_CONTROL,
                                           DT_PLANT, DYNAMIC_BUDGETS, DYNAMIC_TRIGGER,
                                           FIG3_CONSTRAINT, FIG3_TORQUE_LIMIT, GAMMA, MODES,
                                           PAPER_TABLE, PRACTICAL_TRIGGER, run_case, T_VALUES,
                                           trigger_comparison)
from ppts_teleop.tools.paper_figures import (plot_fig1, plot_fig2, plot_fig3,
                                             plot_paper_divergence)
from ppts_teleop.tools.paper_tables import (jsonable, summary_markdown, table_markdown,
                                            triggers_section)


def parse_args(argv):
    """Command line of the tool (ROS arguments stripped)."""
    parser = argparse.ArgumentParser(prog='paper_results', description=__doc__.splitlines()[0])
    parser.add_argument('--out', default='paper_results', help='output folder')
    parser.add_argument('--quick', action='store_true',
                        help='short horizons (T + 0.2 s instead of T + 1 s), no 10 kHz rerun')
    parser.add_argument('--seed', type=int, default=0, help='disturbance seed (default 0)')
    parser.add_argument('--no-plots', action='store_true', help='only the tables and summary')
    return parser.parse_args(strip_ros_args(sys.argv[1:] if argv is None else argv))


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
    (out / 'table1.json').write_text(json.dumps(jsonable(payload), indent=1) + '\n')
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
    (out / 'summary.md').write_text(summary_markdown(jsonable(table), jsonable(fig3),
                                                     jsonable(extra), after, wall, quick,
                                                     mech)
                                    + triggers_section(jsonable(table['dynamic']),
                                                       jsonable(comparison)))
    log(f'wrote {out} in {wall:.1f} s')
    return payload


def main(argv=None):
    """Entry point of ``ros2 run ppts_teleop paper_results``; exit status 0 on Ctrl-C."""
    exit_zero_on_interrupt()
    try:
        args = parse_args(argv)
        produce(args.out, quick=args.quick, seed=args.seed, plots=not args.no_plots)
    except KeyboardInterrupt:
        return 0
    return 0


if __name__ == '__main__':
    sys.exit(main())
