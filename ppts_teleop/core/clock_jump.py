"""
Jumps of a node's own clock: ROS time (``use_sim_time``) that goes back or leaps ahead.

ROS time is what /clock says: it goes back when ``bag_player --loop --clock`` starts a new pass
and leaps ahead when simulated time is set forward. :class:`ClockJump` watches the ``now`` (s)
a loop is called with, as rclpy's ``JumpThreshold`` (min_backward, min_forward) would, but in
the core, so that the replay and the unit tests run the same rule: ``now`` older than the
previous one by more than ``back_tolerance`` is a jump back; newer by more than
``forward_threshold`` a jump forward. :meth:`ClockJump.check` returns the jump (s, < 0 back).
A clock at 0 has not started (``use_sim_time`` before the first /clock): the step from it is
its start, not a jump.

What the loops do with it (docs/reliability.md): every time they hold on the old time line is
moved by the jump and their state is kept, so ages, delays and the PPTS time run on across it:
the plant re-bases its time (it neither freezes nor integrates the jump), the remote's PPTS
clock t stays continuous and its watchdog forgets the arrivals of the old time line (stale
data never look fresh), the relay drops what it holds (those messages belong to a time line
that is gone). Each loop counts ``clock_jumps_back`` / ``clock_jumps_forward``.

>>> clock = ClockJump()
>>> [round(clock.check(t), 3) for t in (10.0, 10.001, 2.0, 2.001, 9.0)]
[0.0, 0.0, -8.001, 0.0, 6.999]
>>> clock.back, clock.forward
(1, 1)
"""
from collections import deque
import math
from typing import Any, Deque, Dict, Iterable, Optional, Tuple

from ppts_teleop.core.errors import ConfigError

__all__ = ['ClockJump', 'BACK_TOLERANCE', 'FORWARD_THRESHOLD', 'shifted']

BACK_TOLERANCE = 1e-3
"""s: a clock that goes back by more than this jumped (ROS time never goes back otherwise)."""

FORWARD_THRESHOLD = 1.0
"""s: a step ahead larger than this is a jump, not a late call (max_catch_up covers those)."""


class ClockJump:
    """Detect jumps of the clock whose ``now`` values are fed to :meth:`check` (module doc)."""

    def __init__(self, back_tolerance: float = BACK_TOLERANCE,
                 forward_threshold: float = FORWARD_THRESHOLD):
        """Thresholds in s: both finite and > 0."""
        for name, value in (('back_tolerance', back_tolerance),
                            ('forward_threshold', forward_threshold)):
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f'{name} must be finite and > 0 s, got {value}')
        self.back_tolerance = float(back_tolerance)
        self.forward_threshold = float(forward_threshold)
        self.last: Optional[float] = None   # the newest now (s) seen
        self.back = 0
        self.forward = 0

    def check(self, now: float) -> float:
        """Record ``now`` (s); return the jump from the previous now (s), 0.0 when none."""
        last, self.last = self.last, now
        if last is None or last == 0.0:   # ROS time 0: no /clock yet; its end is no jump
            return 0.0
        step = now - last
        if step < -self.back_tolerance:
            self.back += 1
            return step
        if step > self.forward_threshold:
            self.forward += 1
            return step
        if step < 0.0:
            self.last = last       # within the tolerance: keep the newest
        return 0.0

    def counts(self) -> Dict[str, int]:
        """Return the counts as diagnostics keys."""
        return {'clock_jumps_back': self.back, 'clock_jumps_forward': self.forward}


def shifted(items: Iterable[Tuple[Any, ...]], jump: float,
            maxlen: Optional[int] = None) -> Deque[Tuple[Any, ...]]:
    """Return the (time s, ...) tuples of ``items`` with their time moved by ``jump`` (s)."""
    return deque(((t + jump, *rest) for t, *rest in items), maxlen=maxlen)
