"""
Benchmark: CPU of each process of the whole stack at default rates, as in ``make demo``.

For each layout (``separate``: remote and scara_sim over DDS; ``composed``: remote_composed),
each executor (``events``, ``single``) and with SCHED_FIFO for the timed path or without
(``rt0``), starts the demo's graph (devices, master, relay, remote,
plant, recorder; the same params files and priorities), lets it run ``warmup`` s, then reads each
process's user + system CPU time from ``/proc/<pid>/stat`` over ``duration`` s. The remote's
self-report (``remote/summary``: violations, ``|z1|`` after T, deadline misses, device -> effort
latency) and the relay's and master's ``/diagnostics`` (delay p99, hand dropouts) are read by a
listener in this process at the end. CPU figures are robust to other load; latencies are not.
"""
from pathlib import Path
import tempfile
import time

from ppts_teleop.nodes.runtime import EXECUTOR_ENV
from ppts_teleop.tools.launcher import cpu_shares, Graph
from ppts_teleop.tools.teleop_demo import REALTIME_PRIORITY, start_graph

CONFIGS = [('separate', 'events', REALTIME_PRIORITY), ('separate', 'events', 0),
           ('composed', 'events', REALTIME_PRIORITY), ('separate', 'single', REALTIME_PRIORITY),
           ('composed', 'single', REALTIME_PRIORITY)]
REMOTE_KEYS = ('constraint_violations', 'z1_max_after_T', 'eps_bound', 'deadline_misses',
               'control_periods', 'commands_sent', 'e2e_latency_p99', 'feedback_age_p99')


class _Listener:
    """Newest remote summary and the relay's and master's diagnostics, in this process."""

    def __init__(self):
        import json

        from diagnostic_msgs.msg import DiagnosticArray
        from std_msgs.msg import String

        from ppts_teleop.nodes.background import BackgroundNode as Probe

        self.probe = Probe('bench_stack_listener')
        self.summary, self.diagnostics = {}, {}

        def on_summary(msg):
            self.summary = json.loads(msg.data)

        def on_diagnostics(msg):
            for status in msg.status:
                self.diagnostics[status.hardware_id] = {kv.key: kv.value for kv in status.values}

        self.probe.node.create_subscription(String, 'remote/summary', on_summary, 10)
        self.probe.node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 50)

    def wait_remote(self, timeout=30.0):
        """Wait (at most ``timeout`` s) for the remote's first summary."""
        deadline = time.monotonic() + timeout
        while not self.summary and time.monotonic() < deadline:
            time.sleep(0.1)

    def close(self):
        """Stop listening."""
        self.probe.close()


def measure(layout='separate', executor='events', duration=8.0, warmup=6.0,
            realtime_priority=REALTIME_PRIORITY):
    """Return one configuration's figures: cores per process and of the stack, loop figures."""
    import os

    out = tempfile.mkdtemp(prefix=f'bench_stack_{layout}_{executor}_')
    env = dict(os.environ, **{EXECUTOR_ENV: executor})
    graph = Graph(f'{out}/logs', env=env)
    listener = _Listener()
    try:
        start_graph(graph, Path(out), composed=layout == 'composed', record_joint_states=False,
                    realtime_priority=realtime_priority, remote_ready=listener.wait_remote)
        time.sleep(warmup)
        before, t0 = graph.cpu_times(), time.monotonic()
        time.sleep(duration)
        after, t1 = graph.cpu_times(), time.monotonic()
        time.sleep(1.2)  # one more summary and diagnostics round
    finally:
        statuses = graph.stop()
        listener.close()
    shares = cpu_shares(before, after, t1 - t0)
    figures = {f'cpu_{name}': value for name, value in sorted(shares.items())}
    figures['cpu_whole_stack'] = round(sum(shares.values()), 3)
    figures.update({key: listener.summary.get(key) for key in REMOTE_KEYS})
    relay = listener.diagnostics.get('relay', {})
    for key in ('delay_p99_s', 'stamp_delay_p99_s'):
        figures[f'relay_{key}'] = float(relay[key]) if key in relay else None
    master = listener.diagnostics.get('master', {})
    figures['hand_dropouts'] = int(master['hand_dropouts']) if 'hand_dropouts' in master else None
    figures['exit_statuses'] = statuses
    return figures


def run(duration=8.0, warmup=6.0, configs=CONFIGS):
    """
    Measure every (layout, executor, FIFO priority) of ``configs``.

    Returns {'layout/executor/rtN': figures}.
    """
    return {f'{layout}/{executor}/rt{rt}': measure(layout, executor, duration, warmup, rt)
            for layout, executor, rt in configs}


if __name__ == '__main__':
    for config, figures in run().items():
        print(f'== {config}')
        for key, value in figures.items():
            print(f'  {key}: {value}')
