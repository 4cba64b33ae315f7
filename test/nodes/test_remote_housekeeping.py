"""The remote's once-a-second work: the summary, then /diagnostics, each at the end of a period."""
from ppts_teleop.nodes.remote import DIAGNOSTICS_PHASE, SUMMARY_PERIOD
import pytest


def _periods(remote, k_from, k_to, seen):
    """Run the end of the control periods k_from..k_to (ms of the node clock)."""
    for k in range(k_from, k_to + 1):
        seen['now'] = k / 1000
        remote._after_period(k / 1000)


@pytest.mark.ros
def test_summary_and_diagnostics_alternate_half_a_period_apart_and_never_catch_up(remote):
    assert (SUMMARY_PERIOD, DIAGNOSTICS_PHASE) == (1.0, 0.5)
    seen, log = {}, []
    publish, update = remote._publish_summary, remote.diagnostics.update
    remote._publish_summary = lambda: (log.append(('summary', seen['now'])), publish())
    remote.diagnostics.update = lambda: (log.append(('diagnostics', seen['now'])), update())
    _periods(remote, 0, 3000, seen)
    assert log == [('summary', 1.0), ('diagnostics', 1.5), ('summary', 2.0),
                   ('diagnostics', 2.5), ('summary', 3.0)]
    # The clock jumps 7 s on: one summary, not seven to catch up; then back 5 s: a new start.
    log.clear()
    _periods(remote, 10000, 10600, seen)
    assert log == [('summary', 10.0), ('diagnostics', 10.5)]
    log.clear()
    _periods(remote, 5000, 6600, seen)
    assert log == [('summary', 6.0), ('diagnostics', 6.5)]


@pytest.mark.ros
def test_diagnostics_report_the_summary_published_last(remote):
    remote._after_period(0.0)
    remote._after_period(1.0)                       # the summary
    published = remote.last_summary
    assert published is not None and published['control_periods'] == 0
    remote.loop.stats.control_periods = 7           # a figure moves on after the summary ...
    controller = next(s for s in remote.diagnostics.statuses() if s.name.endswith('controller'))
    values = dict(controller.values)                # ... the status still shows the summary's
    assert values['control_periods'] == '0' and values['state'] == published['state']
    assert len(values) == len(published)
