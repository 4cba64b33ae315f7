"""
Benchmark of the master side: relay delay error at 100 Hz and CPU of the three processes.

Starts ``haptic_device`` (left and right), ``master`` and ``relay`` with their installed params
files (default rates: 200 Hz devices, 100 Hz master, 0.5 s relay), listens in this process to
``master/command_pose`` and ``delayed/command_pose``, pairs the messages by header stamp, and
reports the relay's delay error (receive time of the delayed copy - receive time of the original
- 0.5 s, first copy of each distinct stamp) as p50/p99 in milliseconds, the relay's own figures
from ``/diagnostics``, and the CPU share of one core of each process, read from
``/proc/<pid>/stat`` (utime + stime) over the measuring window. Uses the inherited
ROS_DOMAIN_ID (discovery kept on this host).
"""
import os
import tempfile
import time

import numpy as np

from ppts_teleop.nodes.background import BackgroundNode as Probe
from ppts_teleop.tools.launcher import config_file, Graph

__all__ = ['cpu_seconds', 'run']

_CLK_TCK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid):
    """User + system CPU time (s) consumed so far by process ``pid`` (from /proc/<pid>/stat)."""
    with open(f'/proc/{pid}/stat') as handle:
        fields = handle.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / _CLK_TCK      # utime, stime (fields 14, 15)


def _listen(probe):
    """On ``probe``: receive both command streams and the relay's diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped

    received = {'master': {}, 'delayed': {}, 'master_all': []}
    diagnostics = {}

    def keep(which):
        def callback(msg):
            key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
            now = time.monotonic()
            received[which].setdefault(key, now)
            if which == 'master':
                received['master_all'].append(now)
        return callback

    def on_diag(msg):
        for status in msg.status:
            if status.hardware_id == 'relay':
                diagnostics.update({kv.key: kv.value for kv in status.values})

    node = probe.node
    node.create_subscription(PoseStamped, 'master/command_pose', keep('master'), 100)
    node.create_subscription(PoseStamped, 'delayed/command_pose', keep('delayed'), 100)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    return received, diagnostics


def run(duration=6.0, warmup=4.0, delay=0.5):
    """Run the graph for ``warmup`` + ``duration`` seconds and return the figures (dict)."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    graph = Graph(tempfile.mkdtemp(prefix='bench_relay_'))
    probe = Probe('bench_relay_probe')
    received, diagnostics = _listen(probe)
    figures = {}
    try:
        graph.start('relay', params_files=[config_file('relay.yaml')], params={'delay': delay})
        graph.start('master', params_files=[config_file('master.yaml')])
        for side in ('left', 'right'):
            graph.start('haptic_device', name=f'haptic_{side}',
                        params_files=[config_file('haptic_device.yaml')], params={'side': side})
        time.sleep(warmup)
        procs = {p.name: p.proc.pid for p in graph.processes}
        start = {name: cpu_seconds(pid) for name, pid in procs.items()}
        t0 = time.monotonic()
        time.sleep(duration)
        window = time.monotonic() - t0
        for name, pid in procs.items():
            figures[f'cpu_share_{name}'] = round((cpu_seconds(pid) - start[name]) / window, 3)
        time.sleep(delay + 0.5)
    finally:
        statuses = graph.stop()
        probe.close()
    pairs = [(received['delayed'][k] - t, t) for k, t in received['master'].items()
             if k in received['delayed'] and t >= t0 and t <= t0 + window]
    error = np.array([d for d, _ in pairs]) - delay
    figures['commands_paired'] = len(pairs)
    in_window = [t for t in received['master_all'] if t0 <= t <= t0 + window]
    figures['command_rate_hz'] = round(len(in_window) / window, 1)
    # a tick without a new hand sample repeats the previous stamp: pairs use distinct stamps
    figures['distinct_command_stamps_hz'] = round(len(pairs) / window, 1)
    if error.size:
        p50, p99 = np.percentile(error, [50, 99])
        figures['relay_delay_error_p50_ms'] = round(float(1e3 * p50), 3)
        figures['relay_delay_error_p99_ms'] = round(float(1e3 * p99), 3)
        figures['relay_delay_error_max_ms'] = round(float(1e3 * error.max()), 3)
        figures['relay_delay_late_10ms_fraction'] = round(float(np.mean(error > 0.010)), 4)
    for key in ('delay_p50_s', 'delay_p99_s', 'stamp_delay_p50_s', 'stamp_delay_p99_s',
                'overflow', 'lost'):
        if key in diagnostics:
            figures[f'relay_reported_{key}'] = diagnostics[key]
    figures['exit_statuses'] = statuses
    return figures


if __name__ == '__main__':
    for name, value in run().items():
        print(f'{name}: {value}')
