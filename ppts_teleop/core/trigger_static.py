"""
Relative-threshold event trigger of eqs. (9)-(10) with zero-order hold.

Per channel j the held command u_j is replaced by tau_j(t) when
|tau_j(t) - u_j(t)| >= beta_j |u_j(t)| + gamma_j (eq. 10); between events u_j is held (eq. 9), so
|tau_j - u_j| < beta_j |u_j| + gamma_j at every evaluated instant (eq. 11).
"""

import math
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.recent import Recent

__all__ = ['EVENT_HISTORY', 'EventTrigger']

EVENT_HISTORY = 20000
"""Event times kept per channel (the last 20 s at 1 kHz) for the median inter-event time, so
that a live run's memory and the cost of :meth:`EventTrigger.stats` stay bounded; the counts
and the minimum inter-event time cover every event."""


class EventTrigger:
    """
    Event trigger on the control channels; beta (dimensionless) and gamma (N m) per channel.

    ``update(t, tau)`` is called once per controller sample and returns (u, fired).  The first
    call always fires on every channel.  Scalar beta/gamma broadcast to every channel; with
    scalars and no ``n`` the channel count is taken from the first ``update``.
    """

    refresh_all = False  # eq. (9): only the channels whose condition holds are updated

    def __init__(self, beta: npt.ArrayLike, gamma: npt.ArrayLike, n: Optional[int] = None):
        beta = np.atleast_1d(np.asarray(beta, dtype=float))
        gamma = np.atleast_1d(np.asarray(gamma, dtype=float))
        if np.any(beta < 0) or np.any(gamma < 0) or not (
                np.all(np.isfinite(beta)) and np.all(np.isfinite(gamma))):
            raise ConfigError('trigger beta and gamma must be finite and >= 0')
        self._beta0, self._gamma0 = beta, gamma
        if n is None and max(beta.size, gamma.size) > 1:
            n = max(beta.size, gamma.size)
        self._size(n if n is not None else 1)
        self._sized = n is not None
        self.reset()

    def _size(self, n):
        self.n = int(n)
        try:
            self.beta = np.broadcast_to(self._beta0, (self.n,)).copy()
            self.gamma = np.broadcast_to(self._gamma0, (self.n,)).copy()
        except ValueError:
            raise ConfigError(f'beta/gamma do not fit {self.n} channels') from None
        self._beta_l, self._gamma_l = self.beta.tolist(), self.gamma.tolist()
        # The plain eq. (10) rule runs on floats; a subclass with its own rule keeps NumPy.
        self._static = (type(self)._fires is EventTrigger._fires
                        and type(self)._held is EventTrigger._held and not self.refresh_all)

    def reset(self) -> None:
        """Forget the held command and the event history."""
        self.u = np.zeros(self.n)
        self._started = False
        self.event_times = [Recent(EVENT_HISTORY) for _ in range(self.n)]
        # The gaps between the kept times (np.diff of them), kept sorted for their median.
        self.event_gaps = [Recent(EVENT_HISTORY - 1) for _ in range(self.n)]
        self._last_event = [-math.inf] * self.n   # s
        self._counts = [0] * self.n
        self._min_gap = [math.inf] * self.n    # s, over every event
        self.samples = 0
        self.any_events = 0

    def update(self, t: float, tau: npt.ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
        """Offer tau (N m) at time t (s); return (u held, fired bool array)."""
        u, fired = self.offer(t, tau)
        return u, np.array(fired)

    def offer(self, t: float, tau: npt.ArrayLike) -> Tuple[np.ndarray, List[bool]]:
        """:meth:`update` with ``fired`` a list of bools (what the closed loop records)."""
        tau = np.asarray(tau, dtype=float)
        if not self._sized:
            self._size(tau.size)
            self._sized = True
            self.reset()
        self.samples += 1
        tau_l = tau.tolist()
        u_l = self.u.tolist()
        if not self._started:
            fired = [True] * self.n
            self._started = True
        elif self._static:   # eq. (10) per channel on floats (the arithmetic of margin())
            fired = [beta * abs(u) + gamma - abs(tj - u) <= 0.0
                     for beta, gamma, u, tj in zip(self._beta_l, self._gamma_l, u_l, tau_l)]
        else:
            fired_a = self._fires(t, tau)
            if self.refresh_all and fired_a.any():
                fired_a[:] = True  # one message carries every channel: refresh them all
            fired = fired_a.tolist()
        if True in fired:
            self.any_events += 1
            event_times, counts, min_gap = self.event_times, self._counts, self._min_gap
            event_gaps = self.event_gaps
            last = self._last_event
            t_event = float(t)
            for j, f in enumerate(fired):
                if f:
                    u_l[j] = tau_l[j]  # eq. (9): u_j = tau_j(t_k)
                    gap = t_event - last[j]      # inf at the first event
                    if gap < min_gap[j]:
                        min_gap[j] = gap
                    if counts[j]:
                        event_gaps[j].append(gap)
                    last[j] = t_event
                    event_times[j].append(t_event)
                    counts[j] += 1
            self.u = np.array(u_l)
        if not self._static:   # the plain rule's _held does nothing
            self._held(t, tau)
        return self.u, fired

    @property
    def counts(self) -> np.ndarray:
        """Return the number of events per channel (int array)."""
        return np.array(self._counts, dtype=int)

    def margin(self, tau: npt.ArrayLike) -> np.ndarray:
        """Return the static margin beta|u| + gamma - |tau - u| (N m): eq. (10) fires at <= 0."""
        return self.beta * np.abs(self.u) + self.gamma - np.abs(np.asarray(tau) - self.u)

    @property
    def gap_gamma(self) -> np.ndarray:
        """Return gamma' (N m) of |tau - u| < beta|u| + gamma', kept between events (eq. 11)."""
        return self.gamma

    def _fires(self, t, tau):
        """Channels whose condition holds at t (the first sample fires them all)."""
        return self.margin(tau) <= 0.0  # eq. (10): |tau - u| >= beta|u| + gamma

    def _held(self, t, tau):
        """Run after u is updated (the dynamic trigger keeps the margin for its eta here)."""

    def stats(self) -> Dict[str, Any]:
        """Return counts per channel, samples, event share, inter-event times (s)."""
        out = {'counts': self.counts.tolist(), 'samples': self.samples,
               'any_events': self.any_events,
               'event_share': self.any_events / self.samples if self.samples else 0.0}
        mins, meds = [], []
        for gaps, gap in zip(self.event_gaps, self._min_gap):
            if len(gaps):   # the median over the last EVENT_HISTORY events
                mins.append(gap)
                meds.append(gaps.median())
            else:
                mins.append(float('nan'))
                meds.append(float('nan'))
        out['min_inter_event'] = mins
        out['median_inter_event'] = meds
        return out
