"""
A publisher or listener of ``/delayed/command_pose`` for the two-host tests.

``two_host_peer.py pub FRAME_ID`` publishes PoseStamped at 50 Hz until SIGINT;
``two_host_peer.py sub COUNT TIMEOUT`` listens until COUNT messages, TIMEOUT seconds or SIGINT,
then prints ``{"received": n, "frame_ids": [...]}`` (and ``{"ready": true}`` once it
listens, ``{"first": true}`` at its first message). The Fast DDS profile comes from the
environment (FASTRTPS_DEFAULT_PROFILES_FILE).
"""
import json
import signal
import sys
import time

from geometry_msgs.msg import PoseStamped
import rclpy
from rclpy.executors import ExternalShutdownException

TOPIC = '/delayed/command_pose'


def main(argv):
    """Run as publisher or listener."""
    signal.signal(signal.SIGINT, signal.default_int_handler)  # also when started ignoring it
    rclpy.init()
    node = rclpy.create_node(f'two_host_{argv[0]}')
    received = []
    try:
        if argv[0] == 'pub':
            pub = node.create_publisher(PoseStamped, TOPIC, 10)
            msg = PoseStamped()
            msg.header.frame_id = argv[1]

            def send():
                msg.header.stamp = node.get_clock().now().to_msg()
                msg.pose.position.x += 1e-3
                pub.publish(msg)
            node.create_timer(0.02, send)
            rclpy.spin(node)
        else:
            count, timeout = int(argv[1]), float(argv[2])
            node.create_subscription(PoseStamped, TOPIC,
                                     lambda m: received.append(m.header.frame_id), 10)
            print(json.dumps({'ready': True}), flush=True)
            deadline = time.monotonic() + timeout
            first = False
            while len(received) < count and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.1)
                if received and not first:
                    first = True
                    print(json.dumps({'first': True}), flush=True)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if argv[0] != 'pub':
            print(json.dumps({'received': len(received),
                              'frame_ids': sorted(set(received))}), flush=True)
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main(sys.argv[1:])
