"""master, in this process: hand samples wait for the tick and are fused there in arrival order."""
from geometry_msgs.msg import PoseStamped
import numpy as np
from ppts_teleop.core.kalman_fusion import HandFusion
from ppts_teleop.core.master_loop import fusion_config
from ppts_teleop.nodes.master import Master, MAX_PENDING
import pytest
import rclpy
from rclpy.serialization import serialize_message


@pytest.fixture
def master():
    rclpy.init(args=['--ros-args', '-p', 'clutch_button:=-1'])
    node = Master()
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def _sample(t, position, frame_id='haptic_left'):
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    ns = int(round(t * 1e9))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = position
    return serialize_message(msg), (ns * 1e-9, tuple(position))


def test_samples_fused_at_the_tick_as_on_arrival(master):
    rng = np.random.default_rng(4)
    reference = HandFusion(fusion_config(master.loop.config))
    t0 = master.get_clock().now().nanoseconds * 1e-9 - 0.05
    counts = master.fusion.counters
    for k in range(20):                                 # both hands, one out of order
        side = 'left' if k % 2 == 0 else 'right'
        t = t0 + 0.0025 * k - (0.004 if k == 7 else 0.0)
        data, (stamp, position) = _sample(t, rng.normal(0.0, 0.01, 3).tolist())
        master.on_sample(side, data)
        reference.add(side, stamp, position)
    assert counts['left']['accepted'] + counts['right']['accepted'] == 0   # waiting
    master.on_tick()
    assert counts == reference.counters
    assert counts['right']['reordered'] == 1
    assert master.fusion.time == reference.time
    np.testing.assert_array_equal(master.fusion.covariance, reference.covariance)
    assert master.commands == 1


def test_at_most_max_pending_samples_wait(master):
    t0 = 1000.0
    for k in range(MAX_PENDING):
        master.on_sample('left', _sample(t0 + 0.005 * k, (0.01, 0.0, 0.0))[0])
    assert master.fusion.counters['left']['accepted'] == MAX_PENDING   # no tick: fused
    master.on_sample('left', _sample(t0 + 1.0, (0.01, 0.0, 0.0))[0])
    assert master.fusion.counters['left']['accepted'] == MAX_PENDING
