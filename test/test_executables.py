"""Every console script is installed where ``ros2 run`` looks, starts, and exits 0 on Ctrl-C."""
import ast
import os
from pathlib import Path
import time

import harness
from ppts_teleop.tools.teleop_demo import READY_LINE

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

# The graph process whose start-up line (teleop_demo.READY_LINE) each node executable logs.
READY_OF = {'remote': 'remote', 'remote_composed': 'remote_composed', 'scara_sim': 'scara_sim',
            'relay': 'relay', 'master': 'master', 'haptic_device': 'haptic_left'}

# How long a SIGINT may take to end a tool, from its mechanism, not from a timing: teleop_demo
# stops six process groups one after the other (each given the launcher's 10 s before a
# SIGKILL) and then writes its report from the bag; a node or a plain tool gets 10 s.
STOP_TIMEOUT = {'teleop_demo': 6 * 10.0 + 60.0}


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
            if exe in READY_OF:   # the line teleop_demo waits for (its default side: left)
                line = READY_LINE[READY_OF[exe]]
                assert harness.wait_for(lambda: line in proc.output(), timeout=40.0), \
                    f'{exe} never logged {line!r}:\n{proc.output()}'
            if exe not in TOOL_ARGS:
                assert proc.alive(), f'{exe} ended by itself:\n{proc.output()}'
                time.sleep(1.0)
                assert proc.alive(), f'{exe} ended by itself:\n{proc.output()}'
        finally:
            status = proc.interrupt(timeout=STOP_TIMEOUT.get(exe, 10.0))
    assert status == 0, f'{exe} exit status {status} after SIGINT:\n{proc.output()}'


# The node executables (each spins in ppts_teleop.nodes.runtime).
NODES = ['haptic_device', 'master', 'relay', 'remote', 'scara_sim', 'remote_composed',
         'recorder']


def _started(probe, proc, exe, node_name):
    return harness.wait_for(
        lambda: not proc.alive() or node_name in probe.node.get_node_names()
        or (exe == 'recorder' and proc.output().strip() != ''), timeout=40.0)


@pytest.mark.ros
@pytest.mark.parametrize('stop', ['SIGTERM', 'SIGINT twice'])
@pytest.mark.parametrize('exe', NODES)
def test_exits_zero_on_sigterm_and_on_a_second_sigint(exe, stop, tmp_path):
    """SIGTERM, and a second SIGINT during the clean-up, also end a node with 0, no traceback."""
    import signal

    args = TOOL_ARGS.get(exe, lambda tmp: [])(tmp_path)
    node_name = f'stop_{exe}'
    with Probe('executables_stop_probe') as probe:
        proc = harness.NodeProcess(exe, args=args, ros_args=['-r', f'__node:={node_name}'])
        try:
            assert _started(probe, proc, exe, node_name), proc.output()
            assert proc.alive(), proc.output()
            if stop == 'SIGTERM':
                proc.proc.send_signal(signal.SIGTERM)
            else:
                proc.proc.send_signal(signal.SIGINT)
                time.sleep(0.02)
                proc.proc.send_signal(signal.SIGINT)
            status = proc.wait(10.0)
        finally:
            if proc.alive():
                proc.interrupt()
    assert status == 0, f'{exe} exit status {status} after {stop}:\n{proc.output()}'
    assert 'Traceback' not in proc.output(), proc.output()


@pytest.mark.ros
def test_the_old_executor_can_be_chosen_and_a_bad_choice_is_refused():
    """PPTS_EXECUTOR=single runs the SingleThreadedExecutor (exit 0); an unknown name: exit 2."""
    with Probe('executables_executor_probe') as probe:
        proc = harness.NodeProcess('haptic_device', env={'PPTS_EXECUTOR': 'single'},
                                   ros_args=['-r', '__node:=single_haptic'])
        try:
            assert _started(probe, proc, 'haptic_device', 'single_haptic'), proc.output()
            assert proc.alive(), proc.output()
        finally:
            status = proc.interrupt(timeout=10.0)
    assert status == 0, proc.output()
    bad = harness.NodeProcess('haptic_device', env={'PPTS_EXECUTOR': 'bogus'})
    assert bad.wait(30.0) == 2, bad.output()
    assert "PPTS_EXECUTOR='bogus'" in bad.output()


def _threads_of(pid):
    return [Path(f'/proc/{pid}/task/{tid}') for tid in os.listdir(f'/proc/{pid}/task')]


@pytest.mark.ros
def test_cpu_affinity_and_nice_apply_to_every_thread():
    """cpu_affinity and nice parameters reach all threads of the process (DDS threads too)."""
    cpu = sorted(os.sched_getaffinity(0))[0]
    with Probe('executables_sched_probe') as probe:
        proc = harness.NodeProcess('haptic_device', params={'cpu_affinity': [cpu], 'nice': 7},
                                   ros_args=['-r', '__node:=sched_haptic'])
        try:
            assert _started(probe, proc, 'haptic_device', 'sched_haptic'), proc.output()
            assert harness.wait_for(lambda: 'scheduling' in proc.output(), 10.0), proc.output()
            threads = _threads_of(proc.proc.pid)
            assert len(threads) > 1
            for task in threads:
                assert os.sched_getaffinity(int(task.name)) == {cpu}
                nice = int((task / 'stat').read_text().rsplit(')', 1)[1].split()[16])
                assert nice == 7, task
        finally:
            status = proc.interrupt(timeout=10.0)
    assert status == 0, proc.output()


@pytest.mark.ros
def test_an_impossible_scheduling_request_warns_once_and_runs_on():
    """A CPU id that does not exist: one warning, the node runs with the default scheduling."""
    with Probe('executables_sched_bad_probe') as probe:
        proc = harness.NodeProcess('haptic_device', params={'cpu_affinity': [4095]},
                                   ros_args=['-r', '__node:=sched_bad_haptic'])
        try:
            assert _started(probe, proc, 'haptic_device', 'sched_bad_haptic'), proc.output()
            assert harness.wait_for(lambda: 'scheduling not applied' in proc.output(), 10.0)
            assert proc.alive(), proc.output()
            assert proc.output().count('scheduling not applied') == 1
        finally:
            status = proc.interrupt(timeout=10.0)
    assert status == 0, proc.output()


@pytest.mark.ros
def test_a_node_that_never_catches_up_still_stops_on_sigint(tmp_path):
    """
    SIGINT ends a node whose event queue never empties, with 0 (the stop future, runtime.py).

    rclpy's EventsExecutor ends a timed spin only on an empty queue; the flood node publishes
    two messages for each it takes, so before the fix it never stopped (seen: over 15 s, and
    a master killed after 10 s in a stress run).
    """
    import signal
    import subprocess
    import sys

    log = open(tmp_path / 'flood.log', 'wb')
    proc = subprocess.Popen([sys.executable, str(REPO / 'test' / 'flood_node.py')],
                            stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            env=dict(os.environ, PYTHONUNBUFFERED='1'))
    output = (tmp_path / 'flood.log').read_text
    try:
        assert harness.wait_for(lambda: 'flooding' in output() or proc.poll() is not None,
                                timeout=40.0), output()
        assert proc.poll() is None, output()
        proc.send_signal(signal.SIGINT)
        try:
            status = proc.wait(30.0)
        except subprocess.TimeoutExpired:
            status = None
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
        log.close()
    assert status == 0, f'exit status {status} after SIGINT (None: still running after 30 s):\n' \
        + output()
    assert 'Traceback' not in output(), output()
