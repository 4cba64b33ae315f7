"""
The last values of a float series, kept so that reading their percentiles costs little.

The remote reports p50 and p99 of six series (latency, control period, feedback age, timer
period, inter-event times) once a second, on its control thread. Kept in a
``deque(maxlen=20000)`` each read converted 20,000 Python floats to an array (0.35-0.7 ms a
series, 2-3 ms a summary: two or three control periods blocked every second). :class:`Recent`
keeps what a deque keeps, the last ``size`` values, in a NumPy ring that is filled in batches,
so a read converts only the values that came since the last batch.
"""
import math
from typing import Any, Iterator, List, Tuple

import numpy as np

__all__ = ['BATCH', 'Recent']

BATCH = 1024
"""Values appended before they move to the ring (the most a read converts)."""


class Recent:
    """The last ``size`` values appended (what ``deque(maxlen=size)`` keeps), as floats."""

    __slots__ = ('size', '_ring', '_total', '_new')

    def __init__(self, size: int):
        self.size = int(size)
        if self.size < 1:
            raise ValueError(f'size {size}: must be at least 1')
        self._ring = np.empty(self.size)
        self._total = 0          # values moved to the ring, ever
        self._new: List[float] = []

    def append(self, x: float) -> None:
        """Keep ``x``; the oldest value goes once ``size`` are kept."""
        new = self._new
        new.append(x)
        if len(new) >= BATCH:
            self._settle()

    def _settle(self) -> None:
        """Move the new values into the ring (the ones beyond ``size`` are dropped)."""
        new = self._new
        if not new:
            return
        size = self.size
        skipped = max(0, len(new) - size)
        values = np.array(new[skipped:], dtype=float)
        self._total += skipped
        start = self._total % size
        first = min(values.size, size - start)
        self._ring[start:start + first] = values[:first]
        self._ring[:values.size - first] = values[first:]
        self._total += values.size
        new.clear()

    def __len__(self) -> int:
        return min(self._total + len(self._new), self.size)

    def unordered(self) -> np.ndarray:
        """Return the kept values in no particular order (a view: read it before an append)."""
        self._settle()
        return self._ring[:min(self._total, self.size)]

    def values(self) -> np.ndarray:
        """Return the kept values, oldest first (a copy)."""
        self._settle()
        if self._total <= self.size:
            return self._ring[:self._total].copy()
        start = self._total % self.size
        return np.concatenate((self._ring[start:], self._ring[:start]))

    def p50_p99(self) -> Tuple[float, float]:
        """Return the median and 99th percentile of the kept values (NaN if none)."""
        if not len(self):
            return math.nan, math.nan
        p50, p99 = np.percentile(self.unordered(), (50, 99)).tolist()
        return p50, p99

    def __iter__(self) -> Iterator[float]:
        return iter(self.values().tolist())

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        values = self.values()
        return values if dtype is None else values.astype(dtype)
