"""The loop's CDR images reach standard subscribers of either reliability, and back."""
from harness import config, NodeProcess, wait_for
import numpy as np
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from ros_probe import Probe
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

NAMES = ['scara_joint1', 'scara_joint2']
TAU = [1.5, -0.5]


def _qos(reliability):
    return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST, reliability=reliability)


@pytest.mark.ros
def test_joint_states_reach_reliable_and_best_effort_tools_and_commands_are_applied():
    with Probe() as probe, NodeProcess('scara_sim', params_file=config('scara_sim.yaml'),
                                       params={'initial_position': [0.3, 0.9]}) as sim:
        # robot_state_publisher and rviz subscribe RELIABLE; the remote BEST_EFFORT.
        reliable = probe.subscribe('joint_states', JointState,
                                   qos=_qos(ReliabilityPolicy.RELIABLE))
        probe.messages['joint_states_best_effort'] = best_effort = []
        probe.node.create_subscription(
            JointState, 'joint_states', lambda msg: best_effort.append(msg),
            _qos(ReliabilityPolicy.BEST_EFFORT))
        assert probe.wait_count('joint_states', 50, 20.0) >= 50, sim.output()
        assert wait_for(lambda: len(best_effort) >= 50, 20.0), sim.output()
        for msg in [m for _, m in reliable[-20:]] + best_effort[-20:]:
            assert list(msg.name) == NAMES and msg.header.frame_id == ''
            assert len(msg.position) == len(msg.velocity) == len(msg.effort) == 2
        stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in reliable]
        assert all(b > a for a, b in zip(stamps, stamps[1:]))
        assert np.allclose(reliable[0][1].position, [0.3, 0.9], atol=1e-3)

        # A standard command message, with a layout as a user's tool may send, is applied.
        pub = probe.publisher('effort_controller/commands', Float64MultiArray)
        command = Float64MultiArray(data=TAU)
        command.layout.dim = [MultiArrayDimension(label='joint', size=2, stride=2)]

        def applied():
            pub.publish(command)
            return np.allclose(reliable[-1][1].effort, TAU)
        assert wait_for(applied, 10.0, interval=0.2), sim.output()
        assert sim.interrupt() == 0
