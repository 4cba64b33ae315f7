"""The test-side rclpy participant: a BackgroundNode with deadline-bounded waits."""
import time

from ppts_teleop.nodes.background import BackgroundNode


class Probe(BackgroundNode):
    """A background node for tests (default name ``test_probe``) that can wait for messages."""

    def __init__(self, name='test_probe', signal_handlers=True):
        super().__init__(name, signal_handlers=signal_handlers)

    def wait_count(self, topic, n, timeout):
        """Wait until ``topic`` has at least ``n`` messages; return the count reached."""
        deadline = time.monotonic() + timeout
        while self.count(topic) < n and time.monotonic() < deadline:
            time.sleep(0.02)
        return self.count(topic)
