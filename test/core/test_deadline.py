"""DeadlineMonitor: periods started more than half a period late, skipped periods counted."""
from ppts_teleop.core.deadline import DeadlineMonitor

import pytest


def test_on_time_ticks_are_no_miss():
    """Ticks on the grid, jittered by less than half a period, add nothing."""
    monitor = DeadlineMonitor(0.001)
    for k in range(1000):
        monitor.tick(k * 0.001 + (0.0004 if k % 3 == 0 else -0.0003 if k % 3 == 1 else 0.0))
    assert monitor.misses == 0
    assert monitor.ticks == 1000


@pytest.mark.parametrize('lag, misses', [(0.0004, 0), (0.0006, 1), (0.0010, 1), (0.0014, 1),
                                         (0.0016, 2), (0.0100, 10)])
def test_a_late_tick_counts_itself_and_the_periods_it_skipped(lag, misses):
    """A tick ``lag`` after its due time: floor(lag/dt) skipped periods, + 1 if the rest > dt/2."""
    monitor = DeadlineMonitor(0.001)
    monitor.tick(0.0)
    assert monitor.tick(0.001 + lag) == misses
    # The grid continues after the late tick: the next on-time grid point is no miss.
    assert monitor.tick(monitor.due) == 0
    assert monitor.misses == misses


def test_clock_jump_back_restarts_the_grid():
    """A clock jumping back (bag loop) restarts the grid instead of counting."""
    monitor = DeadlineMonitor(0.01)
    for k in range(10):
        monitor.tick(100.0 + 0.01 * k)
    assert monitor.tick(5.0) == 0
    assert monitor.tick(5.01) == 0
    assert monitor.misses == 0


def test_period_must_be_positive():
    """A zero period is refused."""
    with pytest.raises(ValueError):
        DeadlineMonitor(0.0)


def test_a_gap_longer_than_the_stall_threshold_is_a_stall():
    """Starts more than 10 ms apart are stalls; the longest gap is kept; on-time ticks are none."""
    monitor = DeadlineMonitor(0.001)
    t = 0.0
    for gap in [0.001] * 50 + [0.035] + [0.001] * 5 + [0.012, 0.009, 0.001]:
        t += gap
        monitor.tick(t)
    assert monitor.stalls == 2
    assert monitor.gap_max == pytest.approx(0.035)


def test_a_clock_jump_is_no_stall():
    """A restart (the clock jumped forward or back) and a jump back leave the stall count alone."""
    monitor = DeadlineMonitor(0.001)
    for k in range(10):
        monitor.tick(1.0 + 0.001 * k)
    monitor.restart(6.0)
    monitor.tick(6.0)
    monitor.tick(6.001)
    monitor.tick(2.0)             # back, unannounced: the grid restarts
    monitor.tick(2.001)
    assert monitor.stalls == 0
    assert monitor.gap_max == pytest.approx(0.001)
