"""
Deadline misses of a periodic loop: periods started more than half a period late; stalls.

The model is the one of an rcl timer: periods are due on a grid of step ``period``; a late tick
at ``now`` runs once and the timer then skips to the first grid point after ``now``. That tick
serves the newest grid point at or before ``now``, a miss when it is more than half a period
old; every older grid point it passed is a miss too (that period never started).

>>> monitor = DeadlineMonitor(0.001)
>>> [monitor.tick(t) for t in (0.0, 0.001, 0.0026, 0.003, 0.0052)]
[0, 0, 1, 0, 1]
>>> monitor.misses
2

A stall is a start more than ``stall`` (10 ms) after the one before: the loop did not run for
that long (a long callback, a burst of queued messages served first, a blocked thread;
docs/performance.md). ``stalls`` counts them and ``gap_max`` is the longest gap between two
starts, clock jumps left out; one subtraction a tick.
"""
import math
from typing import Optional

__all__ = ['DeadlineMonitor', 'STALL']

STALL = 0.010  # s between two period starts: a stall of the loop


class DeadlineMonitor:
    """Count late and skipped periods of a loop of period ``period`` (s)."""

    def __init__(self, period: float, stall: float = STALL):
        if not period > 0.0:
            raise ValueError(f'period must be > 0, got {period}')
        self.period = float(period)
        self.stall = float(stall)
        self.due: Optional[float] = None
        self.misses = 0
        self.ticks = 0
        self.stalls = 0          # starts more than ``stall`` after the previous one
        self.gap_max = 0.0       # longest time between two starts (s)
        self._last: Optional[float] = None

    def restart(self, now: float) -> None:
        """Start the grid again at ``now`` (the clock jumped): the gap to it is no stall."""
        self.due = now
        self._last = None

    def tick(self, now: float) -> int:
        """Record a period started at ``now`` (s); return the misses it adds."""
        self.ticks += 1
        last, self._last = self._last, now
        if self.due is None or now < self.due - self.period:
            self.due = now + self.period     # first tick, or the clock jumped back
            return 0
        if last is not None:
            gap = now - last
            if gap > self.gap_max:
                self.gap_max = gap
            if gap > self.stall:
                self.stalls += 1
        lag = now - self.due
        skipped = max(0, int(math.floor(lag / self.period + 1e-9)))
        added = skipped + (1 if lag - skipped * self.period > 0.5 * self.period else 0)
        self.due += (skipped + 1) * self.period
        self.misses += added
        return added
