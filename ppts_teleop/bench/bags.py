"""
Benchmark of the bag tools: player timing accuracy and recorder loss, through real DDS.

``run()`` generates a 5 s bag with a 100 Hz and a 1 kHz PoseStamped topic (header stamp = bag
time), plays it with ``bag_player`` in a subprocess and measures, in this process, when each
message arrives: the timing error of message i is
``(arrival_i - arrival_0) - (bag_i - bag_0) / rate`` (ms, end to end: player scheduling plus DDS
plus this subscriber's executor), reported as p50/p99 of its absolute deviation from the median;
``player_publish_late_*`` is the player's own figure (publish time after its deadline).
It then runs ``recorder`` in a subprocess while this process publishes 2000 messages at 1 kHz on
a reliable and on a sensor-data (best effort) topic, and compares sent with recorded counts;
``recorder_cpu_cores`` is the recorder's CPU time (from /proc, robust to a busy machine) over
the publishing window's wall time.

Set ROS_DOMAIN_ID first when other ROS processes run on the machine.
"""
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

from ppts_teleop.core import bag_io
from ppts_teleop.nodes.background import BackgroundNode as Probe

__all__ = ['run', 'make_bench_bag']

T0 = 1_000_000_000_000   # bag start (ns)


def make_bench_bag(path, seconds=5.0, fast_hz=1000, slow_hz=100):
    """Write the benchmark bag: /bench/fast and /bench/slow PoseStamped; return message count."""
    store = bag_io.jazzy_typestore()
    types = store.types

    def pose(t):
        sec, nsec = divmod(t, 10**9)
        msg = types['geometry_msgs/msg/PoseStamped'](
            header=types['std_msgs/msg/Header'](
                stamp=types['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec),
                frame_id='bench'),
            pose=types['geometry_msgs/msg/Pose'](
                position=types['geometry_msgs/msg/Point'](x=0.0, y=0.0, z=0.0),
                orientation=types['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))
        return bytes(store.serialize_cdr(msg, 'geometry_msgs/msg/PoseStamped'))

    events = [(T0 + k * 10**9 // fast_hz, '/bench/fast') for k in range(int(seconds * fast_hz))]
    events += [(T0 + k * 10**9 // slow_hz, '/bench/slow') for k in range(int(seconds * slow_hz))]
    events.sort()
    with bag_io.BagWriter(path, 'mcap') as writer:
        for topic in ('/bench/fast', '/bench/slow'):
            writer.add_topic(topic, 'geometry_msgs/msg/PoseStamped', [bag_io.make_qos(depth=10)])
        for t, topic in events:
            writer.write(topic, t, pose(t))
    return len(events)


def _node_command(module, args):
    return [sys.executable, '-m', f'ppts_teleop.nodes.{module}', *map(str, args)]


def _listen(probe, topic):
    """Collect (arrival monotonic s, stamp ns) of a reliable PoseStamped topic on ``probe``."""
    from geometry_msgs.msg import PoseStamped
    bucket = []

    def callback(msg):
        bucket.append((time.monotonic(), msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec))
    probe.node.create_subscription(PoseStamped, topic, callback, 10000)
    return bucket


def _timing(samples, rate):
    arr = np.array([a for a, _ in samples])
    bag = np.array([s for _, s in samples], dtype=float) / 1e9
    error = (arr - arr[0]) - (bag - bag[0]) / rate
    dev = np.abs(error - np.median(error)) * 1e3
    return float(np.percentile(dev, 50)), float(np.percentile(dev, 99))


def bench_player(folder, rate=1.0, seconds=5.0):
    """Play the benchmark bag; return timing figures (ms) and counts."""
    bag = Path(folder) / 'bench_play'
    total = make_bench_bag(bag, seconds)
    listener = Probe('bench_bags')
    try:
        fast = _listen(listener, '/bench/fast')
        slow = _listen(listener, '/bench/slow')
        proc = subprocess.run(
            _node_command('bag_player', [bag, '--rate', rate, '--wait-for-subscribers', 20,
                                         '--delay', 1.0]),
            capture_output=True, text=True, timeout=120 + seconds / rate)
        time.sleep(0.5)
    finally:
        listener.close()
    fast_p50, fast_p99 = _timing(fast, rate)
    slow_p50, slow_p99 = _timing(slow, rate)
    own = re.search(r'p50 ([0-9.]+) ms, p99 ([0-9.]+) ms, max ([0-9.]+) ms', proc.stdout)
    return {
        'player_publish_late_p50_ms': float(own.group(1)) if own else float('nan'),
        'player_publish_late_p99_ms': float(own.group(2)) if own else float('nan'),
        'player_publish_late_max_ms': float(own.group(3)) if own else float('nan'),
        'player_rate': rate,
        'player_exit_status': proc.returncode,
        'player_messages_in_bag': total,
        'player_messages_received': len(fast) + len(slow),
        'player_timing_error_1khz_p50_ms': fast_p50,
        'player_timing_error_1khz_p99_ms': fast_p99,
        'player_timing_error_100hz_p50_ms': slow_p50,
        'player_timing_error_100hz_p99_ms': slow_p99,
    }


def _cpu_seconds(pid):
    """User + system CPU time (s) of process ``pid`` so far, from /proc."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def bench_recorder(folder, count=2000, hz=1000.0):
    """Record ``count`` messages published at ``hz`` on a reliable and a best-effort topic."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import qos_profile_sensor_data
    bag = Path(folder) / 'bench_rec'
    listener = Probe('bench_bags')
    try:
        reliable = listener.node.create_publisher(PoseStamped, '/bench/rec_reliable', 1000)
        sensor = listener.node.create_publisher(PoseStamped, '/bench/rec_sensor',
                                                qos_profile_sensor_data)
        log = open(Path(folder) / 'recorder.log', 'w')
        proc = subprocess.Popen(
            _node_command('recorder', ['/bench/rec_reliable', '/bench/rec_sensor', '-o', bag]),
            stdout=log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and not (
                reliable.get_subscription_count() and sensor.get_subscription_count()):
            time.sleep(0.05)
        time.sleep(0.5)
        msg = PoseStamped()
        cpu0 = _cpu_seconds(proc.pid)
        start = time.monotonic()
        for k in range(count):
            msg.header.stamp.sec = k
            reliable.publish(msg)
            sensor.publish(msg)
            wait = start + (k + 1) / hz - time.monotonic()
            if wait > 0:
                time.sleep(wait)
        cores = (_cpu_seconds(proc.pid) - cpu0) / (time.monotonic() - start)
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        status = proc.wait(30)
        log.close()
    finally:
        listener.close()
    with bag_io.BagReader(bag) as reader:
        counts = reader.validate().counts
    return {
        'recorder_exit_status': status,
        'recorder_cpu_cores': cores,
        'recorder_sent_per_topic': count,
        'recorder_recorded_reliable': counts.get('/bench/rec_reliable', 0),
        'recorder_recorded_sensor': counts.get('/bench/rec_sensor', 0),
        'recorder_loss_reliable': count - counts.get('/bench/rec_reliable', 0),
        'recorder_loss_sensor': count - counts.get('/bench/rec_sensor', 0),
    }


def run() -> dict:
    """Run both benchmarks in a temporary folder; return the figures."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    with tempfile.TemporaryDirectory(prefix='bench_bags_') as folder:
        figures = bench_player(folder)
        figures.update(bench_recorder(folder))
    return figures


if __name__ == '__main__':
    for key, value in run().items():
        print(f'{key}: {value:.3f}' if isinstance(value, float) else f'{key}: {value}')
