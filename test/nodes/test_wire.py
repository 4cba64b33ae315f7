"""joint_states: standard subscribers of either reliability get it; the remote's raw read works."""
import json
import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from harness import config, NodeProcess, wait_for
import numpy as np
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from ros_probe import Probe
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String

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


def _states_received(diagnostics):
    for _, msg in reversed(diagnostics):
        for status in msg.status:
            if status.name == 'remote: joint_states rate':
                return int({kv.key: kv.value for kv in status.values}['events since startup'])
    return None


@pytest.mark.ros
def test_remote_reads_raw_joint_states_of_a_foreign_publisher_and_rejects_bad_ones():
    """A tool's JointState (other joint order, a frame id, RELIABLE) is read; NaN is refused."""
    with Probe() as probe, NodeProcess('remote', params_file=config('remote.yaml')) as remote:
        summaries = probe.subscribe('remote/summary', String)
        diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
        pub = probe.publisher('joint_states', JointState, qos=_qos(ReliabilityPolicy.RELIABLE))
        good = JointState(name=list(reversed(NAMES)), position=[0.9, 0.3], velocity=[0.0, 0.1],
                          effort=[0.0, 0.0])
        good.header.frame_id = 'base_link'
        bad = JointState(name=NAMES, position=[math.nan, 0.3], velocity=[0.0, 0.0])
        assert wait_for(lambda: pub.get_subscription_count() > 0, 20.0), remote.output()

        def summary():
            return json.loads(summaries[-1][1].data) if summaries else {}
        for _ in range(100):
            pub.publish(good)
            time.sleep(0.01)
        for _ in range(5):
            pub.publish(bad)
            time.sleep(0.05)
        assert wait_for(lambda: summary().get('feedback_rejected', 0) >= 1, 10.0), \
            remote.output()
        rejected = summary()['feedback_rejected']
        assert rejected <= 5
        assert wait_for(lambda: (_states_received(diagnostics) or 0) >= rejected + 50, 10.0), \
            (_states_received(diagnostics), rejected)
        assert remote.interrupt() == 0
