"""
Benchmark of the remote side: CPU share, loop jitter and the cost of the DDS hop.

Runs the installed ``remote`` and ``scara_sim`` executables at their default rates, first as two
processes (joint_states and effort commands cross DDS between processes), then composed in one
process (``remote_composed``), each fed by an in-process publisher of delayed command poses of
the paper's 9 cm circle at 100 Hz. Measures per configuration: CPU share of each process (from
/proc, in units of one core), the control-loop period p50/p99, the feedback age (control time
minus the stamp of the joint state used) p50/p99, accuracy (max |z1|, |e1| after T), trigger
counts, deadline misses and e2e latency, read from ``remote/summary``. Each layout runs on both
executors (``PPTS_EXECUTOR`` = ``events``, ``single``).

Needs the shell set-up of a ROS run (AMENT_PREFIX_PATH, install/setup.bash). Uses
ROS_DOMAIN_ID from the environment (default 42) on localhost only.
"""
import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import threading
import time

from ppts_teleop.nodes.runtime import EXECUTOR_ENV
from ppts_teleop.tools.launcher import cpu_seconds

PACKAGE = 'ppts_teleop'
CIRCLE_RADIUS = 0.09   # m, Section IV.B
CIRCLE_PERIOD = 4.0    # s
RELAY_DELAY = 0.5      # s, stamps lag the publication as after the relay


def _prefix():
    for entry in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if entry and (Path(entry) / 'lib' / PACKAGE).is_dir():
            return Path(entry)
    raise RuntimeError('ppts_teleop is not on AMENT_PREFIX_PATH: source install/setup.bash')


class _PosePublisher:
    """In-process rclpy node: delayed circle poses at 100 Hz; keeps the latest remote summary."""

    def __init__(self):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from geometry_msgs.msg import PoseStamped
        from std_msgs.msg import String
        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('bench_remote_poses', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.summary = None
        self._PoseStamped = PoseStamped
        self.pub = self.node.create_publisher(PoseStamped, 'delayed/command_pose', 100)
        self.node.create_subscription(String, 'remote/summary', self._on_summary, 10)
        self.node.create_timer(0.01, self._on_timer)
        self._running = True
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while self._running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def _on_summary(self, msg):
        self.summary = json.loads(msg.data)

    def _on_timer(self):
        now = self.node.get_clock().now()
        stamp_ns = now.nanoseconds - int(RELAY_DELAY * 1e9)
        phase = 2.0 * math.pi * (stamp_ns * 1e-9 % CIRCLE_PERIOD) / CIRCLE_PERIOD
        msg = self._PoseStamped()
        msg.header.frame_id = 'master'
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10 ** 9)
        msg.pose.position.x = CIRCLE_RADIUS * math.cos(phase)
        msg.pose.position.y = CIRCLE_RADIUS * math.sin(phase)
        msg.pose.orientation.w = 1.0
        self.pub.publish(msg)

    def close(self):
        """Stop and shut the context down."""
        self._running = False
        self._thread.join(2.0)
        self.node.destroy_node()
        self.executor.shutdown(timeout_sec=0.5)
        self._rclpy.try_shutdown(context=self.context)


def _start(exe, params_files, log_dir, executor):
    cmd = [str(_prefix() / 'lib' / PACKAGE / exe), '--ros-args']
    for path in params_files:
        cmd += ['--params-file', str(path)]
    log = open(Path(log_dir) / f'{exe}.log', 'wb')
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            env=dict(os.environ, **{EXECUTOR_ENV: executor}))


def _stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(10.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait(5.0)


def _measure(layout, duration, warmup, executor='events'):
    """Run one layout ('separate' or 'composed') on ``executor``; return its figures."""
    config = _prefix() / 'share' / PACKAGE / 'config'
    sim_yaml, remote_yaml = config / 'scara_sim.yaml', config / 'remote.yaml'
    log_dir = tempfile.mkdtemp(prefix=f'bench_remote_{layout}_')
    poses = _PosePublisher()
    if layout == 'separate':
        procs = {'scara_sim': _start('scara_sim', [sim_yaml], log_dir, executor),
                 'remote': _start('remote', [remote_yaml], log_dir, executor)}
    else:
        procs = {'remote_composed': _start('remote_composed', [sim_yaml, remote_yaml],
                                           log_dir, executor)}
    try:
        time.sleep(warmup)
        cpu0 = {name: cpu_seconds(p.pid) for name, p in procs.items()}
        w0 = time.monotonic()
        time.sleep(duration)
        cpu1 = {name: cpu_seconds(p.pid) for name, p in procs.items()}
        wall = time.monotonic() - w0
        time.sleep(1.2)  # one more summary
        summary = poses.summary or {}
    finally:
        codes = {name: _stop(p) for name, p in procs.items()}
        poses.close()
    out = {f'cpu_{name}': (cpu1[name] - cpu0[name]) / wall for name in procs}
    out['exit_codes'] = codes
    for key in ('control_periods', 'commands_sent', 'trigger_counts', 'constraint_violations',
                'z1_max_after_T', 'e1_max_after_T', 'e2_max_after_T', 'eps_bound',
                'control_period_p50', 'control_period_p99', 'feedback_age_p50',
                'feedback_age_p99', 'e2e_latency_p50', 'e2e_latency_p99', 'deadline_misses'):
        out[key] = summary.get(key)
    if summary.get('control_periods'):
        out['event_share'] = summary['commands_sent'] / summary['control_periods']
    out['log_dir'] = log_dir
    return out


def run(duration=8.0, warmup=4.0) -> dict:
    """Measure both layouts on both executors; return {'separate/events': {...}, ...}."""
    os.environ.setdefault('ROS_DOMAIN_ID', '42')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return {f'{layout}/{executor}': _measure(layout, duration, warmup, executor)
            for executor in ('events', 'single') for layout in ('separate', 'composed')}


def main():
    """Print the figures as JSON."""
    json.dump(run(), sys.stdout, indent=2)
    print()


if __name__ == '__main__':
    main()
