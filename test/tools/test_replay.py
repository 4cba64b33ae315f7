"""The deterministic replay of each shipped operator bag reproduces its reference outputs."""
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


@pytest.mark.parametrize('name', SESSIONS)
def test_replay_reproduces_the_reference(name):
    """Same traces (to 1e-9), same events, same figures; and the PPTS promises hold."""
    ref = BAGS / f'{name}.reference'
    result = replay(BAGS / name, CONFIG)
    expected = np.load(ref / 'replay.npz')
    got = traces(result)
    assert sorted(got) == sorted(expected.files)
    for key in expected.files:
        np.testing.assert_allclose(got[key], expected[key], rtol=0, atol=1e-9, err_msg=key)
    summary = json.loads((ref / 'replay_summary.json').read_text())
    for key in ('commands_sent', 'control_periods', 'constraint_violations', 'trigger_counts'):
        assert result.summary[key] == summary[key], key
    assert result.summary['constraint_violations'] == 0
    assert result.summary['z1_max_after_T'] <= result.summary['eps_bound']
    assert result.summary['commands_sent'] < 0.7 * result.summary['control_periods']
