"""The diagnostics helper: status merging and the frequency check over a window of updates."""
from diagnostic_msgs.msg import DiagnosticStatus

from ppts_teleop.nodes.diagnostics import ERROR, FrequencyStatus, OK, Status, WARN

import pytest


def _run(freq, now):
    stat = Status('n: rate', 'n/rates')
    freq(stat, now)
    return stat


def test_frequency_status_judges_the_rate_over_its_window():
    """100 events/s in [50, 150] is OK; too few or too many warn; none is an error."""
    count = [0]
    freq = FrequencyStatus('rate', 50.0, 150.0, count=lambda: count[0], window=5)
    assert _run(freq, 0.0).message == 'collecting'
    for t in range(1, 6):
        count[0] += 100
        stat = _run(freq, float(t))
    assert stat.level == OK[0] and dict(stat.values)['actual frequency (Hz)'] == '100.0'
    assert dict(stat.values)['events in window'] == '500'
    count[0] += 1000                       # 1000 in the last second: 1500 / 5 s = 300 Hz
    assert _run(freq, 6.0).message == 'frequency too high'
    for t in range(7, 13):
        stat = _run(freq, float(t))        # silent: the window empties
    assert stat.level == ERROR[0] and stat.message == 'no events recorded'
    count[0] += 100                        # 100 in 5 s = 20 Hz
    assert _run(freq, 13.0).message == 'frequency too low'


def test_frequency_status_of_a_stream_that_starts_late():
    """Silent updates before the first event do not stretch the window: 200 Hz reads 200 Hz."""
    count = [0]
    freq = FrequencyStatus('rate', 150.0, 250.0, count=lambda: count[0], window=5)
    _run(freq, 0.0)
    for t in (1.0, 2.0):
        assert _run(freq, t).message == 'no events recorded'
    for t in (3.0, 4.0):
        count[0] += 200
        stat = _run(freq, t)
        assert stat.level == OK[0], stat.message
    assert dict(stat.values)['actual frequency (Hz)'] == '200.0'
    assert dict(stat.values)['events in window'] == '400'


def test_frequency_status_counts_ticks_and_allows_a_zero_minimum():
    """Without a counter, tick() counts; min 0 means silence is fine (event-driven inputs)."""
    freq = FrequencyStatus('commands', 0.0, 10.0)
    _run(freq, 0.0)
    assert _run(freq, 1.0).level == OK[0]
    for _ in range(5):
        freq.tick()
    stat = _run(freq, 2.0)
    assert stat.level == OK[0] and dict(stat.values)['events since startup'] == '5'


def test_status_merge_keeps_the_worse_level():
    """merge_summary keeps the worst level and joins messages of that level."""
    stat = Status('n: task', 'n')
    stat.summary(OK, 'fine')
    stat.merge_summary(WARN, 'slow')
    stat.merge_summary(WARN, 'late')
    stat.merge_summary(OK, 'ignored')
    assert stat.level == WARN[0] and stat.message == 'slow; late'
    stat.add('k', 1.5)
    msg = stat.message_of()
    assert msg.level == DiagnosticStatus.WARN and msg.values[0].value == '1.5'
    assert msg.name == 'n: task' and msg.hardware_id == 'n'


@pytest.mark.parametrize('level', [OK, WARN, ERROR])
def test_levels_are_the_message_constants(level):
    stat = Status('a', 'b')
    stat.summary(level, 'x')
    assert stat.message_of().level == level
