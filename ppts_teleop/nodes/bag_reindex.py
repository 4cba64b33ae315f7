"""
Write ``metadata.yaml`` for a bag folder from its storage files, like ``ros2 bag reindex``.

``bag_reindex BAG [--version N]``: also finishes a recording that was killed (SIGKILL) before it
closed, keeping every message it had put on disk. Exit status 0; 1 with one line naming the
folder and the problem.
"""
import argparse
import sys

from ppts_teleop.core.bags import METADATA_VERSION, VERSIONS
from ppts_teleop.core.bags.reindex import reindex
from ppts_teleop.nodes.bag_cli import run_or_exit

from rclpy.utilities import remove_ros_args

__all__ = ['main']


def main(args=None):
    """Entry point of ``ros2 run ppts_teleop bag_reindex``."""
    parser = argparse.ArgumentParser(prog='bag_reindex',
                                     description='Write metadata.yaml for a bag folder.')
    parser.add_argument('bag', help='bag folder (split files .mcap or .db3)')
    parser.add_argument('--version', type=int, choices=list(VERSIONS), default=METADATA_VERSION,
                        help='metadata version to write (default %(default)s, as Jazzy)')
    ns = parser.parse_args(remove_ros_args(sys.argv if args is None else ['', *args])[1:])
    info = run_or_exit(lambda: reindex(ns.bag, ns.version))
    print(f"Wrote {ns.bag}/metadata.yaml: {len(info['relative_file_paths'])} file(s), "
          f"{info['message_count']} messages on {len(info['topics_with_message_count'])} "
          f'topics.', flush=True)
    sys.exit(0)


if __name__ == '__main__':
    main()
