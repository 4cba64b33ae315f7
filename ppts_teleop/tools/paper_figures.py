"""
The figures of ``paper_results`` (PNG, matplotlib's Agg backend): Figs. 1-3 and the divergence.

Each function takes runs of :func:`ppts_teleop.tools.paper_cases.run_case` and a path.
"""
import numpy as np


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
        times = times.values()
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
