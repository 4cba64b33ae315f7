"""Shared fixtures: isolated DDS per test run, paths of the installed package."""
import os
from pathlib import Path
import sys

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import harness  # noqa: E402, I100
from ppts_teleop.tools.teleop_demo import TRANSPORTS, TRANSPORTS_ENV  # noqa: E402, I100

# Every ROS participant this test process or its children create stays on this machine, on a
# domain that no other concurrent run holds.
_DOMAIN = harness.claim_domain()
os.environ['ROS_DOMAIN_ID'] = str(_DOMAIN.domain_id)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
# The transports the demo gives its graph on one host (teleop_demo.py: no shared memory).
os.environ.setdefault(TRANSPORTS_ENV, TRANSPORTS)


def pytest_configure(config):
    """Register markers."""
    config.addinivalue_line('markers', 'linter: static checks (style, types, dependencies)')
    config.addinivalue_line('markers', 'slow: long integration test (full node graph, bags)')
    config.addinivalue_line('markers', 'ros: starts ROS processes or participants')


@pytest.fixture(scope='session')
def ros_domain():
    """Return the ROS_DOMAIN_ID this test run owns."""
    return _DOMAIN.domain_id


@pytest.fixture(scope='session')
def install_lib():
    """Folder that ``ros2 run ppts_teleop <exe>`` executes from."""
    return harness.lib_dir()


@pytest.fixture
def start():
    """Start executables (harness.NodeProcess); whatever still runs is stopped afterwards."""
    started = []

    def launch(*args, **kwargs):
        started.append(harness.NodeProcess(*args, **kwargs))
        return started[-1]
    yield launch
    for proc in started:
        if proc.alive():
            proc.interrupt()
