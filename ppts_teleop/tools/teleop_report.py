"""Report of one teleoperation run from its bag: figures (summary.json, .md) and PNG plots."""
import json
import math
from pathlib import Path

import numpy as np

from ppts_teleop.core.keepalive import KEEPALIVE_LABEL

__all__ = ['read_run', 'figures', 'write_report']


def _percentile(values, q):
    values = np.asarray(values, dtype=float)
    return float(np.percentile(values, q)) if values.size else None


def _stamp(header):
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def read_run(bag):
    """Deserialize the topics of a run: dict topic -> list of (receive time s, message)."""
    from rosbags.highlevel import AnyReader

    topics = {}
    with AnyReader([Path(bag)]) as reader:
        for conn, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            topics.setdefault(conn.topic, []).append((timestamp * 1e-9, msg))
    return topics


def controller_table(topics):
    """``/remote/controller_state`` as a dict of field -> array (labels from the layout)."""
    rows = topics.get('/remote/controller_state', [])
    if not rows:
        return {}
    labels = rows[0][1].layout.dim[0].label.split(',')
    data = np.array([msg.data for _, msg in rows if len(msg.data) == len(labels)], dtype=float)
    return {label: data[:, k] for k, label in enumerate(labels)}


def relay_delays(topics, source='/master/command_pose', sink='/delayed/command_pose'):
    """Achieved link delay per message (s): receive time at the sink minus at the source."""
    sent = {_stamp(msg.header): t for t, msg in topics.get(source, [])}
    return np.array([t - sent[_stamp(msg.header)] for t, msg in topics.get(sink, [])
                     if _stamp(msg.header) in sent])


def last_summary(topics):
    """Return the remote's last self-reported figures (``/remote/summary`` JSON)."""
    rows = topics.get('/remote/summary', [])
    return json.loads(rows[-1][1].data) if rows else {}


def last_diagnostic(topics, hardware_id, key, until=None):
    """
    Return the last value (str) of ``key`` that ``hardware_id`` put on ``/diagnostics``.

    ``until``: only diagnostics recorded before this time (s, the bag's receive clock). None
    when absent.
    """
    for t, msg in reversed(topics.get('/diagnostics', [])):
        if until is not None and t > until:
            continue
        for status in msg.status:
            if status.hardware_id == hardware_id:
                for pair in status.values:
                    if pair.key == key:
                        return pair.value
    return None


def _number(text, kind=float):
    try:
        return None if text is None else kind(text)
    except ValueError:
        return None


def figures(topics, statuses=None, duration=None, run_info=None, until=None):
    """
    Return the run's figures as a flat dict (SI units); see the keys of summary.json.

    ``run_info``: what the launcher knows (layout, executor, CPU cores per process), merged in.
    ``until``: when the stop began (s, bag clock); the hands' stop is no dropout.
    """
    remote = last_summary(topics)
    table = controller_table(topics)
    delays = relay_delays(topics)
    commands = topics.get('/effort_controller/commands', [])
    events = topics.get('/remote/trigger_events', [])
    out = {key: remote.get(key) for key in (
        'z1_max_after_T', 'e1_max_after_T', 'e2_max_after_T', 'eps_bound',
        'constraint_violations', 'commands_sent', 'control_periods', 'e2e_latency_p50',
        'e2e_latency_p99', 'T', 'deadline_misses', 'control_stalls', 'control_gap_max',
        'keepalive_commands')}
    out['hand_dropouts'] = _number(last_diagnostic(topics, 'master', 'hand_dropouts', until),
                                   int)
    # The relay's own release - arrival (its recent window), beside the recorder's view above.
    for q in ('p50', 'p99'):
        out[f'relay_own_delay_{q}'] = _number(
            last_diagnostic(topics, 'relay', f'delay_{q}_s', until))
    out['relay_delay_p50'] = _percentile(delays, 50)
    out['relay_delay_p99'] = _percentile(delays, 99)
    out['relay_delay_samples'] = int(delays.size)
    out['commands_recorded'] = len(commands)
    # Keep-alives (the held command re-sent after command_keepalive s of silence, labelled) and
    # the zero efforts sent when joint_states went stale: neither is a trigger event.
    keepalive = [_is_keepalive(msg) for _, msg in commands]
    out['keepalive_commands_recorded'] = sum(keepalive)
    out['zero_commands_recorded'] = sum(1 for (_, msg), alive in zip(commands, keepalive)
                                        if not alive and len(msg.data) and not any(msg.data))
    out['trigger_events_recorded'] = len(events)
    if out['commands_sent'] and out['control_periods']:
        # Trigger events per period (the paper's figure), and messages on the wire per period.
        out['command_share'] = out['commands_sent'] / out['control_periods']
        out['wire_share'] = (out['commands_sent'] + (out['keepalive_commands'] or 0)
                             + (remote.get('zero_commands') or 0)) / out['control_periods']
    out.update(command_link(commands, events, remote))
    if table and 'lower0' in table:
        margins = [np.minimum(table[f'upper{j}'] - table[f'e1{j}'],
                              table[f'e1{j}'] - table[f'lower{j}'])
                   for j in range(2) if f'e1{j}' in table]
        out['constraint_margin_min'] = float(np.min(margins)) if margins else None
    out['hand_samples'] = {side: len(topics.get(f'/haptic/{side}/pose', []))
                           for side in ('left', 'right')}
    out['exit_statuses'] = statuses or {}
    out['duration'] = duration
    out.update(run_info or {})
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in out.items()}


def _is_keepalive(msg):
    """Tell whether an effort command is a keep-alive (labelled so by the remote)."""
    dim = msg.layout.dim
    return len(dim) > 0 and dim[0].label == KEEPALIVE_LABEL


def command_link(commands, events, remote):
    """
    Bytes/s on ``effort_controller/commands`` and the inter-event times of its messages.

    Bytes are the CDR payloads of all the recorded commands (trigger events, keep-alives and
    zeros: what the link carries) over their receive-time span; the inter-event times (s) are
    those of ``remote/trigger_events`` (remote time, one per trigger event).
    """
    from ppts_teleop.core.bag_io import jazzy_typestore

    out = {'command_bytes_per_s': None, 'command_inter_event_min': None,
           'command_inter_event_median': None, 'trigger': remote.get('trigger')}
    times = np.array([t for t, _ in commands])
    if times.size > 1 and times[-1] > times[0]:
        store = jazzy_typestore()
        size = sum(len(store.serialize_cdr(msg, 'std_msgs/msg/Float64MultiArray'))
                   for _, msg in commands)
        out['command_bytes_per_s'] = float(size / (times[-1] - times[0]))
    t_ev = np.array([msg.data[0] for _, msg in events if len(msg.data)])
    if t_ev.size > 1:
        gaps = np.diff(t_ev)
        out['command_inter_event_min'] = float(gaps.min())
        out['command_inter_event_median'] = float(np.median(gaps))
    return out


def _fmt(value):
    if value is None:
        return 'n/a'
    if isinstance(value, float):
        return f'{value:.3g}'
    return str(value)


def write_markdown(out, fig):
    """summary.md: the table a person reads first, then the plots."""
    rows = [
        ('‖z1‖ max for t > T (rad)', 'z1_max_after_T'),
        ('PPTS bound ε = √(2b/α) on ‖z1‖ (rad)', 'eps_bound'),
        ('‖e1‖ max for t > T (rad)', 'e1_max_after_T'),
        ('‖e2‖ max for t > T (rad/s)', 'e2_max_after_T'),
        ('constraint violations (control steps)', 'constraint_violations'),
        ('smallest constraint margin (rad)', 'constraint_margin_min'),
        ('effort commands sent', 'commands_sent'),
        ('control periods (periodic would send one each)', 'control_periods'),
        ('share of periods with a trigger event', 'command_share'),
        ('messages on effort_controller/commands per period (events, keep-alives, zeros)',
         'wire_share'),
        ('keep-alives sent (held command re-sent, no event)', 'keepalive_commands'),
        ('event trigger', 'trigger'),
        ('command inter-event time min (s)', 'command_inter_event_min'),
        ('command inter-event time median (s)', 'command_inter_event_median'),
        ('bytes per second on effort_controller/commands', 'command_bytes_per_s'),
        ('relay delay p50 (s)', 'relay_delay_p50'),
        ('relay delay p99 (s)', 'relay_delay_p99'),
        ("relay delay p99, the relay's own release − arrival (s)", 'relay_own_delay_p99'),
        ('device sample → effort command p50 (s)', 'e2e_latency_p50'),
        ('device sample → effort command p99 (s)', 'e2e_latency_p99'),
        ('control periods started > half a period late', 'deadline_misses'),
        ('control stalls (a period started > 10 ms after the one before)', 'control_stalls'),
        ('longest time between two control periods (s)', 'control_gap_max'),
        ('hand dropouts (hand-timeout events in the master)', 'hand_dropouts'),
        ('CPU of the whole stack (cores)', 'cpu_cores_total'),
    ]
    lines = ['# Teleoperation run', '',
             f"Run of {_fmt(fig.get('duration'))} s, {fig.get('layout', '?')} layout, "
             f"{fig.get('executor', '?')} executor, DDS over {fig.get('dds_transports', '?')}; "
             f"the remote's params {' + '.join(fig.get('remote_params_files', ['?']))}; "
             f"settling time T = {_fmt(fig.get('T'))} s. "
             'Guarantees are stated on z1 = e1 + Δkc (Theorem 1 bounds z1, not e1).', '',
             '| figure | value |', '|---|---|']
    lines += [f'| {label} | {_fmt(fig.get(key))} |' for label, key in rows]
    lines += ['', f"CPU cores per process (from /proc over the run): {fig.get('cpu_cores')}",
              '', f"Processes' exit statuses: {fig.get('exit_statuses')}", '',
              '![paths](paths.png)', '', '![tracking](tracking.png)', '',
              '![triggers](triggers.png)', '']
    (out / 'summary.md').write_text('\n'.join(lines))


def plot(out, topics):
    """paths.png, tracking.png, triggers.png."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t0 = min((rows[0][0] for rows in topics.values() if rows), default=0.0)
    fig, axes = plt.subplots(1, 3, figsize=(16, 5))
    for side, style in (('left', 'C0'), ('right', 'C1')):
        rows = topics.get(f'/haptic/{side}/pose', [])
        if rows:
            p = np.array([[m.pose.position.x, m.pose.position.y] for _, m in rows])
            axes[0].plot(p[:, 0], p[:, 1], style, lw=0.6, label=f'{side} hand')
    fused = topics.get('/master/command_pose', [])
    delayed = topics.get('/delayed/command_pose', [])
    if fused:
        p = np.array([[m.pose.position.x, m.pose.position.y] for _, m in fused])
        axes[0].plot(p[:, 0], p[:, 1], 'k', lw=1.2, label='fused (master)')
        tf = np.array([t for t, _ in fused]) - t0
        axes[2].plot(tf, p[:, 0], 'k', label='fused x')
    if delayed:
        p = np.array([[m.pose.position.x, m.pose.position.y] for _, m in delayed])
        td = np.array([t for t, _ in delayed]) - t0
        axes[2].plot(td, p[:, 0], 'C3--', label='delayed x (at remote)')
    axes[0].set(title='operator side (device frames / master)', xlabel='x (m)', ylabel='y (m)')
    axes[0].axis('equal')
    axes[0].legend(fontsize=8)
    table = controller_table(topics)
    ee = _end_effector_paths(table)
    if ee is not None:
        axes[1].plot(ee['desired'][:, 0], ee['desired'][:, 1], 'k', lw=1.2, label='desired')
        axes[1].plot(ee['actual'][:, 0], ee['actual'][:, 1], 'C2--', lw=1.0, label='SCARA tool')
        axes[1].axis('equal')
        axes[1].legend(fontsize=8)
    axes[1].set(title='remote side (robot base frame)', xlabel='x (m)', ylabel='y (m)')
    axes[2].set(title='command x against time: the link delay', xlabel='time (s)',
                ylabel='x (m)')
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / 'paths.png', dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 2, figsize=(14, 8), sharex=True)
    if table and 't' in table:
        t = table['t']
        for j in range(2):
            ax = axes[0][j]
            ax.plot(t, table[f'e1{j}'], 'C0', label=f'e1{j + 1}')
            ax.plot(t, table[f'lower{j}'], 'r--', lw=0.8, label='bounds')
            ax.plot(t, table[f'upper{j}'], 'r--', lw=0.8)
            ax.set(ylabel='rad', title=f'joint {j + 1}: position error and constraint')
            ax.set_yscale('symlog', linthresh=1e-3)
            ax.legend(fontsize=8)
            axes[1][j].plot(t, table[f'e2{j}'], 'C1', label=f'e2{j + 1}')
            axes[1][j].set(xlabel='PPTS time t (s)', ylabel='rad/s',
                           title=f'joint {j + 1}: velocity error')
            axes[1][j].set_yscale('symlog', linthresh=1e-2)
            axes[1][j].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / 'tracking.png', dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(12, 6), sharex=True)
    events = topics.get('/remote/trigger_events', [])
    if events:
        labels = events[0][1].layout.dim[0].label.split(',') if events[0][1].layout.dim else []
        rows = np.array([m.data for _, m in events if len(m.data) == len(labels)])
        if rows.size and 't' in labels:
            t_ev = rows[:, labels.index('t')]
            for j in range(2):
                key = f'fired{j}'
                if key in labels:
                    mask = rows[:, labels.index(key)] > 0.5
                    tj = t_ev[mask]
                    axes[0].vlines(tj, j + 0.6, j + 1.4, color=f'C{j}', lw=0.5)
                    if tj.size > 1:
                        axes[1].semilogy(tj[1:], np.diff(tj), '.', ms=3, color=f'C{j}',
                                         label=f'joint {j + 1}')
    axes[0].set(ylabel='joint', title='trigger instants (commands sent)', yticks=[1, 2])
    axes[1].set(xlabel='PPTS time t (s)', ylabel='inter-event interval (s)')
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / 'triggers.png', dpi=110)
    plt.close(fig)


def _end_effector_paths(table):
    """Desired and actual tool paths from the joint traces, by the SCARA's forward kinematics."""
    if not table or 'x10' not in table or 'x1d0' not in table:
        return None
    from ppts_teleop.core.scara import Scara

    scara = Scara()
    desired = np.array([scara.fk(np.array(q)) for q in zip(table['x1d0'], table['x1d1'])])
    actual = np.array([scara.fk(np.array(q)) for q in zip(table['x10'], table['x11'])])
    return {'desired': desired, 'actual': actual}


def write_report(out, bag, statuses=None, duration=None, run_info=None, until=None):
    """Write summary.json, summary.md and the plots for the run recorded in ``bag``."""
    out = Path(out)
    topics = read_run(bag)
    fig = figures(topics, statuses, duration, run_info, until)
    (out / 'summary.json').write_text(json.dumps(fig, indent=2, sort_keys=True))
    plot(out, topics)
    write_markdown(out, fig)
    return fig
