"""
Fuse the two hands' handle positions with one Kalman filter (paper Section IV.B).

The paper integrates the command signals of the operator's two hands "utilizing a Kalman filter to
attenuate noise in the hands motion". :class:`HandFusion` runs a filterpy ``KalmanFilter`` with a
constant-velocity model in 3-D and takes each hand as a measurement of the same pen position with
its own noise R.

State x = [px, py, pz, vx, vy, vz] (m, m/s). Between two samples dt apart::

    x' = F x,  F = [[I, dt I], [0, I]]                 (constant velocity)
    P' = F P F^T + Q,  Q = q [[dt^3/3 I, dt^2/2 I],     (continuous white acceleration,
                              [dt^2/2 I, dt I]]          spectral density q = accel_psd)

and a sample z of one hand (after its offset correction) updates with H = [I, 0], R = r^2 I.

Per-hand offsets: each hand's static calibration offset (``offset_left``, ``offset_right``, m) is
subtracted first. The remaining relative offset between the hands (grip, drift) is estimated online
while both hands are active, from the difference of their innovations (the filter's lag is common
to both and cancels): d = E[z_left - z_right], an exponential average of time constant
``bias_tau``. The left samples are corrected by -d/2 and the right ones by +d/2, so the fused
frame is the mean of the two hands' frames and it does not jump when one hand drops out (d is
frozen while only one hand is active).

Asynchronous samples: the filter is predicted to each sample's stamp before the update. A sample
older than the filter time by at most ``reorder_window`` is fused in stamp order by rewinding the
filter to the last snapshot before it and replaying the later samples; an older sample, a stamp not
newer than that hand's previous one, and a NaN/Inf sample are dropped and counted. A hand
silent for longer than ``hand_timeout`` is inactive and the other carries on; with no active hand
the state is not valid. Times in seconds on one clock (the stamps'), positions in metres.

For example:
    >>> fusion = HandFusion(FusionConfig())
    >>> fusion.add('left', 0.00, [0.01, 0.0, 0.0]), fusion.add('right', 0.005, [0.01, 0.0, 0.0])
    (True, True)
    >>> pos, vel, valid = fusion.state_at(0.01)
    >>> valid, bool(abs(pos[0] - 0.01) < 1e-3)
    (True, True)
    >>> fusion.state_at(1.0)[2]
    False

"""
from collections import deque
from dataclasses import dataclass
import math
from typing import Any, Deque, Dict, Optional, Tuple

from filterpy.kalman import KalmanFilter
import numpy as np
import numpy.typing as npt

from ppts_teleop.core.errors import ConfigError, DomainError

__all__ = ['SIDES', 'FusionConfig', 'HandFusion']

#: The two hands, in a fixed order.
SIDES = ('left', 'right')

_I6 = np.eye(6)
# flat indices of Q's diagonals: position block, the two cross blocks, velocity block
_Q_INDEX = np.array([0, 7, 14, 3, 10, 17, 18, 25, 32, 21, 28, 35])
# Longest time step (s) one sample may weigh in the relative-offset average (a 50 Hz sample).
_MAX_LEARN_STEP_S = 0.02
_COUNTERS = ('accepted', 'reordered', 'dropped_nonfinite', 'dropped_out_of_order',
             'dropped_out_of_range')

Vector = npt.NDArray[np.float64]
# (t before, x, P) of the filter before a sample was fused
_Snapshot = Tuple[float, Vector, Vector]
# (stamp, side, z, snapshot) of a fused sample; snapshot None: the sample started the filter
_Entry = Tuple[float, str, Vector, Optional[_Snapshot]]


def _vec3(name: str, value: Any) -> Tuple[float, ...]:
    vec = tuple(float(v) for v in value)
    if len(vec) != 3 or not all(math.isfinite(v) for v in vec):
        raise ConfigError(f'{name} must be 3 finite numbers, got {value!r}')
    return vec


@dataclass(frozen=True)
class FusionConfig:
    """
    Noise model and timing of the two-hand fusion.

    :param noise_left: measurement noise std of the left hand per axis (m), R = noise^2 I.
    :param noise_right: same for the right hand (m).
    :param accel_psd: spectral density q of the white acceleration driving the model (m^2/s^3).
        Smaller q smooths more (tremor is attenuated) and lags more.
    :param hand_timeout: a hand silent for longer than this is dropped (s).
    :param reorder_window: late samples up to this age are fused in stamp order (s).
    :param offset_left: static calibration offset of the left device, subtracted (m).
    :param offset_right: static calibration offset of the right device, subtracted (m).
    :param estimate_relative_offset: learn the left-right offset online (see module docstring).
    :param bias_tau: time constant of that estimate (s).
    :param initial_velocity_std: prior velocity std when the filter (re)starts (m/s).
    :param max_position: largest plausible |coordinate| of a device sample (m); beyond it (a
        sensor fault, e.g. 1e308) the sample is dropped, not fused.

    """

    noise_left: float = 0.0005
    noise_right: float = 0.0005
    accel_psd: float = 0.05
    hand_timeout: float = 0.25
    reorder_window: float = 0.1
    offset_left: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    offset_right: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    estimate_relative_offset: bool = True
    bias_tau: float = 2.0
    initial_velocity_std: float = 0.5
    max_position: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, 'offset_left', _vec3('offset_left', self.offset_left))
        object.__setattr__(self, 'offset_right', _vec3('offset_right', self.offset_right))
        positive = ('noise_left', 'noise_right', 'accel_psd', 'hand_timeout', 'bias_tau',
                    'initial_velocity_std', 'max_position')
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f'{name} must be finite and > 0, got {value}')
        if not (math.isfinite(self.reorder_window) and self.reorder_window >= 0.0):
            raise ConfigError(f'reorder_window must be >= 0 s, got {self.reorder_window}')


class HandFusion:
    """Kalman fusion of the left and right hand samples (see the module docstring)."""

    def __init__(self, config: FusionConfig):
        self.config = config
        self._r = {'left': config.noise_left, 'right': config.noise_right}
        self._R = {side: r ** 2 * np.eye(3) for side, r in self._r.items()}   # R per hand
        self._offset = {'left': np.array(config.offset_left),
                        'right': np.array(config.offset_right)}
        self.counters = {side: dict.fromkeys(_COUNTERS, 0) for side in SIDES}
        self.restarts = 0
        self._relative = np.zeros(3)
        self._kf = KalmanFilter(dim_x=6, dim_z=3)
        self._kf.H = self._H = np.hstack([np.eye(3), np.zeros((3, 3))])      # H = [I, 0]
        # F and Q of the filter, rewritten in place for each step dt (filterpy's predict()
        # reads them and keeps neither)
        self._kf.F, self._kf.Q = _I6.copy(), np.zeros((6, 6))
        self.reset()

    def reset(self) -> None:
        """Forget the state and the hands' last stamps (counters and offset estimate are kept)."""
        self._t: Optional[float] = None
        self._last: Dict[str, Optional[float]] = dict.fromkeys(SIDES)
        self._innovation: Dict[str, Optional[Tuple[float, Vector]]] = dict.fromkeys(SIDES)
        self._history: Deque[_Entry] = deque()

    # ----------------------------------------------------------------------------- model
    @staticmethod
    def _F(dt: float, F: Optional[Vector] = None) -> Vector:
        F = _I6.copy() if F is None else F
        F[0, 3] = F[1, 4] = F[2, 5] = dt                             # p' = p + dt v
        return F

    def _Q(self, dt: float, Q: Optional[Vector] = None) -> Vector:
        # Q = q [[dt^3/3 I, dt^2/2 I], [dt^2/2 I, dt I]]: filterpy's
        # Q_continuous_white_noise(dim=2, dt, q, block_size=3, order_by_dim=False), written out
        # because it is built for every sample (a test checks they agree).
        q = self.config.accel_psd
        a, b, c = q * dt ** 3 / 3.0, q * dt ** 2 / 2.0, q * dt
        Q = np.zeros((6, 6)) if Q is None else Q
        Q.flat[_Q_INDEX] = (a, a, a, b, b, b, b, b, b, c, c, c)
        return Q

    def _start(self, stamp: float, z: Vector) -> None:
        kf = self._kf
        kf.x = np.concatenate([z, np.zeros(3)]).reshape(6, 1)        # x0 = [z, 0]
        kf.P = np.diag([self._r_max() ** 2] * 3
                       + [self.config.initial_velocity_std ** 2] * 3)  # P0
        self._t = stamp

    def _r_max(self) -> float:
        return max(self._r.values())

    # ----------------------------------------------------------------------------- input
    def add(self, side: str, stamp_s: float, position: npt.ArrayLike) -> bool:
        """
        Fuse one sample of ``side`` ('left'/'right') taken at ``stamp_s`` (s), position (m).

        Returns True if it was fused, False if it was dropped (and counted). An unknown side is a
        programming error (DomainError).
        """
        if side not in SIDES:
            raise DomainError(f'side must be one of {SIDES}, got {side!r}')
        counts = self.counters[side]
        values = position if type(position) is tuple else np.asarray(
            position, dtype=float).reshape(-1).tolist()            # the node's (x, y, z): as is
        if len(values) != 3 or not all(map(math.isfinite, values)) or not math.isfinite(
                stamp_s):
            counts['dropped_nonfinite'] += 1
            return False
        if max(map(abs, values)) > self.config.max_position:
            counts['dropped_out_of_range'] += 1
            return False
        stamp = float(stamp_s)
        last = self._last[side]
        if last is not None and stamp <= last:
            counts['dropped_out_of_order'] += 1
            return False
        z = np.array(values, dtype=float) - self._offset[side]
        if self._t is None or stamp - self._t > self.config.hand_timeout:
            if self._t is not None:
                self.restarts += 1
            self._history.clear()
            self._restart_at(side, stamp, z)
            counts['accepted'] += 1
            return True
        if stamp < self._t:
            if stamp < self._t - self.config.reorder_window or not self._can_rewind(stamp):
                counts['dropped_out_of_order'] += 1
                return False
            self._rewind_and_insert(side, stamp, z)
            counts['reordered'] += 1
        else:
            self._fuse(side, stamp, z, learn=True)
        counts['accepted'] += 1
        self._prune()
        return True

    def _restart_at(self, side: str, stamp: float, z: Vector) -> None:
        """Start the filter at this sample, kept in the history so that an older one can rewind."""
        self._start(stamp, self._corrected(side, z))
        self._history.append((stamp, side, z, None))
        self._last[side] = max(stamp, self._last[side] or -math.inf)

    def _corrected(self, side: str, z: Vector) -> Vector:
        half = 0.5 * self._relative
        return z - half if side == 'left' else z + half

    def _fuse(self, side: str, stamp: float, z: Vector, learn: bool) -> None:
        """Predict the filter to ``stamp`` and update it with ``z`` of ``side``."""
        kf = self._kf
        assert self._t is not None, 'fused before the filter started'
        # filterpy's predict() and update() assign new x and P arrays, never write into the
        # old ones: the snapshot keeps those (a copy each cost 1 us a sample)
        snapshot = (self._t, kf.x, kf.P)
        dt = stamp - self._t
        if dt > 0.0:
            self._F(dt, kf.F)
            self._Q(dt, kf.Q)
            kf.predict()                                             # x = F x; P = F P F' + Q
        self._t = stamp
        if learn:
            self._learn_offset(side, stamp, z)
        zc = self._corrected(side, z)
        kf.R = self._R[side]
        kf.update(zc.reshape(3, 1), H=self._H)   # z a column already; y = z - H x;
        # S = H P H' + R; K = P H' S^-1; x = x + K y; P = (I - K H) P
        self._commit(side, stamp, z, replay=not learn, history_entry=snapshot)

    def _commit(self, side: str, stamp: float, z: Vector, replay: bool,
                history_entry: Optional[_Snapshot]) -> None:
        if history_entry is not None:
            self._history.append((stamp, side, z, history_entry))
        if not replay:
            self._last[side] = max(stamp, self._last[side] or -math.inf)

    def _learn_offset(self, side: str, stamp: float, z: Vector) -> None:
        """Track the left-right offset d from the two hands' raw innovations (both active)."""
        innovation = z - self._kf.x[0:3, 0]                          # y_raw = z - H x
        own = (stamp, innovation)
        self._innovation[side] = own
        other = self._innovation['right' if side == 'left' else 'left']
        if not self.config.estimate_relative_offset or other is None:
            return
        if stamp - other[0] > self.config.hand_timeout:
            return
        left, right = (own, other) if side == 'left' else (other, own)
        observed = left[1] - right[1]
        previous_own = self._last[side]
        dt = stamp - previous_own if previous_own is not None else 0.0
        # a hand back from a gap must not reset d to one noisy observation: cap the step
        dt = min(max(dt, 0.0), _MAX_LEARN_STEP_S)
        alpha = 1.0 - math.exp(-dt / self.config.bias_tau)
        # d = E[z_left - z_right]: the left hand reads d/2 above the mean of the hands.
        self._relative = self._relative + alpha * (observed - self._relative)

    def _can_rewind(self, stamp: float) -> bool:
        """Tell whether the snapshot before the first sample later than ``stamp`` is kept."""
        for entry_stamp, _, _, snapshot in self._history:
            if entry_stamp > stamp:
                return snapshot is None or snapshot[0] <= stamp
        return False

    def _rewind_and_insert(self, side: str, stamp: float, z: Vector) -> None:
        """
        Restore the snapshot before the first later sample, fuse ``z``, replay the rest.

        Older than the sample that started the filter (the other hand's first samples at
        start-up): the filter starts again at ``z`` and that sample is replayed too.
        """
        later = []
        while self._history and self._history[-1][0] > stamp:
            later.append(self._history.pop())
        later.reverse()
        snapshot = later[0][3]
        if snapshot is None:
            self._restart_at(side, stamp, z)
        else:
            self._t, self._kf.x, self._kf.P = snapshot
            self._fuse(side, stamp, z, learn=True)
            self._last[side] = max(stamp, self._last[side] or -math.inf)
        for entry_stamp, entry_side, entry_z, _ in later:
            self._fuse(entry_side, entry_stamp, entry_z, learn=False)

    def _prune(self) -> None:
        assert self._t is not None, 'pruned before the filter started'
        horizon = self._t - self.config.reorder_window
        while self._history and self._history[0][0] < horizon:
            self._history.popleft()

    # ----------------------------------------------------------------------------- output
    def active_hands(self, t: float) -> Tuple[str, ...]:
        """Hands whose last sample is at most ``hand_timeout`` older than ``t`` (s)."""
        timeout = self.config.hand_timeout
        return tuple(side for side in SIDES
                     if (last := self._last[side]) is not None and t - last <= timeout)

    def state_at(self, t: float) -> Tuple[Vector, Vector, bool]:
        """
        Fused position (m), velocity (m/s) predicted to ``t`` (s), and validity.

        Does not change the filter. Valid when at least one hand is active at ``t``.
        """
        if self._t is None:
            return np.full(3, np.nan), np.full(3, np.nan), False
        x = self._F(t - self._t) @ self._kf.x[:, 0]                  # x(t) = F(t - t_k) x_k
        return x[0:3].copy(), x[3:6].copy(), bool(self.active_hands(t))

    @property
    def time(self) -> Optional[float]:
        """Stamp of the last fused sample (s), None before the first."""
        return self._t

    @property
    def covariance(self) -> Vector:
        """Return the current covariance P (6x6)."""
        return self._kf.P.copy()

    @property
    def relative_offset(self) -> Vector:
        """Estimated offset left - right after calibration (m)."""
        return self._relative.copy()

    def last_stamp(self, side: str) -> Optional[float]:
        """Stamp of the newest accepted sample of ``side`` (s), or None."""
        return self._last[side]

    def stats(self) -> Dict[str, Any]:
        """Counters per hand, restarts, and the relative offset estimate, as a flat dict."""
        out: Dict[str, Any] = {f'{k}_{side}': v
                               for side in SIDES for k, v in self.counters[side].items()}
        out['restarts'] = self.restarts
        out['relative_offset_m'] = [float(v) for v in self._relative]
        return out
