"""
Print what ``ros2 bag info`` prints for a bag: ``bag_info BAG`` (folder or .mcap/.db3 file).

Exit status 0; 1 with one line naming the file and the problem when the bag cannot be read.
"""
import argparse
import sys

from ppts_teleop.core.bags.info import bag_info
from ppts_teleop.nodes.bag_cli import run_or_exit

from rclpy.utilities import remove_ros_args

__all__ = ['main']


def main(args=None):
    """Entry point of ``ros2 run ppts_teleop bag_info``."""
    parser = argparse.ArgumentParser(prog='bag_info', description='Print information on a bag.')
    parser.add_argument('bag', help='bag folder with metadata.yaml, or a .mcap / .db3 file')
    ns = parser.parse_args(remove_ros_args(sys.argv if args is None else ['', *args])[1:])
    text = run_or_exit(lambda: bag_info(ns.bag))
    print(text, end='', flush=True)
    sys.exit(0)


if __name__ == '__main__':
    main()
