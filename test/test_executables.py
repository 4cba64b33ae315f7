"""Every console script is installed where ``ros2 run`` looks, starts, and exits 0 on Ctrl-C."""
import ast
import os
from pathlib import Path
import time

import harness
import pytest
from ros_probe import Probe

REPO = Path(__file__).resolve().parents[1]


def declared_executables():
    """Names of the console scripts setup.py declares (read from its EXECUTABLES table)."""
    tree = ast.parse((REPO / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and getattr(node.targets[0], 'id', '') == 'EXECUTABLES':
            return sorted(ast.literal_eval(node.value))
    raise AssertionError('setup.py has no EXECUTABLES table')


EXECUTABLES = declared_executables()

# Non-node tools: arguments that keep them busy long enough to be interrupted.
TOOL_ARGS = {
    'paper_results': lambda tmp: ['--out', tmp / 'paper'],
    'teleop_demo': lambda tmp: ['--out', tmp / 'demo', '--duration', '60'],
    'replay': lambda tmp: [REPO / 'bags' / 'circle_steady', '--out', tmp / 'replay'],
    'recorder': lambda tmp: ['--all', '-o', tmp / 'bag'],
    'bag_player': lambda tmp: [harness.make_test_bag(tmp / 'play', seconds=60.0)],
    'bag_info': lambda tmp: [REPO / 'bags' / 'circle_steady'],
    'bag_reindex': lambda tmp: [harness.make_test_bag(tmp / 'reindex')],
}


def test_setup_declares_the_product_nodes():
    """The node graph of the product is all there."""
    assert {'haptic_device', 'master', 'relay', 'remote', 'scara_sim', 'recorder',
            'bag_player', 'paper_results'} <= set(EXECUTABLES)


@pytest.mark.parametrize('exe', EXECUTABLES)
def test_installed_executable(exe):
    """``<prefix>/lib/ppts_teleop/<exe>`` exists and is executable."""
    path = harness.lib_dir() / exe
    assert path.is_file(), f'{path} missing: run colcon build'
    assert os.access(path, os.X_OK)


@pytest.mark.ros
@pytest.mark.parametrize('exe', EXECUTABLES)
def test_starts_and_exits_zero_on_sigint(exe, tmp_path):
    """Started as ``ros2 run ppts_teleop <exe> ... --ros-args``, it runs and exits 0 on SIGINT."""
    args = TOOL_ARGS.get(exe, lambda tmp: [])(tmp_path)
    node_name = f'check_{exe}'
    with Probe('executables_probe') as probe:
        proc = harness.NodeProcess(exe, args=args,
                                   ros_args=['-r', f'__node:={node_name}', '--log-level', 'info'])
        try:
            up = harness.wait_for(
                lambda: not proc.alive() or node_name in probe.node.get_node_names()
                or (exe in TOOL_ARGS and proc.output().strip() != ''), timeout=40.0)
            assert up, f'{exe} did not come up:\n{proc.output()}'
            if exe not in TOOL_ARGS:
                assert proc.alive(), f'{exe} ended by itself:\n{proc.output()}'
                time.sleep(1.0)
                assert proc.alive(), f'{exe} ended by itself:\n{proc.output()}'
        finally:
            status = proc.interrupt(timeout=10.0)
    assert status == 0, f'{exe} exit status {status} after SIGINT:\n{proc.output()}'
