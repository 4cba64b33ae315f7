"""
Micro-benchmark: CPU of a 1 kHz JointState publisher process and its subscriber process.

One option varied at a time from a base (publisher and subscriber RELIABLE, depth 10, messages
converted by rclpy, Fast DDS's default transports, the subscriber only counts): the subscriber's
reliability and depth, the transports (``FASTDDS_BUILTIN_TRANSPORTS``), a pre-serialized CDR
image published as bytes (:mod:`ppts_teleop.core.cdr`), a raw subscription unpacked by the codec,
and a subscriber that runs a "control period" on its own 1 kHz timer against one driven by the
arrivals. Each process spins an EventsExecutor, as the nodes do; its user + system CPU time is
read from ``/proc/<pid>/stat`` over ``duration`` s after ``warmup`` s (robust to other load).

``python -m ppts_teleop.bench.pubsub [duration]`` prints one line per configuration.
"""
import os
import signal
import subprocess
import sys
import time

BASE = {'sub_reliability': 'reliable', 'sub_depth': 10, 'transports': '', 'raw_pub': False,
        'raw_sub': False, 'period': 'none'}
CONFIGS = [
    ('base', {}),
    ('sub best effort', {'sub_reliability': 'best_effort'}),
    ('sub depth 1', {'sub_depth': 1}),
    ('sub best effort, depth 1', {'sub_reliability': 'best_effort', 'sub_depth': 1}),
    ('SHM only', {'transports': 'SHM'}),
    ('UDPv4 only', {'transports': 'UDPv4'}),
    ('publish CDR bytes', {'raw_pub': True}),
    ('raw subscription + codec', {'raw_sub': True}),
    ('bytes + raw subscription', {'raw_pub': True, 'raw_sub': True}),
    ('period on own 1 kHz timer', {'period': 'timer'}),
    ('period on arrival', {'period': 'arrival'}),
]
NAMES = ('scara_joint1', 'scara_joint2')
RATE = 1000.0


def _child(role, options):
    """Run the publisher or subscriber until SIGINT/SIGTERM."""
    import rclpy
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from rclpy.task import Future
    from sensor_msgs.msg import JointState

    from ppts_teleop.core.cdr import CdrError, JointStateCodec

    stop = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.append(1))
    # SIGUSR1: print the count of messages sent or received so far (the window's ends)
    signal.signal(signal.SIGUSR1, lambda *_: print(state['n' if role == 'pub' else 'received'],
                                                   flush=True))
    state = {'n': 0, 'received': 0, 'q': (0.0, 0.0)}
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node(f'bench_{role}')
    codec = JointStateCodec(NAMES)
    if role == 'pub':
        pub = node.create_publisher(JointState, 'bench_joint_states', 10)
        msg = JointState(name=list(NAMES))
        clock = node.get_clock()

        def tick():
            sec, nanosec = divmod(clock.now().nanoseconds, 1_000_000_000)
            q, dq, effort = [0.1 * state['n'], 0.2], [0.3, 0.4], [0.5, 0.6]
            state['n'] += 1
            if options['raw_pub']:
                pub.publish(codec.pack(sec, nanosec, q, dq, effort))
                return
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
            msg.position, msg.velocity, msg.effort = q, dq, effort
            pub.publish(msg)

        node.create_timer(1.0 / RATE, tick)
    else:
        qos = QoSProfile(depth=options['sub_depth'], reliability=(
            ReliabilityPolicy.BEST_EFFORT if options['sub_reliability'] == 'best_effort'
            else ReliabilityPolicy.RELIABLE))

        def period():   # the stand-in of a control period: read the newest state
            state['n'] += 1
            return state['q'][0] + 1.0

        def on_state(msg):
            state['received'] += 1
            if options['raw_sub']:
                try:
                    state['q'] = codec.unpack(msg).position
                except CdrError:
                    state['q'] = tuple(deserialize_message(msg, JointState).position)
            else:
                state['q'] = msg.position
            if options['period'] == 'arrival':
                period()

        node.create_subscription(JointState, 'bench_joint_states', on_state, qos,
                                 raw=options['raw_sub'])
        if options['period'] == 'timer':
            node.create_timer(1.0 / RATE, period)
    executor = EventsExecutor()
    executor.add_node(node)
    never = Future()
    while not stop:
        executor.spin_until_future_complete(never, timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()


def _cpu_seconds(pid):
    """User + system CPU time (s) of process ``pid`` from /proc."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def measure(options, duration=6.0, warmup=3.0, domain=None):
    """Return {'pub': cores, 'sub': cores} of one configuration (``options`` over BASE)."""
    opts = dict(BASE, **options)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain if domain is not None else
                                             100 + os.getpid() % 100))
    if opts['transports']:
        env['FASTDDS_BUILTIN_TRANSPORTS'] = opts['transports']
    else:
        env.pop('FASTDDS_BUILTIN_TRANSPORTS', None)
    args = [f'{k}={v}' for k, v in opts.items()]
    procs = {role: subprocess.Popen([sys.executable, '-m', 'ppts_teleop.bench.pubsub',
                                     '--child', role, *args], env=env,
                                    stdout=subprocess.PIPE, text=True)
             for role in ('sub', 'pub')}
    try:
        time.sleep(warmup)
        before = _sample(procs)
        t0 = time.monotonic()
        time.sleep(duration)
        after = _sample(procs)
        elapsed = time.monotonic() - t0
    finally:
        for p in procs.values():
            p.send_signal(signal.SIGINT)
        outputs = {}
        for role, p in procs.items():
            try:
                outputs[role] = p.communicate(timeout=5)[0]
            except subprocess.TimeoutExpired:
                p.kill()
                outputs[role] = ''
    figures = {}
    for role in procs:
        counts = [int(n) for n in outputs[role].split()]
        cpu = after[role] - before[role]
        figures[role] = round(cpu / elapsed, 3)
        messages = counts[1] - counts[0] if len(counts) == 2 else 0
        figures[f'{role}_us'] = round(1e6 * cpu / messages, 1) if messages else None
        figures[f'{role}_rate'] = round(messages / elapsed)
    return figures


def _sample(procs):
    """CPU seconds of each process now, and have each print its message count."""
    cpu = {r: _cpu_seconds(p.pid) for r, p in procs.items()}
    for p in procs.values():
        p.send_signal(signal.SIGUSR1)
    return cpu


def _parse(args):
    opts = dict(BASE)
    for arg in args:
        key, value = arg.split('=', 1)
        kind = type(BASE[key])
        opts[key] = value == 'True' if kind is bool else kind(value)
    return opts


def run(duration=6.0, configs=CONFIGS, repeats=1):
    """Measure every configuration ``repeats`` times (interleaved): {label: [figures...]}."""
    results = {label: [] for label, _ in configs}
    for _ in range(repeats):
        for label, options in configs:
            results[label].append(measure(options, duration))
    return results


if __name__ == '__main__':
    if len(sys.argv) > 2 and sys.argv[1] == '--child':
        _child(sys.argv[2], _parse(sys.argv[3:]))
    else:
        duration = float(sys.argv[1]) if len(sys.argv) > 1 else 6.0
        repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 1
        for label, figures in run(duration, repeats=repeats).items():
            print(f'{label:28s} ' + '  '.join(
                f"pub {f['pub']:.3f} {f['pub_us']}us sub {f['sub']:.3f} {f['sub_us']}us "
                f"({f['sub_rate']}/s)" for f in figures), flush=True)
