"""
A node-clock timer whose callback runs once per expiry, on simulated time and on the wall clock.

rclpy 7.1.6's ``EventsExecutor`` can dispatch one expiry of a timer twice: its timers manager
queues a dispatch each time a re-scan finds the timer due, and a second re-scan can run before
the first dispatch has called the timer. On simulated time, a /clock message handled while a
dispatch is queued causes that re-scan (the clock's jump callback). It happens on the wall clock
too, more rarely: 5 of 12 twenty-second demos had one. Reading the manager's code, the likely
cause there is its own wake-up racing with the re-scan that follows another dispatch. A dispatch
runs the callback without asking whether the timer is due (``rcl_timer_call``). The second run
therefore reads the clock the first one read (a repeated stamp), and it moves the timer on by one
more period (a lost tick). docs/reliability.md has the reproduction.

The test for a due expiry: ``rcl_timer_call`` sets the next call to the expiry plus a period, so
after a due expiry the time to the next call is at most one period; after an undue one it is
more. An undue run is skipped and counted, and the next call is put back on the first point of
the timer's grid after now. The grid is read from the time left, which the call moved by whole
periods. rcl has no setter for the next call, so ``reset()`` (next call = now + period) runs
with the period shortened to that point for the reset, then set back. On simulated time, which
stands between steps, that point is exact. On the wall clock it is late by the microseconds
between reading the clock and resetting. A plain ``reset()`` would put the grid where now is:
that moved the remote's 1 kHz grid by a callback's length (the wall clock moved on while the
due run ran), and 19-45 % of its periods were then counted late.
"""

__all__ = ['ClockTimer']


class ClockTimer:
    """``node.create_timer(period, callback)`` that skips dispatches of an expiry not due."""

    def __init__(self, node, period, callback):
        self._callback = callback
        self.undue = 0                       # dispatches skipped: the timer was not due
        self.timer = node.create_timer(period, self._on_timer)
        self._period_ns = self.timer.timer_period_ns

    def _on_timer(self):
        left = self.timer.time_until_next_call()
        if left is not None and left > self._period_ns:
            self.undue += 1
            self._back_on_grid(left % self._period_ns or self._period_ns)
            return
        self._callback()

    def _back_on_grid(self, to_next_ns):
        """Set the next call ``to_next_ns`` from now (the grid's next point), period unchanged."""
        timer = self.timer
        timer.timer_period_ns = to_next_ns
        timer.reset()
        timer.timer_period_ns = self._period_ns
