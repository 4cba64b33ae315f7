"""The main job: the whole teleoperation graph as separate processes, recorded, then a report.

``teleop_demo --out DIR [--duration S]`` starts the two haptic devices, the Kalman master, the
0.5 s relay, the SCARA remote and the SCARA plant (the same executables and params files that
``ros2 run`` uses) and the recorder, lets the simulated operator draw the circle, stops all
with SIGINT, and writes ``DIR/summary.md``, ``DIR/summary.json`` and PNG plots from the bag.
"""
import argparse
import json
import sys
import time

from ppts_teleop.tools.launcher import config_file, Graph, strip_ros_args

# Topics the demo records. Left out by default, to leave the 2 cores to the control loop:
# joint_states (the controller_state carries the joint positions at 100 Hz), the twists (the
# poses carry the same motion) and relay/achieved_delay (the delay is measured from the poses).
RECORDED = ['/haptic/left/pose', '/haptic/right/pose', '/master/command_pose',
            '/delayed/command_pose', '/effort_controller/commands', '/remote/controller_state',
            '/remote/trigger_events', '/remote/summary', '/diagnostics']

# The control loop (remote, plant) keeps the default priority; the rest yields to it.
BACKGROUND = 15

# Stop order: the operator first, the recorder last, so that it receives everything.
STOP_ORDER = [['haptic_left', 'haptic_right'], ['master'], ['relay'], ['remote', 'scara_sim',
              'remote_composed'], ['recorder']]


def parse_args(argv):
    """Command line of the demo."""
    parser = argparse.ArgumentParser(prog='teleop_demo', description=__doc__.splitlines()[0])
    parser.add_argument('--out', default='report', help='report folder (default: report)')
    parser.add_argument('--duration', type=float, default=20.0,
                        help='seconds of operator motion (default 20)')
    parser.add_argument('--separate', action='store_true',
                        help='run remote and scara_sim as two processes, the loop closed over '
                        'DDS (default: remote_composed, the plant in the remote\'s process)')
    parser.add_argument('--record-joint-states', action='store_true',
                        help='also record the 1 kHz joint_states topic')
    parser.add_argument('--quiet', action='store_true', help='no progress line')
    parser.add_argument('--two-host', action='store_true',
                        help='operator and robot side in two network namespaces joined by a '
                        'veth pair, DDS by unicast across it (needs root; see two_host.py)')
    parser.add_argument('--tls', action='store_true',
                        help='with --two-host: the link over TCP with TLS instead of plain UDP')
    args = parser.parse_args(strip_ros_args(argv))
    if not args.duration > 0:
        parser.error('--duration must be > 0')
    return args


def start_graph(graph, out, composed, record_joint_states):
    """Start recorder, plant, remote, relay, master and both devices; return the recorder."""
    topics = RECORDED + (['/joint_states'] if record_joint_states else [])
    recorder = graph.start('recorder', [*topics, '-o', out / 'bag', '-s', 'mcap'],
                           nice=BACKGROUND)
    if composed:
        graph.start('remote_composed', params_files=[config_file('remote.yaml'),
                                                     config_file('scara_sim.yaml')])
    else:
        graph.start('scara_sim', params_files=[config_file('scara_sim.yaml')])
        graph.start('remote', params_files=[config_file('remote.yaml')])
    graph.start('relay', params_files=[config_file('relay.yaml')], nice=BACKGROUND)
    graph.start('master', params_files=[config_file('master.yaml')], nice=BACKGROUND)
    for side in ('left', 'right'):
        graph.start('haptic_device', name=f'haptic_{side}', nice=BACKGROUND,
                    params_files=[config_file('haptic_device.yaml')], params={'side': side})
    return recorder


class Progress:
    """Listens to ``/remote/summary`` in this process and prints one progress line."""

    def __init__(self, quiet):
        from std_msgs.msg import String

        from ppts_teleop.tools.probe import Probe

        self.quiet = quiet
        self.probe = Probe('teleop_demo_progress', signal_handlers=False)
        self.summaries = self.probe.subscribe('/remote/summary', String, qos=10)

    @property
    def latest(self):
        """Return the remote's newest summary (dict; empty before the first)."""
        try:
            return json.loads(self.summaries[-1][1].data) if self.summaries else {}
        except ValueError:
            return {}

    def show(self, elapsed, duration):
        """Print the progress line."""
        if self.quiet:
            return
        s = self.latest
        line = f'\r[{elapsed:5.1f}/{duration:.0f} s]'
        if s:
            z1 = s.get('z1_max_after_T')
            line += (f" commands {s.get('commands_sent', 0)}/{s.get('control_periods', 0)}"
                     f" |z1| max after T {'-' if z1 is None else f'{z1:.2e}'}"
                     f" (eps {s.get('eps_bound')})"
                     f" violations {s.get('constraint_violations', 0)}")
        else:
            line += ' waiting for the remote...'
        sys.stdout.write(line.ljust(100))
        sys.stdout.flush()

    def close(self):
        """Shut the listener down."""
        self.probe.close()


def run(args, placement=None):
    """Run the graph, stop it, write the report; return the process exit status.

    ``placement``: see :class:`Graph` (where and with what environment each process runs).
    """
    from pathlib import Path

    from ppts_teleop.tools.teleop_report import write_report

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    bag = out / 'bag'
    if bag.exists():
        import shutil
        shutil.rmtree(bag)
    graph = Graph(out / 'logs', placement=placement)
    progress = None
    interrupted = False
    started = time.monotonic()
    try:
        start_graph(graph, out, not args.separate, args.record_joint_states)
        progress = Progress(args.quiet)
        while time.monotonic() - started < args.duration:
            time.sleep(0.5)
            progress.show(time.monotonic() - started, args.duration)
            dead = graph.dead()
            if dead:
                names = ', '.join(p.name for p in dead)
                print(f'\n[ERROR] ended early: {names} (logs in {out / "logs"})', file=sys.stderr)
                break
    except KeyboardInterrupt:
        interrupted = True
    finally:
        statuses = {}
        for group in STOP_ORDER:
            statuses.update(graph.stop(group))
        if progress is not None:
            progress.close()
    print()
    elapsed = time.monotonic() - started
    if interrupted and elapsed < 3.0:
        print('[teleop_demo] interrupted before the run had data; no report')
        return 0
    if not (bag / 'metadata.yaml').exists():
        print(f'[ERROR] the recorder left no bag in {bag} (see {out / "logs"})', file=sys.stderr)
        return 1
    summary = write_report(out, bag, statuses, duration=elapsed)
    print(f'[teleop_demo] report: {out / "summary.md"}')
    for key in ('z1_max_after_T', 'eps_bound', 'constraint_violations', 'commands_sent',
                'control_periods', 'relay_delay_p50', 'e2e_latency_p50'):
        print(f'  {key}: {summary.get(key)}')
    failed = {k: v for k, v in statuses.items() if v != 0}
    if failed:
        print(f'[ERROR] processes did not exit 0: {failed}', file=sys.stderr)
        return 1
    return 0


def main(argv=None):
    """Entry point of ``ros2 run ppts_teleop teleop_demo``."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    print(f'[teleop_demo] running the teleoperation graph for {args.duration:.0f} s '
          f'-> {args.out}', flush=True)
    if args.two_host:
        from ppts_teleop.tools.two_host import run_two_host
        sys.exit(run_two_host(args, run))
    try:
        sys.exit(run(args))
    except KeyboardInterrupt:
        sys.exit(0)
