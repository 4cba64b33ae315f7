"""
Play a rosbag2 bag back with its recorded timing, like ``ros2 bag play`` (Jazzy flags).

Usage::

    bag_player BAG [-r/--rate R] [-l/--loop] [--clock [HZ]] [--start-offset SEC]
               [-d/--delay SEC] [--topics T ...] [-e/--regex RE] [--exclude-topics T ...]
               [-x/--exclude-regex RE] [-m/--remap OLD:=NEW ...]
               [--qos-profile-overrides-path FILE] [-p/--start-paused]
               [--playback-duration SEC] [--playback-until-sec S | --playback-until-nsec NS]
               [--read-ahead-queue-size N] [--disable-keyboard-controls]
               [--wait-for-subscribers SEC] [--ros-args ...]

``BAG`` is a bag folder (with ``metadata.yaml``) or one ``.mcap`` / ``.db3`` file (opened from
its own summary). Topics whose type is not installed here are skipped with a warning, the rest
plays (as rosbag2's player); legacy ``pkg/Type`` names are read as ``pkg/msg/Type``. Messages
are published as serialized bytes on raw publishers with the recorded reliability and
durability (or the overrides). ``--remap`` rules are rcl remapping rules of the player node.
``--clock`` publishes /clock from bag time at HZ (default 40) and before each message; a
recorded /clock is then not played.

On a terminal: keyboard controls as rosbag2's (space pause/resume, right arrow play the next
message while paused, up/down arrow rate +/- 0.1) and a one-line progress display; off a
terminal, neither. A bag that cannot be played exits 1 with one line naming the file and the
problem; exit status 0 when done and after Ctrl-C.
"""
import importlib
import sys
import threading
import time

from ppts_teleop.core.bags import BagError, BagReader
from ppts_teleop.core.bags.playback import (MIN_RATE, playback_end_ns, PlaybackClock,
                                            progress_line, RATE_STEP, select_topics)
from ppts_teleop.nodes.bag_keys import Keyboard
from ppts_teleop.nodes.bag_play_args import parse_args, PlayOptions, split_ros_args

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['BagPlayer', 'PlayOptions', 'message_class', 'playback_qos', 'parse_args',
           'split_ros_args', 'main']

#: Depth of playback publishers for volatile topics (so a burst never overwrites samples).
PLAY_DEPTH = 1000
#: Publish-time samples kept for the timing line printed at the end.
MAX_LATENESS_SAMPLES = 1_000_000
#: Refresh period of the progress line (s).
PROGRESS_PERIOD = 0.1


def message_class(msgtype):
    """Import the Python class of ``pkg/msg/Name``; None when it is not installed here."""
    try:
        pkg, kind, name = msgtype.split('/')
        return getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ValueError, ImportError, AttributeError):
        return None


def playback_qos(profiles):
    """
    Return the QoS a player offers for a topic recorded with ``profiles`` (rosbags Qos).

    As rosbag2: the recorded reliability and durability when every recorded publisher agreed,
    else reliable/volatile. Transient-local topics keep the recorded depth (what late joiners
    get); others use :data:`PLAY_DEPTH`.
    """
    reliability, durability = ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE
    depth = PLAY_DEPTH
    if profiles:
        rels = {p.reliability.value for p in profiles}
        durs = {p.durability.value for p in profiles}
        if len(rels) == 1 and rels <= {1, 2}:
            reliability = ReliabilityPolicy(rels.pop())
        if len(durs) == 1 and durs <= {1, 2}:
            durability = DurabilityPolicy(durs.pop())
        if durability == DurabilityPolicy.TRANSIENT_LOCAL:
            depth = max(1, max(p.depth for p in profiles))
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability,
                      durability=durability)


class BagPlayer(Node):
    """Publishers for the topics of an open bag, and the timed playback loop (:meth:`play`)."""

    def __init__(self, bag: BagReader, options: PlayOptions):
        super().__init__('bag_player')
        self.bag = bag
        self.options = options
        self.topics = select_topics(bag.topics, options.topics, options.exclude_topics,
                                    options.exclude_regex, options.regex,
                                    clock_published=options.clock_hz is not None)
        self.publishers_by_topic = {}
        for topic in self.topics:
            info = bag.topics[topic]
            qos = options.qos_overrides.get(topic) or playback_qos(info.qos)
            self.publishers_by_topic[topic] = self.create_publisher(
                message_class(info.msgtype), topic, qos)
        self.clock_publisher = None
        if options.clock_hz is not None:
            from rosgraph_msgs.msg import Clock
            self._clock_type = Clock
            self.clock_publisher = self.create_publisher(
                Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.published = dict.fromkeys(self.topics, 0)
        self.read = dict.fromkeys(self.topics, 0)
        self.clock_ticks = 0
        self.loops = 0
        self.lateness = []
        self.clock = None
        self._lock = threading.Lock()
        self._next = False
        self._paused_next_pass = options.start_paused

    def _publish_clock(self, bag_ns):
        msg = self._clock_type()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self.clock_publisher.publish(msg)
        self.clock_ticks += 1

    def wait_for_subscribers(self, timeout):
        """Wait up to ``timeout`` s until every played topic has a subscriber; return the count."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(pub.get_subscription_count() > 0 for pub in self.publishers_by_topic.values()):
                break
            time.sleep(0.02)
        return sum(pub.get_subscription_count() > 0 for pub in self.publishers_by_topic.values())

    # Keyboard actions (rosbag2: space, right arrow, up / down arrow).
    def toggle_paused(self):
        """Pause or resume playback."""
        with self._lock:
            clock, now = self.clock, time.monotonic()
            if clock is None:
                self._paused_next_pass = not self._paused_next_pass
            elif clock.paused:
                clock.resume(now)
            else:
                clock.pause(now)

    def play_next(self):
        """While paused, publish the next message now."""
        with self._lock:
            if self.clock is not None and self.clock.paused:
                self._next = True

    def change_rate(self, step):
        """Change the rate by ``step`` (not below :data:`MIN_RATE`)."""
        with self._lock:
            clock = self.clock
            rate = max(MIN_RATE, round((clock.rate if clock else self.options.rate) + step, 6))
            if clock is not None:
                clock.set_rate(rate, time.monotonic())
            self.options.rate = rate

    def _take_next(self):
        with self._lock:
            wanted, self._next = self._next, False
        return wanted

    def play_once(self, stop: threading.Event, progress=None):
        """Play the bag once (from ``--start-offset``); return False if ``stop`` was set."""
        opts = self.options
        start_ns = self.bag.summary.first_ns + int(round(opts.start_offset * 1e9))
        end_ns = playback_end_ns(start_ns, opts.playback_duration, opts.playback_until_ns)
        period = None if self.clock_publisher is None else 1.0 / opts.clock_hz
        with self._lock:
            clock = self.clock = PlaybackClock(start_ns, time.monotonic(), opts.rate,
                                               self._paused_next_pass)
            self._paused_next_pass = False
        next_tick = time.monotonic()
        last_shown = 0.0
        for msg in self.bag.messages(self.topics, start_ns=start_ns):
            if end_ns is not None and msg.timestamp > end_ns:
                break
            self.read[msg.topic] += 1
            jumped = False
            while True:
                now = time.monotonic()
                if stop.is_set():
                    return False
                if progress is not None and now - last_shown >= PROGRESS_PERIOD:
                    progress(clock.now(now), clock.rate, clock.paused)
                    last_shown = now
                if clock.paused and self._take_next():
                    with self._lock:
                        clock.jump(msg.timestamp, now)
                    jumped = True
                    break
                if period is not None and next_tick <= now and not clock.paused:
                    self._publish_clock(min(clock.now(now), msg.timestamp))
                    next_tick += period * max(1, int((now - next_tick) / period) + 1)
                    continue
                due = clock.wall_time(msg.timestamp)
                if due <= now:
                    break
                wake = due if period is None else min(due, next_tick)
                stop.wait(min(wake - now, 0.05))
            if period is not None:
                self._publish_clock(msg.timestamp)
            self.publishers_by_topic[msg.topic].publish(msg.data)
            self.published[msg.topic] += 1
            if not jumped and len(self.lateness) < MAX_LATENESS_SAMPLES:
                self.lateness.append(time.monotonic() - due)
        self.loops += 1
        return True

    def play(self, stop: threading.Event, progress=None):
        """Play once, or until ``stop`` with ``--loop``."""
        while not stop.is_set():
            if self.options.delay:
                stop.wait(self.options.delay)
            if not self.play_once(stop, progress) or not self.options.loop:
                break


def _report(player, bag, finished):
    opts = player.options
    total = sum(player.published.values())
    word = 'finished' if finished else 'interrupted'
    print(f'Playback {word}: {total} messages published in {player.loops} pass(es)'
          + (f', {player.clock_ticks} /clock messages' if player.clock_publisher else ''),
          flush=True)
    if player.lateness:
        late = sorted(player.lateness)
        p50, p99 = (late[min(len(late) - 1, int(q * len(late)))] * 1e3 for q in (0.5, 0.99))
        print(f'Publish time after bag time / rate: p50 {p50:.3f} ms, p99 {p99:.3f} ms, '
              f'max {late[-1] * 1e3:.3f} ms', flush=True)
    for topic in player.topics:
        name = player.publishers_by_topic[topic].topic_name
        shown = topic if name == topic else f'{topic} -> {name}'
        print(f'  {shown}: {player.published[topic]}', flush=True)
    whole = (finished and opts.start_offset == 0.0 and player.loops >= 1
             and opts.playback_duration < 0 and opts.playback_until_ns < 0)
    if whole:
        expected = {t: bag.topics[t].count * player.loops for t in player.topics}
        if all(player.read[t] == expected[t] for t in player.topics):
            print('Counts read match the metadata.', flush=True)
        else:
            print(f'[WARN] counts read {player.read} differ from the metadata {expected}',
                  flush=True)


def open_checked(path):
    """Open and validate the bag at ``path``; topics of types not installed here are skipped."""
    bag = BagReader(path, is_known=lambda msgtype: message_class(msgtype) is not None,
                    skip_unknown=True)
    try:
        for topic, reason in sorted(bag.skipped.items()):
            print(f"[WARN] Ignoring a topic '{topic}', reason: {reason}.", flush=True)
        if not bag.topics:
            raise BagError(f'{path}: nothing to play (no topic of a type installed here)')
        summary = bag.validate()
    except BaseException:
        bag.close()
        raise
    print(f'Bag {path}: {bag.storage}, {len(bag.files)} file(s), {summary.total} messages on '
          f'{len(bag.topics)} topics, {bag.duration_ns / 1e9:.3f} s; counts match the metadata.',
          flush=True)
    return bag


def _remap_args(rules):
    """``--ros-args -r RULE ...`` for rclpy.init (empty without rules)."""
    out = ['--ros-args']
    for rule in rules:
        out += ['-r', rule]
    return out if rules else []


class _Progress:
    """The one-line progress display (terminal only), rewritten in place."""

    def __init__(self, player):
        self.player = player

    def __call__(self, bag_ns, rate, paused):
        bag = self.player.bag
        line = progress_line(bag_ns, bag.summary.first_ns, bag.summary.last_ns, rate, paused)
        sys.stdout.write(f'\r{line}\x1b[K')
        sys.stdout.flush()

    @staticmethod
    def end():
        sys.stdout.write('\n')
        sys.stdout.flush()


def main(args=None):
    """
    Entry point of ``ros2 run ppts_teleop bag_player``.

    Ctrl-C at any point, rclpy's start-up included, ends it with 0 and no traceback.
    """
    try:
        _play(args)
    except KeyboardInterrupt:
        sys.exit(0)


def _play(args):
    argv, args = split_ros_args(args if args is not None else sys.argv)
    options = parse_args(argv)
    try:
        bag = open_checked(options.bag)
    except BagError as exc:
        print(f'[ERROR] {exc}', file=sys.stderr, flush=True)
        sys.exit(1)
    for name, wanted in (('--topics', options.topics),
                         ('--exclude-topics', options.exclude_topics)):
        unknown = sorted(set(wanted or ()) - set(bag.topics) - set(bag.skipped))
        if unknown:
            print(f'[WARN] {name}: not in {options.bag}: {unknown}', flush=True)
    try:
        rclpy.init(args=args + _remap_args(options.remap))
    except KeyboardInterrupt:   # Ctrl-C while rclpy starts: nothing played (main() exits 0)
        bag.close()
        raise
    player = keyboard = progress = None
    executor = SingleThreadedExecutor()
    stop = threading.Event()
    finished = False
    spinner = None
    status = 0
    try:
        player = BagPlayer(bag, options)
        executor.add_node(player)
        spinner = threading.Thread(target=_spin, args=(executor, stop), daemon=True)
        spinner.start()
        if options.wait_for_subscribers:
            player.wait_for_subscribers(options.wait_for_subscribers)
        if options.keyboard:
            keyboard = Keyboard.start({' ': player.toggle_paused, 'right': player.play_next,
                                       'up': lambda: player.change_rate(RATE_STEP),
                                       'down': lambda: player.change_rate(-RATE_STEP)})
        progress = _Progress(player) if sys.stdout.isatty() else None
        player.play(stop, progress)
        finished = not stop.is_set()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except BagError as exc:
        print(f'\n[ERROR] {exc}', file=sys.stderr, flush=True)
        status = 1
    except Exception:
        if rclpy.ok():
            raise
        # Ctrl-C shut the context down while the player was being made: a clean stop.
    finally:
        stop.set()
        if keyboard is not None:
            keyboard.stop()
        if progress is not None:
            progress.end()
        if player is not None:
            _report(player, bag, finished)
        if spinner is not None:
            spinner.join(1.0)
        if player is not None:
            player.destroy_node()
        executor.shutdown(timeout_sec=0.5)
        bag.close()
        rclpy.try_shutdown()
    sys.exit(status)


def _spin(executor, stop):
    try:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    finally:
        stop.set()


if __name__ == '__main__':
    main()
