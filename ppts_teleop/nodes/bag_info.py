"""
Print what ``ros2 bag info`` prints for a bag: ``bag_info BAG`` (folder or .mcap/.db3 file).

Exit status 0; 1 with one line naming the file and the problem when the bag cannot be read.
"""
import argparse
import signal
import sys

from ppts_teleop.core.bags import BagError
from ppts_teleop.core.bags.info import bag_info

from rclpy.utilities import remove_ros_args

__all__ = ['main']


def main(args=None):
    """Entry point of ``ros2 run ppts_teleop bag_info``."""
    parser = argparse.ArgumentParser(prog='bag_info', description='Print information on a bag.')
    parser.add_argument('bag', help='bag folder with metadata.yaml, or a .mcap / .db3 file')
    ns = parser.parse_args(remove_ros_args(sys.argv if args is None else ['', *args])[1:])
    try:
        text = bag_info(ns.bag)
    except BagError as exc:
        print(f'[ERROR] {exc}', file=sys.stderr, flush=True)
        sys.exit(1)
    except KeyboardInterrupt:
        sys.exit(0)
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # done: a late Ctrl-C changes nothing
    print(text, end='', flush=True)
    sys.exit(0)


if __name__ == '__main__':
    main()
