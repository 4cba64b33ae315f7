"""
Record topics into a rosbag2 bag, like ``ros2 bag record`` (Jazzy flags, see bags/README.md).

Usage::

    recorder [--topics T ...] [-a/--all] [-e/--regex RE] [--exclude-regex RE]
             [--exclude-topics T ...] [--include-hidden-topics] [-o/--output DIR]
             [-s/--storage mcap|sqlite3] [-b/--max-bag-size BYTES] [-d/--max-bag-duration SEC]
             [--compression-mode none|file|message] [--compression-format zstd]
             [--qos-profile-overrides-path FILE] [--use-sim-time] [--start-paused]
             [--node-name NAME] [-p/--polling-interval MS] [--ros-args ...]

Subscriptions are serialized (``raw=True``) for any message type installed here; types come
from the graph, polled every ``--polling-interval`` for topics that appear later. Each
subscription matches its publishers' reliability and durability (best effort if any publisher
is, transient local only if all are) unless overridden; the offered profiles go to the bag.

Cheap by design: no executor sees the recording subscriptions (:attr:`Recorder.subscriptions`
leaves them out, for any executor, EventsExecutor included). One thread takes every pending
message of every subscription each :data:`DRAIN_PERIOD` (the DDS queue holds them,
:data:`RECORD_DEPTH` deep) and writes the batch as-is: no callback, no deserialization, no
per-message clock call. Stamps are the middleware's receive times (system clock); with
``use_sim_time`` the node clock at the take, as rosbag2 stamps with ``node->now()``. That
thread alone owns the bag (sqlite3 connections are bound to the thread that made them).
Every :data:`FLUSH_PERIOD` what was written goes to disk, so a SIGKILLed recording keeps
everything up to then: ``bag_reindex`` finishes it (metadata.yaml).

As ``ros2 bag record --all``, ``--all`` records ``/rosout`` and ``/parameter_events`` of the
other nodes too; hidden topics only with ``--include-hidden-topics``. The recorder has no rosout
publisher, so it never records its own log lines. ``--start-paused`` drops messages until
resumed (space key on a terminal, or the ``~/resume`` service, std_srvs/Trigger).

On Ctrl-C the bag is closed and valid, its per-topic counts (printed) equal the messages taken;
the process exits 0. An output folder that exists already, or bad options, exit 2.
"""
import argparse
import os
from pathlib import Path
import queue
import re
import sys
import threading
import time

from ppts_teleop.core.bags import (BagError, BagWriter, COMPRESSION_MODES, make_qos,
                                   register_msg_type, STORAGES)
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.nodes.bag_cli import regex_arg
from ppts_teleop.nodes.bag_keys import Keyboard
from ppts_teleop.nodes.bag_player import message_class
from ppts_teleop.nodes.bag_qos import load_qos_overrides
from ppts_teleop.nodes.runtime import exit_with, run_node
from ppts_teleop.nodes.taken import never_called, served, take_all, Taken

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from std_srvs.srv import Trigger

__all__ = ['Recorder', 'RecordOptions', 'parse_args', 'offered_qos', 'subscription_qos', 'main']

#: Depth of every recording subscription: the DDS queue that holds messages between takes.
RECORD_DEPTH = 1000
#: Period of the take-and-write loop (s); with sim time, a shorter one (stamps at the take).
DRAIN_PERIOD = 0.02
DRAIN_PERIOD_SIM_TIME = 0.002
#: Period (s) at which what was written goes to disk: a SIGKILL loses at most this much.
FLUSH_PERIOD = 0.25


class RecordOptions:
    """Parsed command line of the recorder (see :func:`parse_args`)."""

    def __init__(self, ns):
        self.topics = list(ns.topics or []) + list(ns.topics_positional or [])
        self.all = ns.all or ns.all_topics
        self.regex = re.compile(ns.regex) if ns.regex else None
        self.exclude = re.compile(ns.exclude_regex) if ns.exclude_regex else None
        self.exclude_topics = set(ns.exclude_topics or [])
        self.include_hidden = ns.include_hidden_topics
        self.output = ns.output or time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        self.storage = ns.storage
        self.max_bag_size = ns.max_bag_size
        self.max_bag_duration = ns.max_bag_duration
        self.compression_mode = ns.compression_mode
        self.polling_interval = ns.polling_interval / 1000.0
        self.qos_overrides = ns.qos_overrides
        self.use_sim_time = ns.use_sim_time
        self.start_paused = ns.start_paused
        self.node_name = ns.node_name
        self.keyboard = not ns.disable_keyboard_controls


def parse_args(argv):
    """Parse the recorder command line (ROS arguments already removed)."""
    parser = argparse.ArgumentParser(prog='recorder', description='Record topics to a bag.')
    parser.add_argument('topics_positional', nargs='*', metavar='TOPIC',
                        help='topics to record (deprecated form of --topics)')
    parser.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                        help='topics to record')
    parser.add_argument('-a', '--all', action='store_true', help='record all topics')
    parser.add_argument('--all-topics', action='store_true', help='same as --all')
    parser.add_argument('-e', '--regex', default='', type=regex_arg,
                        help='record topics matching this regex')
    parser.add_argument('--exclude-regex', '-x', '--exclude', dest='exclude_regex', default='',
                        type=regex_arg, help='exclude topics matching this regex')
    parser.add_argument('--exclude-topics', nargs='+', default=[], metavar='TOPIC',
                        help='topics not to record (with --all / --regex)')
    parser.add_argument('--include-hidden-topics', action='store_true',
                        help='also record hidden topics (with --all / --regex)')
    parser.add_argument('--qos-profile-overrides-path', default='', metavar='FILE',
                        help='YAML file of QoS profiles per topic for the subscriptions')
    parser.add_argument('-o', '--output', default='', help='bag folder to create')
    parser.add_argument('-s', '--storage', choices=sorted(STORAGES), default='mcap',
                        help='storage format (default mcap)')
    parser.add_argument('-b', '--max-bag-size', type=int, default=0, metavar='BYTES',
                        help='split the bag when a file holds this much data (0: never)')
    parser.add_argument('-d', '--max-bag-duration', type=float, default=0.0, metavar='SEC',
                        help='split the bag after this many seconds (0: never)')
    parser.add_argument('--compression-mode', choices=COMPRESSION_MODES, default='none',
                        help='compress each file or each message (default none)')
    parser.add_argument('--compression-format', choices=['zstd'], default='',
                        help='compression algorithm (zstd)')
    parser.add_argument('--use-sim-time', action='store_true',
                        help='stamp messages with /clock time (use_sim_time)')
    parser.add_argument('--start-paused', action='store_true',
                        help='start paused: record nothing until resumed')
    parser.add_argument('--node-name', default='recorder', help='name of the recorder node')
    parser.add_argument('--disable-keyboard-controls', action='store_true',
                        help='no keyboard controls on a terminal')
    parser.add_argument('-p', '--polling-interval', type=float, default=100.0, metavar='MS',
                        help='graph polling period for new topics (default 100 ms)')
    ns = parser.parse_args(argv)
    selected = ns.all or ns.all_topics or ns.regex
    if not (ns.topics or ns.topics_positional or selected):
        parser.error('give topics to record (--topics), or --all, or --regex')
    if (ns.exclude_regex or ns.exclude_topics) and not selected:
        parser.error('--exclude-regex and --exclude-topics need --all or --regex')
    if ns.compression_format and ns.compression_mode == 'none':
        parser.error('--compression-format needs a --compression-mode')
    if ns.max_bag_size < 0 or ns.max_bag_duration < 0 or ns.polling_interval <= 0:
        parser.error('--max-bag-size and --max-bag-duration must be >= 0, '
                     '--polling-interval > 0')
    try:
        ns.qos_overrides = load_qos_overrides(ns.qos_profile_overrides_path)
    except ValueError as exc:
        parser.error(str(exc))
    return RecordOptions(ns)


def _time(duration):
    return divmod(int(duration.nanoseconds), 1_000_000_000)


def offered_qos(profile):
    """Convert an rclpy QoSProfile (a publisher's offer) into a rosbags Qos for the metadata."""
    return make_qos(reliability=profile.reliability.name, durability=profile.durability.name,
                    depth=profile.depth, history=profile.history.name,
                    deadline=_time(profile.deadline), lifespan=_time(profile.lifespan),
                    liveliness=profile.liveliness.name,
                    lease=_time(profile.liveliness_lease_duration),
                    avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def subscription_qos(profiles):
    """Return the QoS that receives from every publisher offering ``profiles`` (rclpy QoS)."""
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = bool(profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    depth = max([RECORD_DEPTH] + [p.depth for p in profiles])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _share_dirs():
    prefixes = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
    return [Path(prefix) / 'share' for prefix in prefixes if prefix]


def _hidden(topic):
    return any(part.startswith('_') for part in topic.split('/'))


class _TakeLoop:
    """The one thread that takes pending messages of every subscription and writes the bag."""

    def __init__(self, writer, clock, sim_time):
        self.writer = writer
        self.error = None
        self.paused = False
        self.dropped = 0
        self._clock = clock
        self._sim_time = sim_time
        self._subs = []
        self._commands = queue.SimpleQueue()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='bag_writer', daemon=True)
        self._thread.start()

    def add(self, topic, msgtype, qos, subscription):
        """Declare a topic in the bag, then take from ``subscription`` (in the loop thread)."""
        self._commands.put((topic, msgtype, qos, subscription))

    def close(self):
        """Take and write what is pending, close the bag; return the counts per topic."""
        self._stop.set()
        self._thread.join()
        return self.writer.counts

    def _report(self, exc):
        self.error = exc
        print(f'[ERROR] {type(exc).__name__}: {exc}', flush=True)

    def _run(self):
        period = DRAIN_PERIOD_SIM_TIME if self._sim_time else DRAIN_PERIOD
        flushed = time.monotonic()
        while True:
            stopping = self._stop.wait(period)
            while not self._commands.empty():
                topic, msgtype, qos, sub = self._commands.get()
                try:
                    self.writer.add_topic(topic, msgtype, qos)
                    self._subs.append((topic, sub))
                except BagError as exc:
                    self._report(exc)
            # Under sim time, what arrives before the first /clock waits in the readers' queues
            # (RECORD_DEPTH deep) and is stamped on that clock, not at time 0.
            if stopping or not self._sim_time or self._clock.now().nanoseconds > 0:
                try:
                    self._write(self._take())
                except Exception as exc:  # reported; the other messages are still recorded
                    self._report(exc)
            if time.monotonic() - flushed >= FLUSH_PERIOD:
                flushed = time.monotonic()
                try:
                    self.writer.flush()
                except Exception as exc:  # reported; recording goes on
                    self._report(exc)
            if stopping:
                break
        try:
            self.writer.close()
        except Exception as exc:  # reported; the exit status stays that of a clean stop
            self._report(exc)

    def _take(self):
        return [(info['received_timestamp'], topic, data)
                for topic, sub in self._subs for data, info in take_all(sub)]

    def _write(self, batch):
        if not batch:
            return
        if self.paused:
            self.dropped += len(batch)
            return
        batch.sort(key=lambda item: item[0])
        write = self.writer.write
        if self._sim_time:
            now = self._clock.now().nanoseconds
            for _, topic, data in batch:
                write(topic, now, data)
        else:
            for stamp, topic, data in batch:
                write(topic, stamp, data)


class Recorder(Node):
    """Subscribe (raw) to the selected topics as they appear; the take loop writes the bag."""

    def __init__(self, options: RecordOptions):
        try:
            writer = BagWriter(options.output, options.storage,
                               max_bag_size=options.max_bag_size,
                               max_bag_duration=int(options.max_bag_duration * 1e9),
                               compression_mode=options.compression_mode)
        except BagError as exc:
            raise ConfigError(str(exc)) from None
        overrides = [Parameter('use_sim_time', value=True)] if options.use_sim_time else []
        super().__init__(options.node_name, enable_rosout=False,
                         parameter_overrides=overrides)
        self.options = options
        self.writer = writer
        sim_time = self.get_parameter('use_sim_time').value
        self._loop = _TakeLoop(writer, self.get_clock(), sim_time)
        self._loop.paused = options.start_paused
        self._group = Taken()
        self._closed = False
        self.subscribed = {}
        self._refused = set()
        self._named = {self.resolve_topic_name(topic) for topic in options.topics}
        self.create_service(Trigger, '~/pause', self._pause_service)
        self.create_service(Trigger, '~/resume', self._resume_service)
        self.keyboard = Keyboard.start({' ': self.toggle_paused}) if options.keyboard else None
        state = 'paused, ' if options.start_paused else ''
        print(f'Recording to {options.output} ({options.storage}); {state}listening for '
              f'topics...', flush=True)
        self._discover()
        # Graph polling runs on the steady clock: with use_sim_time, /clock may start only once
        # the recorder subscribed (a player waiting for subscribers).
        self.timer = self.create_timer(options.polling_interval, self._discover,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    @property
    def subscriptions(self):
        """Subscriptions an executor serves: not the recording ones (the take loop's)."""
        return served(super().subscriptions, getattr(self, '_group', None))

    def toggle_paused(self):
        """Pause or resume recording (space key)."""
        self.set_paused(not self._loop.paused)

    def set_paused(self, paused):
        """Drop (paused) or record what arrives from now on."""
        if paused != self._loop.paused:
            self._loop.paused = paused
            print('Recording paused.' if paused else 'Recording resumed.', flush=True)

    def _pause_service(self, request, response):
        self.set_paused(True)
        response.success, response.message = True, 'paused'
        return response

    def _resume_service(self, request, response):
        self.set_paused(False)
        response.success, response.message = True, 'recording'
        return response

    def _wanted(self, topic):
        if topic in self._named:
            return True
        opts = self.options
        if not (opts.all or (opts.regex and opts.regex.search(topic))):
            return False
        if topic in opts.exclude_topics or (opts.exclude and opts.exclude.search(topic)):
            return False
        return opts.include_hidden or not _hidden(topic)

    def _discover(self):
        """Subscribe to every wanted topic that has publishers and is not subscribed yet."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscribed or topic in self._refused or not self._wanted(topic):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            if len(types) != 1:
                self._refuse(topic, f'it has several types {types}')
                continue
            self._subscribe(topic, types[0], [info.qos_profile for info in publishers])

    def _refuse(self, topic, reason):
        self._refused.add(topic)
        print(f'[WARN] not recording {topic}: {reason}', flush=True)

    def _subscribe(self, topic, msgtype, profiles):
        cls = message_class(msgtype)
        if cls is None:
            self._refuse(topic, f'message type {msgtype} is not installed')
            return
        if not register_msg_type(self.writer.typestore, msgtype, _share_dirs()):
            self._refuse(topic, f'no definition (.msg) of {msgtype} found')
            return
        qos = self.options.qos_overrides.get(topic) or subscription_qos(profiles)
        sub = self.create_subscription(cls, topic, never_called, qos, raw=True,
                                       callback_group=self._group)
        self.subscribed[topic] = sub
        self._loop.add(topic, msgtype, [offered_qos(p) for p in profiles], sub)
        print(f"Subscribed to topic '{topic}' ({msgtype})", flush=True)

    def close_bag(self):
        """Close the bag (idempotent) and print what was recorded; return the counts."""
        if self._closed:
            return self.writer.counts
        self._closed = True
        if self.keyboard is not None:
            self.keyboard.stop()
        counts = self._loop.close()
        for sub in self.subscribed.values():
            self.destroy_subscription(sub)
        print(f'Recorded {sum(counts.values())} messages to {self.options.output} '
              f'({len(self.writer.files)} file(s)):', flush=True)
        for topic, count in sorted(counts.items()):
            print(f'  {topic}: {count}', flush=True)
        return counts

    def destroy_node(self):
        """Close the bag first, then the node."""
        self.close_bag()
        super().destroy_node()


def main(args=None):
    """Entry point of ``ros2 run ppts_teleop recorder``."""
    argv = remove_ros_args(args if args is not None else sys.argv)[1:]
    options = parse_args(argv)
    exit_with(run_node(lambda: Recorder(options), args=args))


if __name__ == '__main__':
    main()
