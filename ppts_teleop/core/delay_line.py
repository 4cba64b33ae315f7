"""
A bounded FIFO delay line: the paper's 0.5 s added latency on the teleoperation link.

Items pushed at ``t_arrival`` are released by :meth:`DelayLine.pop_due` once
``t_release = t_arrival + delay (+ jitter)`` has passed, in arrival order. Times in seconds on the
caller's clock (a ROS node clock, so simulated time works).

- Bounded memory: at most ``max_items`` are held; a push into a full line drops the oldest item
  (counted as ``overflow``).
- Jitter (optional, seeded): each item's delay is ``delay + U(-jitter, +jitter)``, never below 0;
  release times are then made monotone (``t_release_k >= t_release_{k-1}``) so order is kept.
  The mean delay stays ``delay`` unless the clamps bite.
- Loss (optional, seeded): each pushed item is discarded with probability ``loss`` (counted).
- Statistics of the achieved delay (release time, the ``now`` of :meth:`pop_due`, minus the
  arrival time) over the last ``stats_window`` releases: p50, p99, mean, max.

For example:
    >>> line = DelayLine(DelayConfig(delay=0.5))
    >>> line.push(1.0, 'a'), line.push(1.1, 'b')
    (True, True)
    >>> line.pop_due(1.55), line.pop_due(1.6)
    (['a'], ['b'])

"""
from collections import deque
from dataclasses import dataclass
import math
from typing import Any, Deque, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.errors import ConfigError

__all__ = ['DelayConfig', 'DelayLine']


@dataclass(frozen=True)
class DelayConfig:
    """
    Delay line settings.

    :param delay: nominal delay (s), >= 0.
    :param max_items: capacity (items), >= 1.
    :param jitter: half-width of the uniform delay jitter (s), >= 0.
    :param loss: probability that an item is lost, in [0, 1).
    :param seed: seeds jitter and loss.
    :param stats_window: number of recent releases the delay statistics cover.

    """

    delay: float = 0.5
    max_items: int = 10000
    jitter: float = 0.0
    loss: float = 0.0
    seed: int = 0
    stats_window: int = 2000

    def __post_init__(self) -> None:
        checks = [
            (math.isfinite(self.delay) and self.delay >= 0.0,
             f'delay must be finite and >= 0 s, got {self.delay}'),
            (int(self.max_items) == self.max_items and self.max_items >= 1,
             f'max_items must be an integer >= 1, got {self.max_items}'),
            (math.isfinite(self.jitter) and self.jitter >= 0.0,
             f'jitter must be finite and >= 0 s, got {self.jitter}'),
            (math.isfinite(self.loss) and 0.0 <= self.loss < 1.0,
             f'loss must be in [0, 1), got {self.loss}'),
            (int(self.stats_window) == self.stats_window and self.stats_window >= 1,
             f'stats_window must be an integer >= 1, got {self.stats_window}'),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(message)


class DelayLine:
    """FIFO of (t_release, t_arrival, item), released in order once due."""

    def __init__(self, config: DelayConfig):
        self.config = config
        self._rng = np.random.default_rng([int(config.seed), 0xde1a])
        self._queue: Deque[Tuple[float, float, Any]] = deque()
        self._last_release = -math.inf
        self._achieved: Deque[float] = deque(maxlen=int(config.stats_window))
        self.pushed = 0
        self.released = 0
        self.lost = 0
        self.overflow = 0

    def __len__(self) -> int:
        return len(self._queue)

    def push(self, t_arrival: float, item: Any) -> bool:
        """Enqueue ``item`` that arrived at ``t_arrival`` (s); False if it was lost."""
        self.pushed += 1
        c = self.config
        if c.loss > 0.0 and self._rng.random() < c.loss:
            self.lost += 1
            return False
        delay = c.delay
        if c.jitter > 0.0:
            delay = max(0.0, delay + self._rng.uniform(-c.jitter, c.jitter))
        t_release = max(t_arrival + delay, self._last_release)      # monotone: order kept
        self._last_release = t_release
        if len(self._queue) >= c.max_items:
            self._queue.popleft()
            self.overflow += 1
        self._queue.append((t_release, t_arrival, item))
        return True

    def next_due(self) -> Optional[float]:
        """Release time (s) of the oldest item, or None when empty."""
        return self._queue[0][0] if self._queue else None

    def pop_due(self, now: float) -> List[Any]:
        """Remove and return, in order, the items whose release time is <= ``now`` (s)."""
        out: List[Any] = []
        queue = self._queue
        while queue and queue[0][0] <= now:
            _, t_arrival, item = queue.popleft()
            self._achieved.append(now - t_arrival)
            out.append(item)
        self.released += len(out)
        return out

    def clear(self) -> None:
        """Drop everything held (e.g. after the clock jumped back); counters are kept."""
        self._queue.clear()
        self._last_release = -math.inf

    def achieved(self) -> npt.NDArray[np.float64]:
        """Recent achieved delays (s) as an array, oldest first."""
        return np.array(self._achieved, dtype=float)

    def stats(self) -> Dict[str, float]:
        """Counters and p50/p99/mean/max of the recent achieved delays (s; NaN before any)."""
        d = self.achieved()
        if d.size:
            p50, p99 = np.percentile(d, [50, 99])
            mean, worst = float(d.mean()), float(d.max())
        else:
            p50 = p99 = mean = worst = math.nan
        return {'pushed': self.pushed, 'released': self.released, 'lost': self.lost,
                'overflow': self.overflow, 'queued': len(self._queue),
                'delay_p50_s': float(p50), 'delay_p99_s': float(p99),
                'delay_mean_s': mean, 'delay_max_s': worst}
