"""Command line of ``bag_player``: the flags of Jazzy's ``ros2 bag play`` (see bags/README.md)."""
import argparse

from ppts_teleop.nodes.bag_cli import regex_arg
from ppts_teleop.nodes.bag_qos import load_qos_overrides

__all__ = ['PlayOptions', 'parse_args', 'split_ros_args']


class PlayOptions:
    """Parsed command line of the player (see :func:`parse_args`)."""

    def __init__(self, ns):
        self.bag = ns.bag
        self.rate = ns.rate
        self.loop = ns.loop
        self.clock_hz = ns.clock
        self.start_offset = ns.start_offset
        self.delay = ns.delay
        self.topics = ns.topics
        self.regex = ns.regex
        self.exclude_topics = ns.exclude_topics
        self.exclude_regex = ns.exclude_regex
        self.remap = list(ns.remap)
        self.qos_overrides = ns.qos_overrides
        self.start_paused = ns.start_paused
        self.playback_duration = ns.playback_duration
        until = ns.playback_until_nsec
        if ns.playback_until_sec >= 0:
            until = int(round(ns.playback_until_sec * 1e9))
        self.playback_until_ns = until
        self.read_ahead = ns.read_ahead_queue_size
        self.keyboard = not ns.disable_keyboard_controls
        self.wait_for_subscribers = ns.wait_for_subscribers


def _remap_rule(text):
    old, sep, new = text.partition(':=')
    if not sep or not old or not new:
        raise argparse.ArgumentTypeError(f'remap rule must be OLD:=NEW, got {text!r}')
    return text


def _positive(text):
    value = float(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {text}')
    return value


def _non_negative(text):
    value = float(text)
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f'must be >= 0, got {text}')
    return value


def parse_args(argv):
    """Parse the player command line (ROS arguments already removed)."""
    parser = argparse.ArgumentParser(prog='bag_player', description='Play back a rosbag2 bag.')
    parser.add_argument('bag', help='bag folder with metadata.yaml, or a .mcap / .db3 file')
    parser.add_argument('-r', '--rate', type=_positive, default=1.0,
                        help='rate at which to play back messages (default 1.0)')
    parser.add_argument('-l', '--loop', action='store_true', help='play in a loop until Ctrl-C')
    parser.add_argument('--clock', type=_positive, nargs='?', const=40.0, default=None,
                        metavar='HZ', help='publish /clock from bag time at HZ (default 40)')
    parser.add_argument('--start-offset', type=_non_negative, default=0.0, metavar='SEC',
                        help='start playing SEC seconds into the bag')
    parser.add_argument('-d', '--delay', type=_non_negative, default=0.0, metavar='SEC',
                        help='sleep SEC seconds before playing (each loop)')
    parser.add_argument('--topics', nargs='+', default=None, metavar='TOPIC',
                        help='play only these topics')
    parser.add_argument('-e', '--regex', default='', type=regex_arg,
                        help='play only topics matching this regex')
    parser.add_argument('--exclude-topics', nargs='+', default=[], metavar='TOPIC',
                        help='do not play these topics')
    parser.add_argument('-x', '--exclude-regex', default='', type=regex_arg,
                        help='do not play topics matching this regex')
    parser.add_argument('-m', '--remap', nargs='+', type=_remap_rule, default=[],
                        metavar='OLD:=NEW', help='rcl remapping rules for the played topics')
    parser.add_argument('--qos-profile-overrides-path', default='', metavar='FILE',
                        help='YAML file of QoS profiles per topic for the publishers')
    parser.add_argument('-p', '--start-paused', action='store_true',
                        help='start paused (space or right arrow on a terminal to go on)')
    parser.add_argument('--playback-duration', type=float, default=-1.0, metavar='SEC',
                        help='stop after SEC of bag time (negative: no limit)')
    until = parser.add_mutually_exclusive_group()
    until.add_argument('--playback-until-sec', type=float, default=-1.0, metavar='S',
                       help='stop at this bag timestamp (s since epoch; negative: none)')
    until.add_argument('--playback-until-nsec', type=int, default=-1, metavar='NS',
                       help='stop at this bag timestamp (ns since epoch; negative: none)')
    parser.add_argument('--read-ahead-queue-size', type=int, default=1000, metavar='N',
                        help='messages read ahead (reading is lazy here; accepted, >= 1)')
    parser.add_argument('--disable-keyboard-controls', action='store_true',
                        help='no keyboard controls on a terminal')
    parser.add_argument('--wait-for-subscribers', type=_non_negative, default=0.0,
                        metavar='SEC', help='wait up to SEC for a subscriber on each topic')
    ns = parser.parse_args(argv)
    if ns.read_ahead_queue_size < 1:
        parser.error('--read-ahead-queue-size must be >= 1')
    try:
        ns.qos_overrides = load_qos_overrides(ns.qos_profile_overrides_path)
    except ValueError as exc:
        parser.error(str(exc))
    return PlayOptions(ns)


def split_ros_args(args):
    """
    Split a command line into (player arguments, arguments for ``rclpy.init``).

    Only ``--ros-args ... [--]`` sections go to rclpy: ``--remap OLD:=NEW`` values must not be
    taken for (deprecated) ROS remapping rules, as :func:`rclpy.utilities.remove_ros_args`
    would (it drops every ``a:=b``). The second list keeps the program name first.
    """
    args = list(args)
    own, ros, inside = [], args[:1], False
    for arg in args[1:]:
        if arg == '--ros-args':
            inside = True
            ros.append(arg)
        elif inside and arg == '--':
            inside = False
        elif inside:
            ros.append(arg)
        else:
            own.append(arg)
    return own, ros
