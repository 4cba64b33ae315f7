"""
The main job: the whole teleoperation graph as separate processes, recorded, then a report.

``teleop_demo --out DIR [--duration S]`` starts the two haptic devices, the Kalman master, the
0.5 s relay, the SCARA remote and the SCARA plant (the same executables and params files that
``ros2 run`` uses; the loop remote -> effort_controller/commands -> scara_sim -> joint_states ->
remote closed over DDS) and the recorder, lets the simulated operator draw the circle, stops all
with SIGINT, and writes ``DIR/summary.md``, ``DIR/summary.json`` and PNG plots from the bag.
``--composed`` runs ``remote_composed`` (the plant in the remote's process) instead;
``--executor single`` the nodes on rclpy's SingleThreadedExecutor instead of the EventsExecutor.
The CPU time of every process is read from /proc over the run (``cpu_cores`` in summary.json).
On one host the graph's DDS runs over UDPv4 loopback only (``--transports``, Fast DDS's
``FASTDDS_BUILTIN_TRANSPORTS``): its shared-memory transport opens a peer's port in the
sending thread, and that open waited 333 ms for the port's health check, in the remote's
control callback (docs/performance.md, "Stalls of the remote").
"""
import argparse
import json
import os
import sys
import time

from ppts_teleop.nodes.runtime import EXECUTOR_ENV, EXECUTORS
from ppts_teleop.tools.launcher import config_file, cpu_shares, Graph, strip_ros_args

# Topics the demo records. Left out by default, to leave the 2 cores to the control loop:
# joint_states (the controller_state carries the joint positions at 100 Hz), the twists (the
# poses carry the same motion) and relay/achieved_delay (the delay is measured from the poses).
RECORDED = ['/haptic/left/pose', '/haptic/right/pose', '/master/command_pose',
            '/delayed/command_pose', '/effort_controller/commands', '/remote/controller_state',
            '/remote/trigger_events', '/remote/summary', '/diagnostics']

# The recorder yields the CPU to the rest (niceness); the timed path (plant, remote, relay)
# asks for SCHED_FIFO at this priority where permitted (--realtime-priority, 0: off), the remote
# (the controller, whose deadline is counted) REMOTE_PRIORITY_STEP above the plant and relay:
# when both are runnable the controller's period goes first (docs/performance.md, phase 9).
BACKGROUND = 15
REALTIME_PRIORITY = 10
# The remote's params on top of remote.yaml in the demo and bench_stack (config/remote_demo.yaml).
REMOTE_OVERLAY = 'remote_demo.yaml'
REMOTE_PRIORITY_STEP = 10
# remote_composed: joint_states (not the control path there) every 10th control period.
OBSERVATION_DECIMATION = 10

# Fast DDS's built-in transports of the graph on one host (--transports): UDPv4 only, no
# shared memory (module doc). Fast DDS reads the choice from this variable.
TRANSPORTS_ENV = 'FASTDDS_BUILTIN_TRANSPORTS'
TRANSPORTS = 'UDPv4'

# CPU is measured from this many seconds into the motion (the devices' start-up left out).
CPU_FROM = 2.0

# The line each node logs at the end of its start-up (its node, hence its DDS participant,
# exists; remote_composed makes its remote last). The graph waits for it, process by process.
READY_LINE = {'remote': 'remote: ', 'remote_composed': 'remote: ', 'scara_sim': 'scara_sim: ',
              'relay': 'delaying ', 'master': 'fusing ', 'haptic_left': 'left hand: ',
              'haptic_right': 'right hand: '}
READY_TIMEOUT = 60.0

# Stop order: the operator first, the controller before its plant (no stale-feedback stop at
# the end), the recorder last, so that it receives everything.
STOP_ORDER = [['haptic_left', 'haptic_right'], ['master'], ['relay'], ['remote',
              'remote_composed'], ['scara_sim'], ['recorder']]


def parse_args(argv):
    """Command line of the demo."""
    parser = argparse.ArgumentParser(prog='teleop_demo', description=__doc__.splitlines()[0])
    parser.add_argument('--out', default='report', help='report folder (default: report)')
    parser.add_argument('--duration', type=float, default=20.0,
                        help='seconds of operator motion (default 20)')
    layout = parser.add_mutually_exclusive_group()
    layout.add_argument('--separate', dest='composed', action='store_false',
                        help='remote and scara_sim as two processes, the loop closed over DDS '
                        '(the default)')
    layout.add_argument('--composed', dest='composed', action='store_true',
                        help="remote_composed: the plant in the remote's process")
    parser.set_defaults(composed=False)
    parser.add_argument('--executor', choices=EXECUTORS, default=None,
                        help=f'executor of every node (default: ${EXECUTOR_ENV} or events)')
    parser.add_argument('--realtime-priority', type=int, default=REALTIME_PRIORITY,
                        metavar='N', help='SCHED_FIFO priority 1..99 of plant and relay where '
                        f'the system permits it, the remote {REMOTE_PRIORITY_STEP} above '
                        f'(default {REALTIME_PRIORITY}; 0: off)')
    parser.add_argument('--record-joint-states', action='store_true',
                        help='also record the 1 kHz joint_states topic')
    parser.add_argument('--quiet', action='store_true', help='no progress line')
    parser.add_argument('--remote-overlay', default=REMOTE_OVERLAY, metavar='FILE',
                        help='a params file of the remote read after remote.yaml (default: '
                        f'config/{REMOTE_OVERLAY}, the dynamic trigger at lower gains; '
                        "'': remote.yaml alone, the paper's static trigger)")
    parser.add_argument('--trigger', choices=('periodic', 'static', 'dynamic'), default=None,
                        help='the event trigger of the remote (default: that of the overlay, '
                        'else of remote.yaml)')
    parser.add_argument('--remote-param', action='append', default=[], metavar='NAME:=VALUE',
                        help='override a parameter of the remote, nested names dotted '
                        '(controller.budget2:=0.2, trigger.beta:=[0.3,0.3]; repeatable)')
    parser.add_argument('--transports', default=None, metavar='KIND',
                        help=f'Fast DDS built-in transports of the graph on one host, as '
                        f'{TRANSPORTS_ENV} takes them (DEFAULT: UDPv4 and shared memory; default: '
                        f'${TRANSPORTS_ENV} if set, else {TRANSPORTS}); the two-host runs use '
                        f'their XML profiles')
    parser.add_argument('--two-host', action='store_true',
                        help='operator and robot side in two network namespaces joined by a '
                        'veth pair, DDS by unicast across it (needs root; see two_host.py)')
    parser.add_argument('--tls', action='store_true',
                        help='with --two-host: the link over TCP with TLS instead of plain UDP')
    args = parser.parse_args(strip_ros_args(argv))
    if not args.duration > 0:
        parser.error('--duration must be > 0')
    if any(':=' not in item for item in args.remote_param):
        parser.error('--remote-param takes NAME:=VALUE')
    return args


def wait_ready(launched, timeout=READY_TIMEOUT):
    """
    Wait until each process in ``launched`` has logged its start-up line (:data:`READY_LINE`).

    One that has not within ``timeout`` s is named on stderr, and the run goes on. Under load a
    node's start-up can take longer than a short run.
    """
    deadline = time.monotonic() + timeout
    for proc in launched:
        if not proc.wait_logged(READY_LINE[proc.name], max(0.0, deadline - time.monotonic())):
            print(f'[teleop_demo] {proc.name} did not report its start-up in {timeout:.0f} s '
                  f'(log: {proc.log_path})', file=sys.stderr)


def remote_priority(realtime_priority: int) -> int:
    """Return the remote's SCHED_FIFO priority for the plant's and relay's (0: off)."""
    if realtime_priority <= 0:
        return 0
    return min(99, realtime_priority + REMOTE_PRIORITY_STEP)


def start_graph(graph, out, composed, record_joint_states, realtime_priority=0,
                remote_ready=None, remote_params=None, robot_first=False,
                remote_overlay=REMOTE_OVERLAY):
    """
    Start recorder, plant, remote, relay, master and both devices; return the recorder.

    ``realtime_priority`` > 0 asks SCHED_FIFO at that priority for the timed path (plant and
    relay; the remote :func:`remote_priority`), where the system permits it (else each says so
    once and runs on). The operator side starts once ``remote_ready()`` returns (if given), so
    that the remote side's start-up does not starve the devices, and this returns once the
    operator's processes have started up (:func:`wait_ready`). ``remote_params`` override the
    remote's parameters, and ``remote_overlay`` (a params file in config/, '' for none) comes
    after remote.yaml. ``robot_first`` (two hosts): the robot's processes start up before
    the recorder and everything else of the operator's side start (docs/deployment.md, step 4).
    """
    topics = RECORDED + (['/joint_states'] if record_joint_states else [])

    def start_recorder():
        return graph.start('recorder', [*topics, '-o', out / 'bag', '-s', 'mcap'],
                           nice=BACKGROUND)
    recorder = None if robot_first else start_recorder()
    timed = {'realtime_priority': realtime_priority} if realtime_priority else {}
    controller = {'realtime_priority': remote_priority(realtime_priority)} if timed else {}
    remote_files = [config_file('remote.yaml')] + \
        ([config_file(remote_overlay)] if remote_overlay else [])
    if composed:  # joint_states is for tools only there: decimated as controller_state is
        robot = [graph.start('remote_composed', params_files=[*remote_files,
                                                              config_file('scara_sim.yaml')],
                             params={**controller,
                                     'observation_decimation': OBSERVATION_DECIMATION,
                                     **(remote_params or {})})]
    else:
        robot = [graph.start('scara_sim', params_files=[config_file('scara_sim.yaml')],
                             params=timed),
                 graph.start('remote', params_files=remote_files,
                             params={**controller, **(remote_params or {})})]
    if robot_first:
        wait_ready(robot)
        recorder = start_recorder()
    if remote_ready is not None:
        remote_ready()
    operator = [graph.start('relay', params_files=[config_file('relay.yaml')], params=timed),
                graph.start('master', params_files=[config_file('master.yaml')])]
    for side in ('left', 'right'):
        operator.append(graph.start('haptic_device', name=f'haptic_{side}',
                                    params_files=[config_file('haptic_device.yaml')],
                                    params={'side': side}))
    wait_ready(operator)
    return recorder


class Progress:
    """Listens to ``/remote/summary`` in this process and prints one progress line."""

    def __init__(self, quiet, start=True):
        """Listen from now on, or (``start=False``) from :meth:`start` on."""
        self.quiet = quiet
        self.probe = None
        self.summaries = []
        if start:
            self.start()

    def start(self):
        """Make the listener's node (its DDS participant)."""
        from std_msgs.msg import String

        from ppts_teleop.nodes.background import BackgroundNode

        if self.probe is None:
            self.probe = BackgroundNode('teleop_demo_progress', signal_handlers=False)
            self.summaries = self.probe.subscribe('/remote/summary', String, qos=10)

    @property
    def latest(self):
        """Return the remote's newest summary (dict; empty before the first)."""
        try:
            return json.loads(self.summaries[-1][1].data) if self.summaries else {}
        except ValueError:
            return {}

    def wait_remote(self, timeout=30.0):
        """Wait (at most ``timeout`` s) for the remote's first summary."""
        self.start()
        deadline = time.monotonic() + timeout
        while not self.summaries and time.monotonic() < deadline:
            time.sleep(0.1)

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
        if self.probe is not None:
            self.probe.close()


def run(args, placement=None, robot_first=False):
    """
    Run the graph, stop it, write the report; return the process exit status.

    ``placement``: see :class:`Graph` (where and with what environment each process runs);
    ``robot_first``: see :func:`start_graph` (the progress listener then starts after the
    robot's processes too).
    """
    from pathlib import Path

    from ppts_teleop.tools.teleop_report import write_report

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    bag = out / 'bag'
    if bag.exists():
        import shutil
        shutil.rmtree(bag)
    env = dict(os.environ)
    if args.executor:
        env[EXECUTOR_ENV] = args.executor
    if placement is None:   # one host (the two-host runs place each side with its profile)
        env[TRANSPORTS_ENV] = args.transports or env.get(TRANSPORTS_ENV) or TRANSPORTS
    graph = Graph(out / 'logs', env=env, placement=placement)
    progress = None
    interrupted = False
    cpu = {}
    started = time.monotonic()
    try:
        remote_params = dict(item.split(':=', 1) for item in args.remote_param)
        if args.trigger:
            remote_params['trigger.kind'] = args.trigger
        progress = Progress(args.quiet, start=not robot_first)
        start_graph(graph, out, args.composed, args.record_joint_states,
                    args.realtime_priority, remote_ready=progress.wait_remote,
                    remote_params=remote_params, robot_first=robot_first,
                    remote_overlay=args.remote_overlay)
        started = time.monotonic()  # the operator's side runs from now
        while time.monotonic() - started < args.duration:
            time.sleep(0.5)
            progress.show(time.monotonic() - started, args.duration)
            if 'before' not in cpu and time.monotonic() - started > CPU_FROM:
                cpu['before'], cpu['t0'] = graph.cpu_times(), time.monotonic()
            dead = graph.dead()
            if dead:
                names = ', '.join(p.name for p in dead)
                print(f'\n[ERROR] ended early: {names} (logs in {out / "logs"})', file=sys.stderr)
                break
    except KeyboardInterrupt:
        interrupted = True
    finally:
        stop_wall = time.time()  # hand dropouts are counted up to here (not the stop's)
        if 'before' in cpu:
            cpu['after'], cpu['t1'] = graph.cpu_times(), time.monotonic()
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
    run_info = {'layout': 'composed' if args.composed else 'separate',
                'executor': env.get(EXECUTOR_ENV, 'events'),
                'dds_transports': env.get(TRANSPORTS_ENV, 'DEFAULT'),
                'realtime_priority': args.realtime_priority,
                'remote_realtime_priority': remote_priority(args.realtime_priority),
                'remote_params_files': ['remote.yaml'] + ([args.remote_overlay]
                                                          if args.remote_overlay else [])}
    if 'after' in cpu:
        shares = cpu_shares(cpu['before'], cpu['after'], cpu['t1'] - cpu['t0'])
        run_info.update(cpu_cores=shares, cpu_cores_total=round(sum(shares.values()), 3),
                        cpu_window_s=round(cpu['t1'] - cpu['t0'], 2))
    summary = write_report(out, bag, statuses, duration=elapsed, run_info=run_info,
                           until=stop_wall)
    print(f'[teleop_demo] report: {out / "summary.md"}')
    for key in ('layout', 'z1_max_after_T', 'eps_bound', 'constraint_violations',
                'commands_sent', 'control_periods', 'deadline_misses', 'control_stalls',
                'control_gap_max', 'hand_dropouts',
                'relay_delay_p50', 'relay_delay_p99', 'e2e_latency_p50', 'e2e_latency_p99',
                'cpu_cores_total', 'cpu_cores'):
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
