"""The deterministic replay of each shipped operator bag: repeatable, true to its references."""
import json
from pathlib import Path

import numpy as np

from ppts_teleop.tools.replay import replay, traces

import pytest

BAGS = Path(__file__).resolve().parents[2] / 'bags'
CONFIG = Path(__file__).resolve().parents[2] / 'config'
SESSIONS = sorted(p.name for p in BAGS.iterdir() if (p / 'metadata.yaml').is_file())


def test_three_sessions_are_shipped():
    """Steady circle, fast circle with tremor, and a hand dropout, each with its references."""
    assert SESSIONS == ['circle_fast_tremor', 'circle_steady', 'hand_dropout']
    for name in SESSIONS:
        ref = BAGS / f'{name}.reference'
        assert (ref / 'replay.npz').is_file() and (ref / 'graph' / 'metadata.yaml').is_file()


# The operator side (fusion, delay, reference, workspace map) is open loop: round-off stays
# round-off. The closed loop amplifies it: one ulp of the start position drifts 7.7e-5 rad and a
# trigger that fires one period earlier or later changes the command from there on
# (bags/README.md). The references were made on one CPU; another CPU rounds some
# transcendental functions (libm, NumPy's vectorised loops, chosen by instruction set)
# differently by an ulp, so there the closed-loop traces part by up to the tracking error
# itself (seen: 1.1e-4 rad, 3 % other event counts) and meet the same bounds.
OPEN_LOOP = ('t', 'x1d', 'lower', 'upper', 'tool_desired')
CLOSED_LOOP_TOL = {'q': 1e-3, 'e1': 1e-3, 'z1': 1e-3, 'tool': 1e-3,    # rad, rad, rad, m
                   'v': 0.2, 'e2': 0.3, 'u': 10.0}                       # rad/s, rad/s, N m


@pytest.mark.parametrize('name', SESSIONS)
def test_replay_is_deterministic_and_follows_the_reference(name):
    """
    Repeat a replay to the bit, and follow the reference's traces; the PPTS promises hold.

    Open-loop traces to 1e-9, the closed loop within round-off amplified (bounds above).
    """
    ref = BAGS / f'{name}.reference'
    result = replay(BAGS / name, CONFIG)
    got = traces(result)
    again = traces(replay(BAGS / name, CONFIG))
    for key in got:
        assert np.array_equal(got[key], again[key]), key
    expected = np.load(ref / 'replay.npz')
    assert sorted(got) == sorted(expected.files)
    assert set(OPEN_LOOP) | set(CLOSED_LOOP_TOL) | {'event_t', 'event_u'} == set(got)
    for key in OPEN_LOOP:
        np.testing.assert_allclose(got[key], expected[key], rtol=0, atol=1e-9, err_msg=key)
    for key, tol in CLOSED_LOOP_TOL.items():
        np.testing.assert_allclose(got[key], expected[key], rtol=0, atol=tol, err_msg=key)
    summary = json.loads((ref / 'replay_summary.json').read_text())
    for key in ('control_periods', 'constraint_violations'):
        assert result.summary[key] == summary[key], key
    for key in ('commands_sent', 'trigger_counts'):
        assert np.allclose(result.summary[key], summary[key], rtol=0.1, atol=0), key
    assert result.summary['constraint_violations'] == 0
    assert result.summary['z1_max_after_T'] <= result.summary['eps_bound']
    assert result.summary['commands_sent'] < 0.7 * result.summary['control_periods']
