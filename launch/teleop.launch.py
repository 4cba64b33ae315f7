"""
ROS 2 launch file of the teleoperation graph (for machines that have ros2launch).

Starts what ``teleop_demo`` starts, from the installed params files:
``ros2 launch ppts_teleop teleop.launch.py [composed:=true]``.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Devices, master, relay, and the SCARA remote with its plant (composed or separate)."""
    config = os.path.join(get_package_share_directory('ppts_teleop'), 'config')

    def params(name):
        return os.path.join(config, name)

    composed = LaunchConfiguration('composed')
    nodes = [DeclareLaunchArgument('composed', default_value='true',
                                   description='remote and plant in one process (lockstep)')]
    for side in ('left', 'right'):
        nodes.append(Node(package='ppts_teleop', executable='haptic_device',
                          name=f'haptic_{side}', parameters=[params('haptic_device.yaml'),
                                                             {'side': side}]))
    nodes += [
        Node(package='ppts_teleop', executable='master', name='master',
             parameters=[params('master.yaml')]),
        Node(package='ppts_teleop', executable='relay', name='relay',
             parameters=[params('relay.yaml')]),
        Node(package='ppts_teleop', executable='remote_composed',
             parameters=[params('remote.yaml'), params('scara_sim.yaml')],
             condition=IfCondition(composed)),
        Node(package='ppts_teleop', executable='remote', name='remote',
             parameters=[params('remote.yaml')], condition=UnlessCondition(composed)),
        Node(package='ppts_teleop', executable='scara_sim', name='scara_sim',
             parameters=[params('scara_sim.yaml')], condition=UnlessCondition(composed)),
    ]
    return LaunchDescription(nodes)
