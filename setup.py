"""Install ppts_teleop as an ament_python package (executables under lib/ppts_teleop)."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'ppts_teleop'

# Every executable `ros2 run ppts_teleop <name>` starts: name -> module:function.
EXECUTABLES = {
    'haptic_device': 'ppts_teleop.nodes.haptic_device:main',
    'master': 'ppts_teleop.nodes.master:main',
    'relay': 'ppts_teleop.nodes.relay:main',
    'remote': 'ppts_teleop.nodes.remote:main',
    'scara_sim': 'ppts_teleop.nodes.scara_sim:main',
    'remote_composed': 'ppts_teleop.nodes.remote_composed:main',
    'recorder': 'ppts_teleop.nodes.recorder:main',
    'bag_player': 'ppts_teleop.nodes.bag_player:main',
    'bag_info': 'ppts_teleop.nodes.bag_info:main',
    'bag_reindex': 'ppts_teleop.nodes.bag_reindex:main',
    'paper_results': 'ppts_teleop.tools.paper_results:main',
    'teleop_demo': 'ppts_teleop.tools.teleop_demo:main',
    'replay': 'ppts_teleop.tools.replay:main',
}

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['urdf/*.urdf']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/urdf', glob('ppts_teleop/urdf/*.urdf')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ppts_teleop maintainers',
    maintainer_email='maintainers@ppts-teleop.org',
    description='PPTS event-triggered teleoperation stack for ROS 2 Jazzy',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [f'{name} = {target}' for name, target in EXECUTABLES.items()],
    },
)
