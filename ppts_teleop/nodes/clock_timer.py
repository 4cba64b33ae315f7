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

Paced (wall clock): the process's spin loop (runtime.py) can take the timer over, ``pace()``.
The rcl timer is then destroyed, and the loop calls ``run_if_due()`` between the executor's
callbacks, sleeping in ``spin_once`` until the next grid point. The grid goes on where the timer
had it. That spares the executor's timer path, a timers-manager thread waking the executor's
thread. An empty 1 kHz period on SCHED_FIFO missed 0-1 of 8000 deadlines paced, against 0.7-1.4 %
as a timer, and took 0.14-0.15 cores against 0.18-0.20; remote and scara_sim alone missed 0 and
0 of 13,000 periods paced, 72 and 7 as timers (docs/performance.md, phase 10).
Only the wall clock is paced: a simulated clock stands between /clock messages, so there the
rcl timer (woken by the clock's jumps) stays. A paced timer reads the wall clock as
``time.time_ns()`` (CLOCK_REALTIME, the source of rcl's system and inactive ROS time: 0.09 µs
against 4.4 µs for ``Clock.now()``, which builds a ``Time``); the spin loop asks once per slice
whether the node clock has since turned to simulated time (``check_clock``), and from then on
it reads the node clock.
"""
import time
import weakref

from rclpy.clock import ClockType

__all__ = ['ClockTimer', 'clock_timers']

_BY_NODE = weakref.WeakKeyDictionary()   # node -> its ClockTimers, for the spin loop


def clock_timers(node):
    """Return the ClockTimers made on ``node`` (runtime.py paces them)."""
    return list(_BY_NODE.get(node, ()))


class ClockTimer:
    """``node.create_timer(period, callback)`` that skips dispatches of an expiry not due."""

    def __init__(self, node, period, callback):
        self._callback = callback
        self._node = node
        self.undue = 0                       # dispatches skipped: the timer was not due
        self.timer = node.create_timer(period, self._on_timer)
        self._period_ns = self.timer.timer_period_ns
        self._clock = None                   # paced: the node clock, its reader (ns) and
        self._now_ns = None
        self._next_ns = 0                    # ... the grid point of the next call (ns)
        self.regrids = 0                     # paced: the clock went back, the grid restarted
        _BY_NODE.setdefault(node, []).append(self)

    def counts(self):
        """Return the diagnostics keys: undue dispatches skipped, grid restarts (paced)."""
        return {'timer_undue': self.undue, 'timer_regrids': self.regrids}

    def can_pace(self):
        """Tell whether the node clock is the wall clock (not simulated), timer not paced."""
        node = self._node
        if self.timer is None or getattr(node.get_clock(), 'ros_time_is_active', False):
            return False
        return not (node.has_parameter('use_sim_time') and
                    node.get_parameter('use_sim_time').value)

    def pace(self):
        """Destroy the rcl timer; from now on ``run_if_due`` makes the calls, on its grid."""
        clock = self._node.get_clock()
        left = self.timer.time_until_next_call()
        self._next_ns = clock.now().nanoseconds + (self._period_ns if left is None else left)
        self._node.destroy_timer(self.timer)
        self.timer = None
        self._clock = clock
        self.check_clock()

    def check_clock(self):
        """Paced: read the wall clock directly while the node clock is the wall clock."""
        clock = self._clock
        wall = clock.clock_type in (ClockType.ROS_TIME, ClockType.SYSTEM_TIME) and \
            not getattr(clock, 'ros_time_is_active', False)
        self._now_ns = time.time_ns if wall else self._clock_now_ns

    def _clock_now_ns(self):
        return self._clock.now().nanoseconds

    def run_if_due(self):
        """
        Paced: call back if the grid point is due; return ns to the next point (0: it ran).

        A late call serves the newest point passed and skips the older ones, as an rcl timer
        does. A next point more than a period away means the clock went back: the grid starts
        again one period from now.
        """
        now = self._now_ns()
        left = self._next_ns - now
        if left > 0:
            if left > self._period_ns:
                self.regrids += 1
                self._next_ns = now + self._period_ns
                return self._period_ns
            return left
        self._next_ns += (-left // self._period_ns + 1) * self._period_ns
        self._callback()
        return 0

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
