"""
Throttled log lines for the nodes' hot paths, decided at the cost of one clock reading.

rclpy's ``throttle_duration_sec`` filter finds its call site on every call, suppressed or not
(``inspect.getframeinfo`` and ``os.path.realpath`` for each frame up the stack): 0.8-1.1 ms of
CPU a call measured here, where the remote's core drops a repeated pose in 0.08 ms. A burst of
dropped poses (a master whose hands fell silent repeats its last stamp; a relay that stalled
releases them together) then held the remote's control thread for about 1 ms a pose: control
periods 10-25 ms apart (docs/performance.md, "Stalls of the remote"). A :class:`LogThrottle`
per call site is asked first; the logger is called (without its own throttle) only when a line
is due.
"""
import time
from typing import Callable

__all__ = ['LogThrottle']


class LogThrottle:
    """At most one line per ``period`` s, on a steady clock (rclpy's default for throttling)."""

    def __init__(self, period: float, clock: Callable[[], float] = time.monotonic):
        if not period > 0.0:
            raise ValueError(f'period must be > 0, got {period}')
        self.period = float(period)
        self.suppressed = 0          # lines not logged since the last one that was
        self._clock = clock
        self._next = None

    def due(self) -> bool:
        """Return True when a line may be logged now; it then holds the next for a period."""
        now = self._clock()
        if self._next is not None and now < self._next:
            self.suppressed += 1
            return False
        self._next = now + self.period
        self.suppressed = 0
        return True
