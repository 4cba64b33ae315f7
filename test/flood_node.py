"""
A node that never catches up, spun by ``ppts_teleop.nodes.runtime`` (test_executables).

Each message it takes makes it publish two more to itself, so its executor's event queue grows
without end: what a busy machine does to a node, made certain. Prints ``flooding`` once the
queue is behind.
"""
import sys

from ppts_teleop.nodes.runtime import run_node
from rclpy.node import Node
from rclpy.qos import QoSProfile
from std_msgs.msg import Float64

BEHIND = 200  # messages taken before it reports that it floods


class Flood(Node):
    """Publishes two messages to itself for each one it takes."""

    def __init__(self):
        super().__init__('flood')
        self.taken = 0
        self.pub = self.create_publisher(Float64, 'flood', QoSProfile(depth=50))
        self.create_subscription(Float64, 'flood', self.on_message, QoSProfile(depth=50))
        self.create_timer(0.05, self.start)

    def start(self):
        if self.taken == 0:
            self.pub.publish(Float64(data=0.0))

    def on_message(self, msg):
        self.taken += 1
        if self.taken == BEHIND:
            print('flooding', flush=True)
        self.pub.publish(Float64(data=msg.data + 1.0))
        self.pub.publish(Float64(data=msg.data + 1.0))


if __name__ == '__main__':
    sys.exit(run_node(Flood))
