"""``paper_results --quick``: Table I JSON schema, values, and the side-by-side markdown."""
import json
import math

from ppts_teleop.tools import paper_results

import pytest

KEYS = ('e1_T', 'e1_T1', 'e2_T', 'e2_T1', 'z1_T', 'z1_max_after_T', 'eps_bound',
        'constraint_violations', 'events', 'steps', 'max_abs_u', 'diverged_at')


@pytest.fixture(scope='module')
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp('paper_results')
    status = paper_results.main(['--out', str(out), '--quick', '--no-plots', '--ros-args',
                                 '-r', '__node:=paper_results_test'])
    return status, out


def test_exit_status_and_files(quick_run):
    status, out = quick_run
    assert status == 0
    for name in ('table1.json', 'table1.md', 'summary.md'):
        assert (out / name).stat().st_size > 100
    assert not list(out.glob('*.png'))  # --no-plots


def test_table1_schema(quick_run):
    _, out = quick_run
    table = json.loads((out / 'table1.json').read_text())
    for mode in ('paper', 'practical'):
        assert sorted(table[mode]) == ['0.6', '1.0', '1.5']
        for key, m in table[mode].items():
            assert set(KEYS) <= set(m), (mode, key, set(KEYS) - set(m))
            assert len(m['events']) == 2 and all(isinstance(c, int) for c in m['events'])
            assert isinstance(m['steps'], int) and m['steps'] > 0
            assert sum(m['events']) <= 2 * m['steps']
    assert table['published']['0.6']['e1_T'] == 0.025


def test_practical_values(quick_run):
    _, out = quick_run
    table = json.loads((out / 'table1.json').read_text())
    for key, m in table['practical'].items():
        T = float(key)
        assert m['constraint_violations'] == 0 and m['diverged_at'] is None
        for q in ('e1_T', 'e1_T1', 'e2_T', 'e2_T1', 'z1_T', 'z1_max_after_T', 'max_abs_u'):
            assert isinstance(m[q], float) and math.isfinite(m[q]), (key, q)
        # Theorem 1 bounds z1, not e1: |z1(T)| <= eps, and e1 = z1 - delta_kc puts
        # ||e1(T)|| within ||z1(T)|| of ||delta_kc(T)|| = sqrt(2) delta_kc(T)
        assert m['z1_T'] <= m['eps_bound']
        assert abs(m['e1_T'] - m['delta_kc_norm_T']) <= m['z1_T'] + 1e-12
        assert m['steps'] == round((T + m['after_T_s']) / 1e-3) + 1
    # T = 0.6 s: the published 0.025 is below sqrt(2) delta_kc(0.6) = 0.038, reached here
    assert table['practical']['0.6']['delta_kc_norm_T'] == pytest.approx(0.0382, abs=5e-4)
    assert table['practical']['0.6']['e1_T'] > 0.025


def test_paper_mode_diverges_at_every_T(quick_run):
    _, out = quick_run
    table = json.loads((out / 'table1.json').read_text())
    for key, m in table['paper'].items():
        assert m['diverged_at'] is not None and m['diverged_at'] <= 0.01
        assert m['e1_T'] is None and m['e2_T1'] is None
        assert m['max_abs_u'] > 1e9
        assert m['eps_bound'] == pytest.approx(math.sqrt(2 * 1e-4 / 0.25))


def test_markdown_has_the_three_columns(quick_run):
    _, out = quick_run
    md = (out / 'table1.md').read_text().splitlines()
    assert md[0].split('|')[3:6] == [' paper (published) ', ' `paper` mode ',
                                     ' `practical` mode ']
    rows = [r for r in md[2:] if r.startswith('|')]
    assert len(rows) == 12
    assert all(len(r.strip('|').split('|')) == 5 for r in rows)
    assert '| 0.6 | ‖e1‖(T) | 0.025 | — |' in md[2]
    summary = (out / 'summary.md').read_text()
    assert 'diverged at 0.003 s' in summary and 'out of reach' in summary


def test_ros_args_are_stripped():
    args = paper_results.parse_args(['--out', 'x', '--quick', '--ros-args', '--log-level',
                                     'info'])
    assert args.out == 'x' and args.quick
