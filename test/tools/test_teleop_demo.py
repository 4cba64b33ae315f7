"""
The main job: the whole graph for a short run, then its report (summary.json, .md, plots).

No wall-clock figure is asserted here (the machine is shared): timing targets are benchmark
figures (``make bench``). What is checked is the mechanism: every process exits 0, the report
is complete, the relay forwards every command unchanged and in order and never early, commands
are trigger events, keep-alives (labelled) or stale-feedback zeros only, and the counters the
report gains are there. No count is
compared with a number of periods that ran (that depends on the load): the bounds used are the
mechanism's (at most one command per control period; the relay's delay never below 0.5 s).
"""
import ast
import json

import harness

from ppts_teleop.tools.teleop_demo import REALTIME_PRIORITY, remote_priority
from ppts_teleop.tools.teleop_report import read_run

import pytest

SEPARATE = {'recorder', 'remote', 'scara_sim', 'relay', 'master', 'haptic_left',
            'haptic_right'}


@pytest.fixture(scope='module')
def demo(tmp_path_factory):
    """One short run of ``teleop_demo`` (the default: separate layout) and what it wrote."""
    out = tmp_path_factory.mktemp('demo')
    proc = harness.NodeProcess('teleop_demo', args=['--out', out, '--duration', '12', '--quiet'])
    status = proc.wait(150.0)
    assert status == 0, proc.output()
    return out, json.loads((out / 'summary.json').read_text()), proc.output()


@pytest.fixture(scope='module')
def run(demo):
    """Return the run's bag, deserialized: topic -> [(receive time s, message)]."""
    return read_run(demo[0] / 'bag')


KEYS = ['z1_max_after_T', 'e1_max_after_T', 'e2_max_after_T', 'eps_bound',
        'constraint_violations', 'commands_sent', 'control_periods', 'relay_delay_p50',
        'relay_delay_p99', 'e2e_latency_p50', 'e2e_latency_p99', 'deadline_misses',
        'control_stalls', 'control_gap_max', 'hand_dropouts', 'cpu_cores_total',
        'keepalive_commands', 'keepalive_commands_recorded']


@pytest.mark.slow
@pytest.mark.ros
def test_every_node_exits_zero_and_the_report_is_complete(demo):
    """All processes, each its own, exit 0 on SIGINT; summary.json has the keys; plots written."""
    out, summary, _ = demo
    assert summary['layout'] == 'separate'
    assert summary['executor'] == 'events'
    assert summary['dds_transports'] == 'UDPv4'   # conftest: the demo's own default
    # the remote: remote.yaml, then the demo's overlay (Girard's dynamic trigger)
    assert summary['remote_params_files'] == ['remote.yaml', 'remote_demo.yaml']
    assert summary['trigger'] == 'dynamic'
    assert set(summary['exit_statuses']) == SEPARATE
    assert set(summary['exit_statuses'].values()) == {0}
    for key in KEYS:
        assert isinstance(summary[key], (int, float)), key
    for png in ('paths.png', 'tracking.png', 'triggers.png'):
        assert (out / png).stat().st_size > 10000
    assert '| ‖z1‖ max for t > T (rad) |' in (out / 'summary.md').read_text()


@pytest.mark.slow
@pytest.mark.ros
def test_the_timed_path_asks_for_fifo_the_remote_above_plant_and_relay(demo):
    """Plant and relay ask for priority 10, the remote for 20 (each node logs what it asked)."""
    out, summary, _ = demo
    assert summary['realtime_priority'] == REALTIME_PRIORITY
    assert summary['remote_realtime_priority'] == remote_priority(REALTIME_PRIORITY) == 20
    asked = {}
    for node in ('scara_sim', 'remote', 'relay', 'master'):
        # 'scheduling: {...}' when applied, '... (asked: {...})' when the system refused it
        lines = [line for line in (out / 'logs' / f'{node}.log').read_text().splitlines()
                 if ': scheduling: {' in line or 'scheduling not applied' in line]
        assert len(lines) <= 1, (node, lines)
        asked[node] = ast.literal_eval('{' + lines[0].rsplit('{', 1)[1].rstrip(')'))[
            'realtime_priority'] if lines else 0
    assert asked == {'scara_sim': 10, 'remote': 20, 'relay': 10, 'master': 0}
    assert remote_priority(0) == 0 and remote_priority(95) == 99


@pytest.mark.slow
@pytest.mark.ros
def test_cpu_is_measured_per_process(demo):
    """cpu_cores has every process, each used some CPU, and the total is their sum."""
    _, summary, _ = demo
    cores = summary['cpu_cores']
    assert set(cores) == SEPARATE
    assert all(value > 0.0 for value in cores.values()), cores
    assert summary['cpu_cores_total'] == pytest.approx(sum(cores.values()), abs=2e-3)
    assert summary['cpu_window_s'] > 0.0


@pytest.mark.slow
@pytest.mark.ros
def test_relay_forwards_every_command_unchanged_in_order_and_never_early(demo, run):
    """
    Delayed poses are the master's, same stamp and position, in order; the relay loses none.

    The relay releases an item once its due time (arrival + 0.5 s) has passed, so its own
    achieved delay is never below 0.5 s; how much later depends on the load (benchmark figure).
    """
    _, summary, _ = demo
    sent = [(m.header.stamp.sec, m.header.stamp.nanosec, m.pose.position.x, m.pose.position.y)
            for _, m in run['/master/command_pose']]
    delayed = [(m.header.stamp.sec, m.header.stamp.nanosec, m.pose.position.x,
                m.pose.position.y) for _, m in run['/delayed/command_pose']]
    assert sent and delayed
    # Each delayed copy is the master's command of the same stamp, unchanged, and the copies
    # keep the master's order. (Compared where the recorder holds both: it may have missed the
    # first commands, sent before it had discovered the master; from the first one it holds,
    # it holds them all, so every later delayed copy has its original.)
    positions = {}
    for item in sent:
        positions.setdefault(item[:2], set()).add(item[2:])
    compared = [item for item in delayed if item[:2] in positions]
    assert compared == [item for item in delayed if item[:2] >= sent[0][:2]]
    assert all(item[2:] in positions[item[:2]] for item in compared)
    stamps = [item[:2] for item in delayed]
    assert stamps == sorted(stamps)
    relay = [s for _, msg in run['/diagnostics'] for s in msg.status if s.hardware_id == 'relay']
    assert relay
    last = {kv.key: kv.value for kv in relay[-1].values}
    assert int(last['lost']) == 0 and int(last['overflow']) == 0
    assert int(last['pushed']) == int(last['released']) + int(last['queued'])
    assert float(last['delay_p50_s']) >= 0.5
    # Device sample -> effort command includes the link: never shorter than the delay.
    assert summary['e2e_latency_p50'] >= 0.5
    assert summary['relay_delay_samples'] == len(compared)


@pytest.mark.slow
@pytest.mark.ros
def test_commands_only_on_events_and_the_counters(demo):
    """Commands = trigger events (+ keep-alives, + zeros on stale feedback), events <= periods."""
    _, summary, _ = demo
    assert summary['commands_recorded'] == summary['trigger_events_recorded'] \
        + summary['zero_commands_recorded'] + summary['keepalive_commands_recorded']
    # The remote's self-report is older than the end of the recording (by up to its period,
    # more under load): it counts commands the recorder has received.
    assert 0 < summary['commands_sent'] <= summary['commands_recorded']
    # The trigger (eqs. 9-10) is evaluated once per control period: at most one command each.
    assert summary['commands_sent'] <= summary['control_periods']
    assert summary['deadline_misses'] >= 0
    assert summary['hand_dropouts'] >= 0
    assert summary['hand_samples']['left'] > 0 and summary['hand_samples']['right'] > 0
