"""
Joint reference at the control rate from delayed, jittery joint-space command samples.

The remote side receives command poses at about 100 Hz after a network delay with jitter. Each
pose is turned into joint angles by IK (``ppts_teleop.core.scara``) and handed here as a sample
``(stamp, arrival, q)``: ``stamp`` the sample time written by the master (s, header stamp),
``arrival`` the local receive time (s), both on the consumer's clock scale.

Reconstruction, per joint:

1. Playback. The samples are replayed in their own time base: the playback time is
   ``tp = t - L`` with ``L = min(arrival - stamp)`` over the recent samples (the transport delay
   without its jitter) plus ``lead`` (one nominal sample period by default), so that a sample
   that arrives late still arrives before it is needed. Between two samples the input ``r(t)`` is
   interpolated linearly in stamp time; after the newest sample it is held (no extrapolation).
   Jittery arrivals therefore do not shape the reference; only the stamps do.
2. Smoothing. ``r`` drives a critically damped third-order filter
   ``x''' = omega^3 (r - x) - 3 omega^2 x' - 3 omega x''`` (poles at -omega), discretised exactly
   for a held input over each control step (matrix exponential). Its impulse response is
   positive, so a ramp that stops is followed without overshoot, and (x, x', x'') is continuous:
   x1d is twice differentiable with a bounded jerk. Lag: 3/omega (s).
3. Bounds. x' and x'' are clipped to ``v_max`` (rad/s) and ``a_max`` (rad/s^2) after each step.

Stale commands: when no new sample arrives the input holds the newest sample, so the reference
comes to rest at the last commanded pose with its velocity and acceleration decaying to zero.

Steps 1 (interpolation) to 3 of each control step run as a compiled kernel (``compiled``,
default: see ``core.numerics``); the NumPy expressions in :meth:`ReferenceGenerator.step` are
the reference.
"""
from collections import deque
from dataclasses import dataclass
import math
from typing import Deque, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.errors import ConfigError, DomainError
from ppts_teleop.core.numerics import kernel, use_compiled
from ppts_teleop.core.reference import make_reference, Reference

from scipy.linalg import expm

__all__ = ['DuplicateStamp', 'FutureStamp', 'ReferenceConfig', 'ReferenceGenerator']


REBASE_AFTER = 3   # consecutive samples that confirm a jump of the stamps' clock
GRID_TOLERANCE = 1e-6
"""Steps: a caller this close to the next grid point is at it (the caller's and this grid's
float times drift apart by ~1e-14 s a step; 1e-6 of a 1 ms step is 1 ns)."""


class DuplicateStamp(DomainError):
    """A command sample whose stamp equals the newest one's (a repeat, not out of order)."""


class FutureStamp(DomainError):
    """A command sample stamped ahead of the link: sooner than the link's delay allows."""


@dataclass(frozen=True)
class ReferenceConfig:
    """
    Settings of :class:`ReferenceGenerator`.

    ``dt`` control step (s); ``omega`` filter bandwidth (rad/s); ``v_max`` (rad/s) and ``a_max``
    (rad/s^2) bounds per joint; ``lead`` playback margin added to the minimum delay (s);
    ``latency_window`` samples over which the minimum delay is taken; ``max_catch_up`` largest
    time (s) one call of :meth:`ReferenceGenerator.step` integrates (a late caller does not
    replay an unbounded backlog); ``max_stamp_lead`` how much sooner than the link's minimum
    delay a sample may arrive (s) before its stamp counts as from the future (a clock error:
    accepted, it would make every later sample look out of order).
    """

    dt: float = 1e-3
    omega: float = 40.0
    v_max: float = 3.0
    a_max: float = 30.0
    lead: float = 0.01
    latency_window: int = 200
    max_catch_up: float = 0.05
    max_stamp_lead: float = 1.0

    def __post_init__(self) -> None:
        for name in ('dt', 'omega', 'v_max', 'a_max', 'max_catch_up', 'max_stamp_lead'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f'reference {name} must be finite and > 0, got {value}')
        if not (math.isfinite(self.lead) and self.lead >= 0.0):
            raise ConfigError(f'reference lead must be >= 0, got {self.lead}')
        if self.latency_window < 1:
            raise ConfigError(f'latency_window must be >= 1, got {self.latency_window}')
        if self.omega * self.dt > 0.5:
            raise ConfigError(f'omega * dt = {self.omega * self.dt:.3f} > 0.5: the filter is not '
                              'resolved by the control step')


class ReferenceGenerator:
    """Smooth (x1d, dx1d, ddx1d) at the control rate from IK samples; see the module doc."""

    def __init__(self, config: ReferenceConfig, n: int = 2, compiled: Optional[bool] = None):
        self.config = config
        self.compiled = use_compiled(compiled)
        self.n = int(n)
        w = config.omega
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-w ** 3, -3.0 * w ** 2, -3.0 * w]])
        B = np.array([0.0, 0.0, w ** 3])
        # Exact discretisation for an input held over dt: [Ad Bd; 0 1] = expm([A B; 0 0] dt).
        aug = np.zeros((4, 4))
        aug[:3, :3] = A
        aug[:3, 3] = B
        E = expm(aug * config.dt)
        self._Ad = E[:3, :3]
        self._Bd = E[:3, 3]
        self._Adc, self._Bdc = self._Ad.copy(), self._Bd.copy()   # contiguous, for the kernel
        self._samples: Deque[Tuple[float, np.ndarray]] = deque(maxlen=64)
        self._delays: Deque[float] = deque(maxlen=config.latency_window)
        self.state: Optional[np.ndarray] = None  # 3 x n: rows position, velocity, acceleration
        self.t: Optional[float] = None           # local time (s) of the state (first step)
        self.rejected = 0
        self.out_of_order = 0
        self.duplicates = 0
        self.future = 0
        self.rebases = 0                 # stamp history restarts after a clock jump
        # consecutive samples that disagree with the history: (stamp, arrival, q)
        self._jump: List[Tuple[float, float, np.ndarray]] = []
        self.stamp_in_use = math.nan
        self._min_delay = 0.0

    @property
    def ready(self) -> bool:
        """Tell whether a sample has arrived yet (the reference is defined)."""
        return self.state is not None

    @property
    def newest_stamp(self) -> float:
        """Stamp (s) of the newest accepted sample, NaN before the first."""
        return self._samples[-1][0] if self._samples else math.nan

    def add_sample(self, stamp: float, arrival: float, q: npt.ArrayLike) -> None:
        """
        Accept the joint-space sample ``q`` (rad) stamped ``stamp`` and received at ``arrival``.

        Raises DomainError for non-finite values or a stamp older than the newest one, and
        DuplicateStamp (a DomainError) for a stamp equal to it: the same sample again, as a master
        faster than its device sends; FutureStamp for one that arrived sooner than the link's
        minimum delay less ``max_stamp_lead``. Each is counted apart (``rejected``,
        ``out_of_order``, ``duplicates``, ``future``) and dropped; but REBASE_AFTER such
        samples in a row that agree with one another restart the history (:meth:`_rebase`).
        """
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.size != self.n or not np.all(np.isfinite(q)) or not (
                math.isfinite(stamp) and math.isfinite(arrival)):
            self.rejected += 1
            raise DomainError(f'reference sample is not {self.n} finite values: {q.tolist()}')
        if self._samples and stamp == self._samples[-1][0]:
            self.duplicates += 1
            raise DuplicateStamp(f'sample stamp {stamp:.6f} s repeats the newest one')
        lead = self.config.max_stamp_lead
        future = bool(self._samples) and arrival - stamp < self._min_delay - lead
        if (future or (self._samples and stamp < self._samples[-1][0] - lead)) and \
                self._rebase(stamp, arrival, q):
            return
        if future:
            self.future += 1
            lead = self._min_delay - (arrival - stamp)
            raise FutureStamp(f'sample stamp {stamp:.6f} s is {lead:.3f} s ahead of the link')
        if self._samples and stamp < self._samples[-1][0]:
            self.out_of_order += 1
            raise DomainError(f'sample stamp {stamp:.6f} s is not newer than '
                              f'{self._samples[-1][0]:.6f} s')
        self._jump.clear()
        self._samples.append((float(stamp), q.copy()))
        self._delays.append(float(arrival) - float(stamp))
        self._min_delay = min(self._delays)
        if self.state is None:
            self.state = np.zeros((3, self.n))
            self.state[0] = q
            self.stamp_in_use = float(stamp)

    def _rebase(self, stamp: float, arrival: float, q: np.ndarray) -> bool:
        """
        Restart the stamp history after REBASE_AFTER samples that agree with one another only.

        Such samples (stamps far older than the newest, or ahead of the link) mean that the
        stamps' clock jumped (a bag played in a loop, simulated time set forward): the link
        is re-learnt from them; the filter state is kept, so the reference stays continuous.
        A single stray stamp is only dropped. Returns True when the history was restarted.
        """
        jump, lead = self._jump, self.config.max_stamp_lead
        if jump and (stamp <= jump[-1][0] or
                     abs((arrival - stamp) - (jump[-1][1] - jump[-1][0])) > lead):
            jump.clear()
        jump.append((float(stamp), float(arrival), q.copy()))
        if len(jump) < REBASE_AFTER:
            return False
        self._samples.clear()
        self._delays.clear()
        for s, a, qs in jump:
            self._samples.append((s, qs))
            self._delays.append(a - s)
        self._min_delay = min(self._delays)
        jump.clear()
        self.rebases += 1
        return True

    def shift(self, jump: float) -> None:
        """
        Move the local times held by ``jump`` (s): this side's clock jumped, the stamps did not.

        The filter state and the samples are kept; arrival - stamp of the samples moves with
        the local clock, so the playback goes on from the same stamp (no step of the input).
        """
        if self.t is not None:
            self.t += jump
        self._delays = deque([d + jump for d in self._delays], maxlen=self._delays.maxlen)
        self._min_delay += jump
        self._jump.clear()

    def playback_time(self, t: float) -> float:
        """Time (s, stamp scale) whose interpolated sample drives the filter at local time t."""
        return t - self._min_delay - self.config.lead

    def _bracket(self, tp):
        """
        Return (q0, q1, lam, stamp used) around stamp time tp: input q0 + lam (q1 - q0).

        Outside the samples the nearest is held: q0 is q1 and lam = 0.
        """
        samples = self._samples
        if tp >= samples[-1][0]:
            return samples[-1][1], samples[-1][1], 0.0, samples[-1][0]
        if tp <= samples[0][0]:
            return samples[0][1], samples[0][1], 0.0, samples[0][0]
        for k in range(len(samples) - 1, 0, -1):
            s0, q0 = samples[k - 1]
            if s0 <= tp:
                s1, q1 = samples[k]
                return q0, q1, (tp - s0) / (s1 - s0), s1
        return samples[0][1], samples[0][1], 0.0, samples[0][0]

    def _input(self, tp):
        """Linear interpolation of the samples at stamp time tp; hold outside; stamp used."""
        q0, q1, lam, stamp = self._bracket(tp)
        return (q0 if q1 is q0 else q0 + lam * (q1 - q0)), stamp

    def reset(self, q: npt.ArrayLike, t: float) -> None:
        """Restart the filter at rest at ``q`` (rad), local time t (s); samples are kept."""
        self.state = np.zeros((3, self.n))
        self.state[0] = np.asarray(q, dtype=float).reshape(self.n)
        self.t = float(t)

    def step(self, t: float) -> Reference:
        """
        Advance to local time t (s) in control steps; return the Reference at t.

        Before the first sample there is no reference: DomainError.
        """
        if self.state is None:                            # (set by the first sample)
            raise DomainError('no command sample yet: the reference is undefined')
        cfg = self.config
        if self.t is None:
            # The first call starts the step grid at the caller's time: on the caller's control
            # periods, not at the first sample's arrival (on a grid of its own the reference
            # lagged the caller by up to a period, which a state measured at the call's time,
            # as in remote_composed, then tracked: ~460 barrier violations in 5 s).
            self.t = float(t)
        elif t < self.t or t - self.t > cfg.max_catch_up:
            # Clock jumped back, or the caller was late: drop the backlog, keep the state.
            self.t = t - min(max(t - self.t, 0.0), cfg.max_catch_up)
        steps = int(math.floor((t - self.t) / cfg.dt + GRID_TOLERANCE))
        for _ in range(steps):
            self.t += cfg.dt
            if self.compiled:
                q0, q1, lam, stamp = self._bracket(self.playback_time(self.t))
                _filter_step(self._Adc, self._Bdc, self.state, q0, q1, lam, cfg.v_max,
                             cfg.a_max)
            else:
                r, stamp = self._input(self.playback_time(self.t))
                self.state = self._Ad @ self.state + np.outer(self._Bd, r)
                np.clip(self.state[1], -cfg.v_max, cfg.v_max, out=self.state[1])
                np.clip(self.state[2], -cfg.a_max, cfg.a_max, out=self.state[2])
            self.stamp_in_use = stamp
        state = self.state.copy()   # one copy; its rows are the Reference's arrays
        return make_reference(state[0], state[1], state[2])

    def current(self) -> Reference:
        """Return the Reference at the last step, not advancing (DomainError before a sample)."""
        if self.state is None:
            raise DomainError('no command sample yet: the reference is undefined')
        return Reference(self.state[0].copy(), self.state[1].copy(), self.state[2].copy())


@kernel
def _filter_step(Ad, Bd, x, q0, q1, lam, v_max, a_max):
    """One step in place: x <- Ad x + Bd r, r = q0 + lam (q1 - q0); clip x' and x'' (step 3)."""
    for j in range(x.shape[1]):
        r = q0[j] + lam * (q1[j] - q0[j])
        x0, x1, x2 = x[0, j], x[1, j], x[2, j]
        x[0, j] = Ad[0, 0] * x0 + Ad[0, 1] * x1 + Ad[0, 2] * x2 + Bd[0] * r
        x[1, j] = min(max(Ad[1, 0] * x0 + Ad[1, 1] * x1 + Ad[1, 2] * x2 + Bd[1] * r, -v_max),
                      v_max)
        x[2, j] = min(max(Ad[2, 0] * x0 + Ad[2, 1] * x1 + Ad[2, 2] * x2 + Bd[2] * r, -a_max),
                      a_max)
