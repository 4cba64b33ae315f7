"""The remote reads joint_states at the start of each period: taken, never an executor callback."""
import time

from ppts_teleop.nodes.remote import CALLBACK_GUARD
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState


@pytest.mark.ros
def test_the_period_takes_the_newest_joint_state_itself(remote):
    assert remote.state_sub is not None
    assert remote.state_sub not in remote.subscriptions    # no executor serves it
    assert remote.timer.guard_ns == round(CALLBACK_GUARD * 1e9) > 0
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                     history=HistoryPolicy.KEEP_LAST)
    pub = remote.create_publisher(JointState, 'joint_states', qos)
    deadline = time.monotonic() + 10.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    for k in range(3):                   # three states before the period: depth 1 keeps one
        state = JointState(name=['scara_joint2', 'scara_joint1'], position=[0.2, 0.1 * k],
                           velocity=[0.0, 0.0], effort=[0.0, 0.0])
        state.header.stamp = remote.get_clock().now().to_msg()
        pub.publish(state)
        time.sleep(0.05)
    time.sleep(0.5)                      # delivered to the reader (it keeps the newest)
    while remote.states_received == 0 and time.monotonic() < deadline:
        remote.on_control()              # one control period: it reads, then updates
        time.sleep(0.01)
    assert remote.states_received == 1                      # the newest only
    assert list(remote.loop.x1) == pytest.approx([0.2, 0.2])  # by joint name: joint1 = 0.1 k
    remote.on_control()
    assert remote.states_received == 1                      # nothing new: nothing taken
