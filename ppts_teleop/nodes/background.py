"""
An rclpy participant spinning in a background thread of this process.

The demo's progress line (tools/teleop_demo.py) and the benchmarks listen with it; the tests'
probe (test/ros_probe.py) is this class plus deadline-bounded waits.
"""
import threading
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions


class BackgroundNode:
    """
    A node spinning in a background thread with its own context.

    ``messages[topic]`` collects ``(receive time s, msg)`` for each subscription; other
    entities can be made on ``.node`` directly. ``signal_handlers=False`` leaves Ctrl-C to the
    caller (rclpy then installs no SIGINT handler).
    """

    def __init__(self, name, signal_handlers=True):
        self.context = Context()
        options = None if signal_handlers else SignalHandlerOptions.NO
        rclpy.init(context=self.context, signal_handler_options=options)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages = {}
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._running = True
        self._thread.start()

    def _spin(self):
        while self._running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def subscribe(self, topic, msg_type, qos=None, sensor=False, stamp=time.monotonic):
        """
        Collect messages of ``topic``; returns the list they are appended to.

        Each with its receive time from ``stamp()`` (s): time.monotonic by default, time.time
        for the clock of the ROS system time (what the nodes' clocks read without sim time).
        """
        bucket = self.messages.setdefault(topic, [])
        profile = qos_profile_sensor_data if sensor else (qos or 100)

        def callback(msg):
            with self._lock:
                bucket.append((stamp(), msg))

        self.node.create_subscription(msg_type, topic, callback, profile)
        return bucket

    def publisher(self, topic, msg_type, qos=10, sensor=False):
        """Create a publisher on ``topic``."""
        return self.node.create_publisher(
            msg_type, topic, qos_profile_sensor_data if sensor else qos)

    def count(self, topic):
        """Return the number of messages received on ``topic``."""
        with self._lock:
            return len(self.messages.get(topic, []))

    def close(self):
        """Stop spinning and shut the context down."""
        self._running = False
        self._thread.join(2.0)
        self.node.destroy_node()
        self.executor.shutdown(timeout_sec=0.5)
        rclpy.try_shutdown(context=self.context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
