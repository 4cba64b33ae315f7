"""
The last values of a float series, kept so that reading their percentiles costs little.

The remote reports p50 and p99 of six series (latency, control period, feedback age, timer
period, inter-event times) once a second, on its control thread. Kept in a
``deque(maxlen=20000)`` each read converted 20,000 Python floats to an array (0.35-0.7 ms a
series, 2-3 ms a summary: two or three control periods blocked every second). :class:`Recent`
keeps what a deque keeps, the last ``size`` values, in a NumPy ring that is filled in batches,
so a read converts only the values that came since the last batch.

Its quantiles are NumPy's (``np.percentile``'s default 'linear' method, ``np.median``) to the
bit, read from a sorted copy of the kept values instead of a partition of them. The copy is made
at the first read, then kept up to date by each batch: the values a batch pushes out are deleted
from it and the new ones inserted (``np.searchsorted``, ``np.delete``, ``np.insert``). Over
20,000 values (tight loop): p50 and p99 by ``np.percentile`` (a partition of a copy) 0.42 ms a
read; here 0.12 ms a read (it moves the up to 255 values not in a batch yet), and 0.15 ms in the
append that fills a batch of 256. The remote's once-a-second summary reads five such series
(docs/performance.md, phase 10).
"""
import math
from typing import Any, Iterator, List, Optional, Tuple

import numpy as np

__all__ = ['BATCH', 'Recent']

BATCH = 256
"""Values appended before they move to the ring (the most a read converts)."""


class Recent:
    """The last ``size`` values appended (what ``deque(maxlen=size)`` keeps), as floats."""

    __slots__ = ('size', '_ring', '_total', '_new', '_sorted')

    def __init__(self, size: int):
        self.size = int(size)
        if self.size < 1:
            raise ValueError(f'size {size}: must be at least 1')
        self._ring = np.empty(self.size)
        self._total = 0          # values moved to the ring, ever
        self._new: List[float] = []
        self._sorted: Optional[np.ndarray] = None   # the kept values sorted, once read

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
        if self._sorted is not None:
            self._sort_in(values)
        self._total += skipped
        start = self._total % size
        first = min(values.size, size - start)
        self._ring[start:start + first] = values[:first]
        self._ring[:values.size - first] = values[first:]
        self._total += values.size
        new.clear()

    def _sort_in(self, values: np.ndarray) -> None:
        """Update the sorted copy: the oldest values ``values`` push out go, they come in."""
        size, total = self.size, self._total
        kept = min(total, size)
        n_old = max(0, kept + values.size - size)
        new = np.sort(values)
        if n_old >= kept:
            self._sorted = new
            return
        sorted_ = self._sorted
        assert sorted_ is not None     # called only once the copy exists
        if n_old:
            oldest = total % size if total >= size else 0
            old = np.sort(self._ring[(oldest + np.arange(n_old)) % size])
            # one position per value, repeated values at consecutive positions
            at = np.searchsorted(sorted_, old) + (np.arange(n_old) - np.searchsorted(old, old))
            sorted_ = np.delete(sorted_, at)
        self._sorted = np.insert(sorted_, np.searchsorted(sorted_, new), new)

    def _sorted_values(self) -> np.ndarray:
        self._settle()
        if self._sorted is None:
            self._sorted = np.sort(self.unordered())
        return self._sorted

    def quantile(self, q: float) -> float:
        """``np.percentile(values, 100 q)`` of the kept values (NaN if none or any is NaN)."""
        return _linear_quantile(self._sorted_values(), q)

    def median(self) -> float:
        """``np.median`` of the kept values (NaN if none or any is NaN)."""
        s = self._sorted_values()
        n = s.size
        if not n or math.isnan(s[-1]):
            return math.nan
        half = n // 2
        if n % 2:
            return float(s[half])
        return float((s[half - 1] + s[half]) / 2.0)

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
        s = self._sorted_values()
        return _linear_quantile(s, 0.5), _linear_quantile(s, 0.99)

    def __iter__(self) -> Iterator[float]:
        return iter(self.values().tolist())

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        values = self.values()
        return values if dtype is None else values.astype(dtype)


def _linear_quantile(s: np.ndarray, q: float) -> float:
    """Quantile ``q`` (0..1) of the sorted ``s``, in the arithmetic of NumPy's 'linear' method."""
    n = s.size
    if not n or math.isnan(s[-1]):     # NumPy: NaN if any value is NaN (sorted last)
        return math.nan
    v = (n - 1) * q                    # the virtual index
    lo = -1 if v >= n - 1 else math.floor(v)
    hi = -1 if lo == -1 else lo + 1
    gamma = v - lo
    a, b = float(s[lo]), float(s[hi])
    diff = b - a
    return b - diff * (1 - gamma) if gamma >= 0.5 else a + diff * gamma
