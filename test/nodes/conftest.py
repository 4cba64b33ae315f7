"""Fixtures of the node tests that build a node in this process."""
from ppts_teleop.nodes.remote import Remote
import pytest
import rclpy


@pytest.fixture
def remote():
    """Yield a Remote node on the default context, not spun (the test calls its methods)."""
    rclpy.init()
    node = Remote()
    yield node
    node.destroy_node()
    rclpy.try_shutdown()
