"""
Each shipped operator bag, played on bag time into the real node graph, against its references.

The operator side (master, relay) runs on bag time (``use_sim_time`` with the player's /clock);
the SCARA (remote_composed: controller with its plant in lockstep) runs in real time on its own
clock, as a robot does when a recorded session is replayed into it. Tolerances against the
reference run recorded next to each bag: after T, wherever both runs were asked for the same
place (desired tool positions within 0.5 mm), the tool went within 2 mm of the reference tool;
and the trigger count within a factor of three (the trigger and the sampled loop form a limit
cycle whose event rate depends on timing: repeated runs of one bag spread by x2.3).

Nothing asserted depends on how busy the machine is: the remote runs on the wall clock, so how
many control periods ran in the bag's 20-30 s depends on the load, and no count of periods or
samples is compared with a fixed number. What holds by mechanism: the trigger sends at most one
command per control period (eqs. 9-10 are evaluated once per period); every effort command the
recorder got is one trigger event (the recorder is subscribed to every topic before the player
starts, so it sees both streams from their first message); the PPTS bound and the constraint.
The remote plays the commands back with a margin of LEAD over the link's minimum delay (the
``reference.lead`` parameter, 10 ms in remote.yaml, for network jitter): the operator side runs
niced on a shared machine and its commands can come that much later than the fastest ones;
a command later than the margin makes the reference jump (a violation by the lateness of the
machine, not by the controller). The path is compared where both runs were asked for the same
place, so the playback offset does not enter it.
"""
from pathlib import Path

import harness

import numpy as np

from ppts_teleop.core.keepalive import KEEPALIVE_LABEL
from ppts_teleop.core.scara import Scara
from ppts_teleop.tools.teleop_demo import BACKGROUND
from ppts_teleop.tools.teleop_report import controller_table, last_summary, read_run

import pytest

BAGS = Path(__file__).resolve().parents[1] / 'bags'
SESSIONS = sorted(p.name for p in BAGS.iterdir() if (p / 'metadata.yaml').is_file())
LEAD = 0.2  # s, below command_timeout (0.25 s): a command later than that is stale anyway
TOPICS = ['/effort_controller/commands', '/remote/controller_state', '/remote/trigger_events',
          '/remote/summary']


def tool_paths(topics, T):
    """Desired and actual tool positions (m) after T, from the recorded joint positions."""
    table = controller_table(topics)
    scara = Scara()
    keep = table['t'] >= T

    def fk(prefix):
        return np.array([scara.fk(np.array(q)) for q in
                         zip(table[f'{prefix}0'][keep], table[f'{prefix}1'][keep])])

    return fk('x1d'), fk('x1')


def path_error(run, reference, same_place=5e-4):
    """
    Largest tool distance (m) to the reference where both were asked for the same place.

    Returns the error and the number of points compared.
    """
    desired, actual = run
    ref_desired, ref_actual = reference
    d = np.linalg.norm(desired[:, None, :] - ref_desired[None, :, :], axis=2)
    nearest = d.argmin(axis=1)
    shared = d[np.arange(len(desired)), nearest] < same_place
    errors = np.linalg.norm(actual[shared] - ref_actual[nearest[shared]], axis=1)
    return float(errors.max()), int(shared.sum())


@pytest.mark.slow
@pytest.mark.ros
@pytest.mark.parametrize('name', SESSIONS)
def test_bag_through_the_node_graph(name, tmp_path):
    """PPTS bound after T, no violation, and within tolerance of the reference outputs."""
    out = tmp_path / 'out'
    sim = {'use_sim_time': True}
    low = BACKGROUND  # as the demo: everything but the control loop yields the CPU to it
    procs = [harness.NodeProcess('recorder', args=[*TOPICS, '-o', out], nice=low),
             harness.NodeProcess('remote_composed', params_file=harness.config('remote.yaml'),
                                 ros_args=['--params-file', harness.config('scara_sim.yaml')],
                                 params={'reference.lead': LEAD}),
             harness.NodeProcess('relay', params_file=harness.config('relay.yaml'), params=sim,
                                 nice=low),
             harness.NodeProcess('master', params_file=harness.config('master.yaml'),
                                 params=sim, nice=low)]
    try:
        recorder = procs[0]
        for topic in TOPICS:
            assert recorder.wait_output(f"Subscribed to topic '{topic}'", 60.0), \
                recorder.output()
        # The player waits (deadline-bounded) until master has subscribed to the hands.
        player = harness.NodeProcess('bag_player', args=[BAGS / name, '--clock', '200',
                                                         '--wait-for-subscribers', '60'],
                                     nice=low)
        assert player.wait(150.0) == 0, player.output()
        assert 'Counts read match the metadata' in player.output()
    finally:
        statuses = {p.exe: p.interrupt() for p in reversed(procs)}
    assert statuses == dict.fromkeys(statuses, 0), statuses
    run = read_run(out)
    summary = last_summary(run)
    reference = read_run(BAGS / f'{name}.reference' / 'graph')
    ref_summary = last_summary(reference)
    assert summary['constraint_violations'] == 0
    assert summary['z1_max_after_T'] <= summary['eps_bound']
    assert summary['samples_after_T'] > 0
    efforts = run['/effort_controller/commands']
    commands = len(efforts)
    # Commands are trigger events, keep-alives (labelled) and the zero efforts sent on stale
    # feedback; the remote stops (SIGINT, between callbacks) before the recorder, so no pair is
    # cut in two.
    keepalives = sum(1 for _, m in efforts if m.layout.dim and m.layout.dim[0].label ==
                     KEEPALIVE_LABEL)
    zeros = sum(1 for _, m in efforts if not m.layout.dim and not any(m.data))
    assert commands - zeros - keepalives == len(run['/remote/trigger_events'])
    assert 0 < summary['commands_sent'] <= summary['control_periods']
    assert 1 / 3 < commands / len(reference['/effort_controller/commands']) < 3.0
    T = summary['T']
    error, compared = path_error(tool_paths(run, T), tool_paths(reference, T))
    assert compared > 10
    assert error < 2e-3
    assert ref_summary['constraint_violations'] == 0
