"""The remote takes joint_states and the command poses at the start of each period, itself."""
import time

from geometry_msgs.msg import PoseStamped
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState


@pytest.mark.ros
def test_the_period_takes_the_newest_joint_state_itself(remote):
    assert remote.state_sub is not None
    assert remote.state_sub not in remote.subscriptions    # no executor serves it
    assert remote.pose_sub not in remote.subscriptions     # nor the command poses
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


@pytest.mark.ros
def test_the_period_takes_the_command_poses_that_came_arriving_at_its_start(remote):
    pub = remote.create_publisher(PoseStamped, 'delayed/command_pose', 10)
    deadline = time.monotonic() + 10.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    base = remote.get_clock().now().nanoseconds
    for k in range(2):                   # two poses 10 ms apart, both before the period
        pose = PoseStamped()
        pose.header.stamp.sec, pose.header.stamp.nanosec = divmod(base + k * 10 ** 7, 10 ** 9)
        pose.pose.position.x, pose.pose.position.y = 0.3, 0.1
        pub.publish(pose)
    time.sleep(0.5)                      # delivered to the reader (reliable, depth 100)
    assert remote.poses_received == 0 and not remote.loop.reference.ready   # no callback ran
    while remote.poses_received < 2 and time.monotonic() < deadline:
        remote.on_control()
        time.sleep(0.01)
    assert remote.poses_received == 2 and remote.loop.reference.ready
    assert remote.loop.stats.duplicates == remote.loop.stats.out_of_order == 0
