"""
A node-clock timer whose callback runs once per expiry, also on simulated time.

rclpy 7.1.6's ``EventsExecutor`` can dispatch one expiry of a ROS-time timer twice. A /clock
message handled while a dispatch is queued makes the clock's jump callback re-scan the timers;
the timer is still due, so a second dispatch is queued, and a dispatch runs the callback without
asking whether the timer is due (``rcl_timer_call``). The second run reads the same clock, so it
repeats the previous sample's stamp, and it moves the timer on by one more period, so the next
instant's tick is lost (seen as stamps 100.010, 100.010, 100.020 from a 5 ms device). On the wall
clock no jump callback runs. docs/reliability.md has the reproduction.

The test for a due expiry: ``rcl_timer_call`` sets the next call to the expiry plus a period, so
after a due expiry the time to the next call is at most one period; after an undue one it is
more. An undue run is skipped and counted, and the timer is reset (next call = now + period),
which brings back the lost tick when the clock is on the timer's grid.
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
            self.timer.reset()
            return
        self._callback()
