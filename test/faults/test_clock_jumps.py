"""
The nodes' own clock jumps, with real processes on simulated time (docs/reliability.md).

- Back, by the player: ``bag_player --loop --clock`` of a shipped bag into master -> relay ->
  remote -> scara_sim, all with use_sim_time: at the start of the second pass every node's clock
  goes back by the bag's length. Each counts it; the relay drops what it held; the plant's time
  runs on (it does not wait for the clock to pass its old time); the remote tracks again on the
  new pass. The player's /clock runs free of the 1 kHz loops (its steps follow the machine's
  load), so the constraint is not checked here: what it would count is the load.
- Forward and back, by the test's /clock (test/sim_world.py, lockstep): set 5 s ahead or
  back under relay -> remote -> scara_sim, and under relay -> remote_composed (the plant
  advanced by the remote's own lockstep loop, which starts its grid again). Each node counts
  the jump; the relay drops what it
  held, so the command goes stale (the stale policy holds the robot) and tracking resumes on
  the new commands; the plant neither integrates the 5 s nor waits for them. The clock waits for
  every node, so the constraint and the barrier are checked here, at the paper's floor.

What is checked is counts, states and bounds on simulated time; nothing depends on how busy the
machine is (waits are deadline-bounded waits on conditions).
"""
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from harness import config, NodeProcess, wait_for
import pytest
from ros_probe import Probe
from sim_world import latest_summary, REMOTE, SIM, SimWorld, wait_summary
from std_msgs.msg import String

pytestmark = [pytest.mark.ros, pytest.mark.slow]

BAGS = Path(__file__).resolve().parents[2] / 'bags'
BAG = 'circle_steady'   # 12 s


def node_values(bucket, hardware_id):
    """Return the newest /diagnostics values of ``hardware_id``'s first task (str -> str)."""
    for _, msg in reversed(list(bucket)):
        for status in msg.status:
            if status.hardware_id == hardware_id and status.values and \
                    not status.name.endswith('rate'):
                return {kv.key: kv.value for kv in status.values}
    return {}


def count(bucket, hardware_id, key):
    """Return the newest integer ``key`` that ``hardware_id`` reported (0 before any)."""
    return int(float(node_values(bucket, hardware_id).get(key, 0)))


def _stop(procs):
    statuses = {p.exe: p.interrupt() for p in reversed(procs)}
    assert statuses == dict.fromkeys(statuses, 0), statuses


def test_a_bag_loop_sends_every_clock_back_and_the_graph_carries_on():
    with Probe() as probe:
        summaries = probe.subscribe('remote/summary', String)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        procs = [NodeProcess('scara_sim', params_file=config('scara_sim.yaml'), params=SIM),
                 NodeProcess('remote', params_file=config('remote.yaml'), params=SIM),
                 NodeProcess('relay', params_file=config('relay.yaml'), params=SIM),
                 NodeProcess('master', params_file=config('master.yaml'), params=SIM)]
        try:
            # /clock at 500 Hz of wall time, half speed: simulated time in 1 ms steps.
            procs.append(NodeProcess('bag_player', args=[
                BAGS / BAG, '--loop', '--clock', '500', '--rate', '0.5',
                '--wait-for-subscribers', '60']))
            first = wait_summary(summaries, lambda s: s.get('state') == 'TRACKING'
                                 and s.get('commands_sent', 0) > 0, 120.0)
            assert first.get('state') == 'TRACKING', procs[1].output()
            assert first['clock_jumps_back'] == 0
            jumped = wait_summary(summaries, lambda s: s['clock_jumps_back'] >= 1, 120.0)
            assert jumped['clock_jumps_back'] >= 1, procs[-1].output()
            sim_at_jump = float(node_values(diags, 'scara_sim').get('sim_time', 0.0))
            # The new pass: its stamps re-learnt, tracking again, more commands sent.
            again = wait_summary(summaries, lambda s: s['stamp_clock_jumps'] >= 1
                                 and s['state'] == 'TRACKING'
                                 and s['commands_sent'] > jumped['commands_sent'], 120.0)
            assert again['state'] == 'TRACKING' and again['stamp_clock_jumps'] >= 1, again
            assert again['commands_sent'] > jumped['commands_sent']
            assert wait_for(lambda: all(count(diags, n, 'clock_jumps_back') >= 1
                                        for n in ('scara_sim', 'relay', 'master')), 30.0), \
                {n: node_values(diags, n) for n in ('scara_sim', 'relay', 'master')}
            # The relay held the end of the first pass (0.5 s of commands): dropped, counted.
            assert count(diags, 'relay', 'clock_jump_drops') >= 1
            # The plant's time ran on from where it was (before: frozen up to 1 s, or reset).
            assert wait_for(lambda: float(node_values(diags, 'scara_sim')['sim_time'])
                            > sim_at_jump + 0.5, 60.0)
        finally:
            _stop(procs)


def _robot_side(layout):
    """Start the robot side of ``layout`` ('separate': scara_sim and remote; 'composed')."""
    if layout == 'composed':
        return [NodeProcess('remote_composed', params=REMOTE, ros_args=[
            '--params-file', config('scara_sim.yaml'), '--params-file', config('remote.yaml')])]
    return [NodeProcess('scara_sim', params_file=config('scara_sim.yaml'), params=SIM),
            NodeProcess('remote', params_file=config('remote.yaml'), params=REMOTE)]


@pytest.mark.parametrize('layout', ['separate', 'composed'])
@pytest.mark.parametrize('jump', [5.0, -5.0], ids=['forward', 'back'])
def test_a_clock_jump_stales_the_command_then_tracking_resumes_inside_the_constraint(
        jump, layout):
    ahead, behind = ('forward', 'back') if jump > 0 else ('back', 'forward')
    with Probe() as probe:
        summaries = probe.subscribe('remote/summary', String)
        diags = probe.subscribe('/diagnostics', DiagnosticArray)
        procs = [*_robot_side(layout),
                 NodeProcess('relay', params_file=config('relay.yaml'), params=SIM)]
        world = SimWorld(probe, topic='master/command_pose', stamp_lag=0.0)
        try:
            s = wait_summary(summaries, lambda s: s.get('state') == 'TRACKING'
                             and s.get('samples_after_T', 0) > 500, 120.0)
            assert s.get('state') == 'TRACKING', procs[1].output()
            # The relay in the lockstep too (it stays within RELAY_SLACK of its delay): the
            # one stale command counted below is the jump's, not a descheduled relay's.
            # (Counted from the second summary after that: the first may be older.)
            assert world.follow_relay()
            seen = len(summaries)
            assert wait_for(lambda: len(summaries) > seen + 1, 30.0)
            before = latest_summary(summaries)
            sim = node_values(diags, 'scara_sim')
            dropped, sim_time = float(sim['dropped_time']), float(sim['sim_time'])
            world.jump(jump)
            after = wait_summary(summaries, lambda s: s[f'clock_jumps_{ahead}'] == 1
                                 and s['stamp_clock_jumps'] == 1
                                 and s['state'] == 'TRACKING'
                                 and s['samples_after_T'] > before['samples_after_T'] + 1000,
                                 120.0)
            assert after[f'clock_jumps_{ahead}'] == 1 and after['state'] == 'TRACKING', after
            assert after[f'clock_jumps_{behind}'] == 0 and after['stamp_clock_jumps'] == 1
            # The relay dropped the 0.5 s it held: longer than command_timeout without a pose.
            assert after['stale_command_entries'] == before['stale_command_entries'] + 1
            # PPTS time ran on across the jump (the funnel did not widen again), and the robot
            # stayed inside it at the paper's floor, with |z1| inside the barrier.
            assert after['constraint_violations'] == 0 and after['barrier_violations'] == 0
            assert after['z1_max_after_T'] <= after['eps_bound'], after
            # (Composed, the plant is advanced by the remote's own loop, which counted it.)
            plant_counts = 'remote' if layout == 'composed' else 'scara_sim'
            assert wait_for(lambda: count(diags, 'relay', f'clock_jumps_{ahead}') == 1
                            and count(diags, plant_counts, f'clock_jumps_{ahead}') == 1, 30.0)
            assert count(diags, 'relay', 'clock_jump_drops') >= 1
            # The plant's own time ran on from where it was: it neither took the 5 s ahead for a
            # late tick (before: 4.98 s dropped, counted) nor waited for the clock to pass its
            # old time after the jump back (before: frozen).
            assert wait_for(lambda: float(node_values(diags, 'scara_sim')['sim_time'])
                            > sim_time + 1.0, 60.0)
            assert float(node_values(diags, 'scara_sim')['dropped_time']) < dropped + 1.0
        finally:
            world.close()
            _stop(procs)
