"""
Counters and figures of merit of a remote run: constraint and barrier checks, maxima after T.

:class:`RunStats` is filled by :class:`~ppts_teleop.core.remote_loop.RemoteLoop` (the node and
the replay); the constraint lower < e1 < upper and the barrier |z1| < kc are those of eqs. (5)
and (12) as checked per period.
"""
import math
from operator import mul
from typing import Sequence, Union

import numpy as np

from ppts_teleop.core.recent import Recent

__all__ = ['OTHER_CLOCK', 'RunStats']

# s: a device -> effort latency this large is two clocks' offset (bag time against the wall
# clock: decades), not a delay: such figures are not measurable on one clock.
OTHER_CLOCK = 3600.0


Floats = Union[Sequence[float], np.ndarray]
"""Joint values: a list of floats (the fast path) or an array."""


def _floats(x, n=None):
    """Return the values of ``x`` as a list of floats (a scalar repeated ``n`` times)."""
    if isinstance(x, list):
        return x
    values = x.tolist() if isinstance(x, np.ndarray) else np.asarray(x, dtype=float).tolist()
    if not isinstance(values, list):
        return [values] * (1 if n is None else n)
    return values


def _norm(values):
    """Euclidean norm of a list of floats (NaN when one is NaN)."""
    return math.sqrt(sum(map(mul, values, values)))


class RunStats:
    """Counters and the figures of merit of a run."""

    def __init__(self, T: float, window: int = 20000):
        self.T = T
        self.control_periods = 0
        self.commands_sent = 0
        self.zero_commands = 0
        self.constraint_violations = 0
        self.barrier_violations = 0
        self.nan_drops = 0
        self.ik_clamps = 0
        self.out_of_order = 0
        self.duplicates = 0              # same stamp as the newest: a repeat (slow device)
        self.future_stamps = 0           # stamped ahead of the link's delay (a clock error)
        self.latency_other_clock = 0     # commands whose stamps are on another clock
        self.feedback_rejected = 0
        self.skipped_periods = 0
        self.z1_max_after_T = 0.0
        self.e1_max_after_T = 0.0
        self.e2_max_after_T = 0.0
        self.samples_after_T = 0
        self.latency = Recent(window)
        self.periods = Recent(window)
        self.feedback_age = Recent(window)

    def record(self, t: float, e1: Floats, e2: Floats, z1: Floats, kc: float,
               lower: Floats, upper: Floats) -> None:
        """Check lower < e1 < upper (rad) and |z1| < kc; update the maxima after T (t in s)."""
        e1 = _floats(e1)
        n = len(e1)
        for e, lo, up in zip(e1, _floats(lower, n), _floats(upper, n)):
            if e <= lo or e >= up:
                self.constraint_violations += 1
                break
        nz1 = _norm(_floats(z1))
        if nz1 >= kc:
            self.barrier_violations += 1
        if t >= self.T:
            self.samples_after_T += 1
            if nz1 > self.z1_max_after_T:   # max(kept, new): the kept one on a tie
                self.z1_max_after_T = nz1
            ne1, ne2 = _norm(e1), _norm(_floats(e2))
            if ne1 > self.e1_max_after_T:
                self.e1_max_after_T = ne1
            if ne2 > self.e2_max_after_T:
                self.e2_max_after_T = ne2
