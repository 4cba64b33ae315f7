"""master, in this process: hand samples taken at the tick, fused in the order received."""
import time

from geometry_msgs.msg import PoseStamped
from harness import wait_for
import numpy as np
from ppts_teleop.core.kalman_fusion import HandFusion
from ppts_teleop.core.master_loop import fusion_config
from ppts_teleop.nodes.master import Master
import pytest
import rclpy
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Joy


@pytest.fixture
def master():
    rclpy.init()
    node = Master()
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def _sample(t, position):
    msg = PoseStamped()
    msg.header.frame_id = 'haptic_left'
    ns = int(round(t * 1e9))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = position
    return msg, (ns * 1e-9, tuple(position))


def test_no_executor_serves_the_hands(master):
    assert master.subscriptions == [s for s in master.subscriptions
                                    if s not in master.subs + master.button_subs]
    assert len(master.subs) == 2 and len(master.button_subs) == 2   # clutch_button 1


def test_samples_taken_at_the_tick_are_fused_as_received(master):
    rng = np.random.default_rng(4)
    reference = HandFusion(fusion_config(master.loop.config))
    pubs = {side: master.create_publisher(PoseStamped, f'haptic/{side}/pose',
                                          qos_profile_sensor_data) for side in ('left', 'right')}
    buttons = master.create_publisher(Joy, 'haptic/right/buttons', qos_profile_sensor_data)
    assert wait_for(lambda: all(p.get_subscription_count() for p in pubs.values())
                    and buttons.get_subscription_count(), 10.0)
    t0 = master.get_clock().now().nanoseconds * 1e-9 - 0.05
    for k in range(20):                                 # both hands, one late
        side = 'left' if k % 2 == 0 else 'right'
        t = t0 + 0.0025 * k - (0.004 if k == 7 else 0.0)
        msg, (stamp, position) = _sample(t, rng.normal(0.0, 0.01, 3).tolist())
        pubs[side].publish(msg)
        reference.add(side, stamp, position)
        time.sleep(0.002)                               # received in this order
    buttons.publish(Joy(buttons=[1, 1]))                # the clutch (button 1) held
    counts = master.fusion.counters
    assert counts['left']['accepted'] == 0              # no callback: waiting for the tick
    total = [0]

    def taken():
        master.on_tick()
        total[0] = counts['left']['accepted'] + counts['right']['accepted']
        return total[0] >= 20 and master.clutch.pressed
    assert wait_for(taken, 10.0)
    assert counts == reference.counters
    assert counts['right']['reordered'] == 1
    assert master.fusion.time == reference.time
    np.testing.assert_array_equal(master.fusion.covariance, reference.covariance)
    assert master.clutched == {'left': False, 'right': True}
