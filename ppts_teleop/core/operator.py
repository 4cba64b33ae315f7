"""
A simulated operator hand drawing a circle on an Omega.7 handle (paper Section IV.B).

The experiment of the paper asks an operator to draw a 9 cm-radius circle with both hands on two
haptic devices. :class:`OperatorHand` reproduces one hand as a deterministic function of time and
seed: the intended circle with a smooth start, a slowly varying drawing speed, a slow postural
drift, physiological tremor in the 8-12 Hz band, a per-hand offset (grip and device calibration)
and sensor noise, plus scripted dropouts (the hand is silent between ``t_a`` and ``t_b``).

Positions in metres in the device frame, times in seconds since the start of the drawing.

For example:
    >>> hand = OperatorHand(OperatorConfig(seed=3))
    >>> p = hand.sample(5.0)
    >>> p.shape
    (3,)
    >>> bool(abs(np.linalg.norm(hand.intended(5.0)[0][:2]) - 0.09) < 0.005)
    True

"""  # noqa: A005 (the module is ppts_teleop.core.operator, never imported as 'operator')
from dataclasses import dataclass, field
import math
from typing import Any, Mapping, Tuple

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.errors import ConfigError

__all__ = ['PLANES', 'OperatorConfig', 'OperatorHand', 'smoothstep']

Vector = npt.NDArray[np.float64]

#: Drawing planes: the two device axes spanned by the circle.
PLANES = {'xy': (0, 1), 'xz': (0, 2), 'yz': (1, 2)}

_TREMOR_COMPONENTS = 3
_DRIFT_COMPONENTS = 2


def smoothstep(u: float) -> Tuple[float, float]:
    """
    Quintic ramp s(u) = 10u^3 - 15u^4 + 6u^5 on [0, 1] (0 before, 1 after), and s'(u).

    Zero first and second derivatives at both ends: the hand starts and reaches full speed
    without a jerk.
    """
    if u <= 0.0:
        return 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0
    return (u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u),
            30.0 * u * u * (1.0 - u) ** 2)


def _smoothstep_integral(u: float) -> float:
    """Integral of :func:`smoothstep` from 0 to u (u in ramp units)."""
    if u <= 0.0:
        return 0.0
    if u >= 1.0:
        return 0.5 + (u - 1.0)
    return u ** 4 * (2.5 - 3.0 * u + u * u)


@dataclass(frozen=True)
class OperatorConfig:
    """
    How one hand draws the circle.

    :param radius: circle radius (m), 0.09 in the paper.
    :param period: time of one revolution at nominal speed (s).
    :param centre: circle centre in the device frame (m), 3 values.
    :param start_phase: angle where the pen starts (rad).
    :param plane: 'xy', 'xz' or 'yz', the device axes spanned by the circle.
    :param direction: +1 counter-clockwise, -1 clockwise.
    :param ramp_time: duration of the smooth start (s): radius and speed grow from 0 with a quintic
        ramp, so the hand leaves the centre and spirals onto the circle.
    :param speed_variation: relative amplitude of the drawing-speed modulation (0: constant
        speed).
    :param speed_variation_freq: frequency of that modulation (Hz).
    :param speed_phase: phase of that modulation (rad). It is part of the intent, not seeded, so
        two hands with the same settings draw in step.
    :param tremor_amplitude: RMS of the physiological tremor per axis (m), ~0.1-0.5 mm.
    :param tremor_band: (low, high) band of the tremor components (Hz), 8-12 Hz.
    :param drift_amplitude: amplitude of the slow postural drift per axis (m).
    :param drift_freq: frequency of the drift (Hz).
    :param offset: constant offset of this hand in the device frame (m), 3 values.
    :param noise_std: white sensor noise per axis (m).
    :param seed: seeds the tremor/drift phases and the sensor noise.
    :param dropouts: ((t_a, t_b), ...) windows where the hand is silent (s).

    """

    radius: float = 0.09
    period: float = 4.0
    centre: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    start_phase: float = 0.0
    plane: str = 'xy'
    direction: int = 1
    ramp_time: float = 1.0
    speed_variation: float = 0.1
    speed_variation_freq: float = 0.3
    speed_phase: float = 0.0
    tremor_amplitude: float = 0.0003
    tremor_band: Tuple[float, float] = (8.0, 12.0)
    drift_amplitude: float = 0.001
    drift_freq: float = 0.05
    offset: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    noise_std: float = 0.0005
    seed: int = 0
    dropouts: Tuple[Tuple[float, float], ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        for name in ('centre', 'offset'):
            value = tuple(float(v) for v in getattr(self, name))
            if len(value) != 3 or not all(math.isfinite(v) for v in value):
                raise ConfigError(f'{name} must be 3 finite numbers, got {getattr(self, name)!r}')
            object.__setattr__(self, name, value)
        band = tuple(float(v) for v in self.tremor_band)
        if len(band) != 2 or not 0.0 < band[0] <= band[1]:
            raise ConfigError(f'tremor_band must be (low, high) with 0 < low <= high, got {band}')
        object.__setattr__(self, 'tremor_band', band)
        windows = tuple((float(a), float(b)) for a, b in self.dropouts)
        for a, b in windows:
            if not (math.isfinite(a) and math.isfinite(b)) or b < a:
                raise ConfigError(f'dropout window ({a}, {b}) must be finite with t_a <= t_b')
        object.__setattr__(self, 'dropouts', windows)
        checks = [
            (self.radius > 0.0, f'radius must be > 0 m, got {self.radius}'),
            (self.period > 0.0, f'period must be > 0 s, got {self.period}'),
            (self.ramp_time >= 0.0, f'ramp_time must be >= 0 s, got {self.ramp_time}'),
            (0.0 <= self.speed_variation < 1.0,
             f'speed_variation must be in [0, 1), got {self.speed_variation}'),
            (self.speed_variation_freq > 0.0,
             f'speed_variation_freq must be > 0 Hz, got {self.speed_variation_freq}'),
            (self.tremor_amplitude >= 0.0,
             f'tremor_amplitude must be >= 0 m, got {self.tremor_amplitude}'),
            (self.drift_amplitude >= 0.0,
             f'drift_amplitude must be >= 0 m, got {self.drift_amplitude}'),
            (self.drift_freq > 0.0, f'drift_freq must be > 0 Hz, got {self.drift_freq}'),
            (self.noise_std >= 0.0, f'noise_std must be >= 0 m, got {self.noise_std}'),
            (self.plane in PLANES, f'plane must be one of {sorted(PLANES)}, got {self.plane!r}'),
            (self.direction in (1, -1), f'direction must be 1 or -1, got {self.direction}'),
            (math.isfinite(self.start_phase), 'start_phase must be finite'),
            (math.isfinite(self.speed_phase), 'speed_phase must be finite'),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(message)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> 'OperatorConfig':
        """Build from a dict (e.g. ROS parameters); unknown keys are refused."""
        known = set(cls.__dataclass_fields__)
        unknown = set(values) - known
        if unknown:
            raise ConfigError(f'unknown operator parameters: {sorted(unknown)}')
        return cls(**values)


class OperatorHand:
    """One hand holding a haptic handle: a deterministic function of time and seed."""

    def __init__(self, config: OperatorConfig):
        self.config = config
        rng = np.random.default_rng([config.seed, 0x0e6a])
        lo, hi = config.tremor_band
        self._tremor_freq = rng.uniform(lo, hi, size=(3, _TREMOR_COMPONENTS))
        self._tremor_phase = rng.uniform(0.0, 2 * np.pi, size=(3, _TREMOR_COMPONENTS))
        # RMS of a sum of n unit sines is sqrt(n/2): scale so the per-axis RMS is tremor_amplitude.
        self._tremor_amp = config.tremor_amplitude / math.sqrt(_TREMOR_COMPONENTS / 2.0)
        self._drift_freq = config.drift_freq * rng.uniform(0.7, 1.3, size=(3, _DRIFT_COMPONENTS))
        self._drift_phase = rng.uniform(0.0, 2 * np.pi, size=(3, _DRIFT_COMPONENTS))
        self._drift_amp = config.drift_amplitude / _DRIFT_COMPONENTS
        self._speed_phase = config.speed_phase
        self._axes = PLANES[config.plane]
        self._centre = np.array(config.centre)
        self._offset = np.array(config.offset)

    def silent(self, t: float) -> bool:
        """Tell whether the hand is in a scripted dropout window at time ``t`` (s)."""
        return any(a <= t < b for a, b in self.config.dropouts)

    def _ramp(self, t: float) -> Tuple[float, float, float]:
        """Ramp s(t), s'(t) (1/s) and its integral S(t) (s) of the smooth start."""
        ramp = self.config.ramp_time
        if ramp <= 0.0:
            return (1.0, 0.0, max(t, 0.0)) if t >= 0.0 else (0.0, 0.0, 0.0)
        s, ds = smoothstep(t / ramp)
        return s, ds / ramp, ramp * _smoothstep_integral(t / ramp)

    def _circle(self, t: float) -> Tuple[float, float, float, float]:
        """Radius r (m), dr/dt (m/s), phase theta (rad) and dtheta/dt (rad/s) at ``t``."""
        c = self.config
        s, ds, big_s = self._ramp(t)
        w = 2.0 * math.pi / c.period
        big_w = 2.0 * math.pi * c.speed_variation_freq
        a = c.speed_variation
        phv = self._speed_phase
        wave = (a / big_w) * (math.cos(phv) - math.cos(big_w * t + phv))
        dwave = a * math.sin(big_w * t + self._speed_phase)
        theta = c.start_phase + c.direction * w * (big_s + s * wave)
        dtheta = c.direction * w * (s + ds * wave + s * dwave)
        return c.radius * s, c.radius * ds, theta, dtheta

    def intended(self, t: float) -> Tuple[Vector, Vector]:
        """
        Intended pen position (m) and velocity (m/s) at ``t``: circle plus slow drift.

        The circle: radius r(t) = R s(t), phase
        theta(t) = phi0 + d w [S(t) + s(t) (a/W)(cos(phiv) - cos(W t + phiv))],
        so the angular speed is w s(t) (1 + a sin(W t + phiv)) once the ramp is over.
        """
        r, dr, theta, dtheta = self._circle(t)
        pos = self._intended_position(t, r, theta)
        vel = np.zeros(3)
        i, j = self._axes
        vel[i] = dr * math.cos(theta) - r * math.sin(theta) * dtheta
        vel[j] = dr * math.sin(theta) + r * math.cos(theta) * dtheta
        arg = 2.0 * math.pi * self._drift_freq * t + self._drift_phase
        vel += self._drift_amp * (2.0 * math.pi * self._drift_freq * np.cos(arg)).sum(axis=1)
        return pos, vel

    def _intended_position(self, t: float, r: float, theta: float) -> Vector:
        """Circle point of radius ``r`` and phase ``theta`` plus the drift at ``t`` (m)."""
        pos = self._centre.copy()
        i, j = self._axes
        pos[i] += r * math.cos(theta)
        pos[j] += r * math.sin(theta)
        arg = 2.0 * math.pi * self._drift_freq * t + self._drift_phase
        pos += self._drift_amp * np.sin(arg).sum(axis=1)
        return pos

    def tremor(self, t: float) -> Tuple[Vector, Vector]:
        """Physiological tremor displacement (m) and velocity (m/s) at ``t``."""
        arg = 2.0 * math.pi * self._tremor_freq * t + self._tremor_phase
        vel = self._tremor_amp * (2.0 * math.pi * self._tremor_freq * np.cos(arg)).sum(axis=1)
        return self._tremor_position(arg), vel

    def _tremor_position(self, arg: Vector) -> Vector:
        return self._tremor_amp * np.sin(arg).sum(axis=1)

    def true_state(self, t: float) -> Tuple[Vector, Vector]:
        """Handle position (m) and velocity (m/s): intended motion + tremor + offset, no noise."""
        pos, vel = self.intended(t)
        tpos, tvel = self.tremor(t)
        return pos + tpos + self._offset, vel + tvel

    def noise(self, t: float) -> Vector:
        """Return the white sensor noise at ``t`` in metres (a function of seed and t)."""
        if self.config.noise_std == 0.0:
            return np.zeros(3)
        key = int(round(t * 1e6)) % (1 << 64)
        rng = np.random.default_rng([self.config.seed, 0x5e45, key & 0xFFFFFFFF, key >> 32])
        return rng.normal(0.0, self.config.noise_std, size=3)

    def sample(self, t: float) -> Vector:
        """Measured handle position (m) at ``t`` (s): true state + sensor noise (shape (3,))."""
        r, _, theta, _ = self._circle(t)         # the position terms of true_state only
        tremor = self._tremor_position(2.0 * math.pi * self._tremor_freq * t + self._tremor_phase)
        return self._intended_position(t, r, theta) + tremor + self._offset + self.noise(t)

    def sample_with_velocity(self, t: float) -> Tuple[Vector, Vector]:
        """Measured position (m) and true velocity (m/s) at ``t``."""
        pos, vel = self.true_state(t)
        return pos + self.noise(t), vel
