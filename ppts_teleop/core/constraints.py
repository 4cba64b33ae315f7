"""
Time-varying output constraints: exponential decays and the bias transformation (Remark 7).

A constraint lower_j(t) < e1_j < upper_j(t) on the tracking error is mapped to a symmetric one on
z1 = e1 + delta_kc: |z1_j| < kc_j with kc_j = (upper_j - lower_j)/2 and
delta_kc_j = -(upper_j + lower_j)/2.  The EBLF then keeps |z1| < kc (Euclidean norm).
For exponential kc and delta_kc the bounds are evaluated by a compiled kernel and delta_kc on
floats, each joint's decay as the kernel computes it (``compiled``, default: see
``core.numerics``); the NumPy expressions are the reference.
"""

from dataclasses import dataclass
import math
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.numerics import kernel, use_compiled

__all__ = ['ExpDecay', 'BiasTransformation', 'decay_triple', 'decay_triples']

Vector = np.ndarray                        # one value per joint
Pair = Tuple[np.ndarray, np.ndarray]       # (lower, upper) or similar
Quad = Tuple[float, float, float, float]   # a value and its first three derivatives
Triple = Tuple[float, float, float]        # (amplitude, rate, floor) of an ExpDecay


@dataclass(frozen=True)
class ExpDecay:
    """
    f(t) = amplitude * exp(-rate * t) + floor, with its first three time derivatives.

    Units: those of the constrained quantity (rad for joint errors); rate in 1/s.
    """

    amplitude: float
    rate: float
    floor: float

    def __post_init__(self) -> None:
        for name in ('amplitude', 'rate', 'floor'):
            if not math.isfinite(getattr(self, name)):
                raise ConfigError(f'ExpDecay.{name} must be finite, got {getattr(self, name)!r}')
        if self.rate < 0.0:
            raise ConfigError(f'ExpDecay.rate must be >= 0, got {self.rate!r}')

    @classmethod
    def from_any(cls, spec: Any) -> 'ExpDecay':
        """Build from an ExpDecay, a dict {amplitude, rate, floor} or a 3-sequence."""
        if isinstance(spec, cls):
            return spec
        if isinstance(spec, dict):
            try:
                return cls(float(spec['amplitude']), float(spec['rate']), float(spec['floor']))
            except KeyError as exc:
                raise ConfigError(f'ExpDecay needs amplitude, rate, floor; no {exc}') from None
        try:
            amplitude, rate, floor = spec
        except (TypeError, ValueError):
            raise ConfigError(f'cannot read an ExpDecay from {spec!r}') from None
        return cls(float(amplitude), float(rate), float(floor))

    def value(self, t: float) -> float:
        """Return f(t)."""
        return self.amplitude * math.exp(-self.rate * t) + self.floor

    def d1(self, t: float) -> float:
        """Return df/dt (per s)."""
        return -self.rate * self.amplitude * math.exp(-self.rate * t)

    def d2(self, t: float) -> float:
        """Return d2f/dt2 (per s^2)."""
        return self.rate ** 2 * self.amplitude * math.exp(-self.rate * t)

    def d3(self, t: float) -> float:
        """Return d3f/dt3 (per s^3)."""
        return -self.rate ** 3 * self.amplitude * math.exp(-self.rate * t)

    def all(self, t: float) -> Quad:  # noqa: A003 (the values of all orders at once)
        """Return (f, f', f'', f''') at t, sharing one exponential."""
        e = self.amplitude * math.exp(-self.rate * t)
        r = self.rate
        return e + self.floor, -r * e, r * r * e, -r * r * r * e


def decay_triple(spec: Any, name: str) -> Triple:
    """Return (amplitude, rate, floor) of an ExpDecay spec (see ExpDecay.from_any), checked."""
    try:
        decay = ExpDecay.from_any(spec)
    except ConfigError as exc:
        raise ConfigError(f'{name}: {exc}') from None
    return decay.amplitude, decay.rate, decay.floor


def decay_triples(spec: Any, name: str, copies: int = 1) -> Tuple[Triple, ...]:
    """
    Return the per-joint triples of ``spec``: one ExpDecay spec, or a sequence of them.

    One spec (an ExpDecay, a dict or three numbers) stands for ``copies`` joints.
    """
    if isinstance(spec, (dict, ExpDecay)) or (
            len(spec) == 3 and not any(hasattr(x, '__len__') for x in spec)):
        spec = [spec] * copies
    return tuple(decay_triple(s, name) for s in spec)


class _Combo:
    """Linear combination sum_i c_i f_i(t) of ExpDecay-like functions (value, d1, d2, d3)."""

    def __init__(self, terms):
        self._terms = tuple(terms)

    def value(self, t):
        return sum(c * f.value(t) for c, f in self._terms)

    def d1(self, t):
        return sum(c * f.d1(t) for c, f in self._terms)

    def d2(self, t):
        return sum(c * f.d2(t) for c, f in self._terms)

    def d3(self, t):
        return sum(c * f.d3(t) for c, f in self._terms)


class BiasTransformation:
    """
    Bias state transformation of Remark 7: asymmetric bounds on e1 -> symmetric kc on z1.

    Build with :meth:`from_kc_delta` (the paper's form: one kc(t), one delta_kc_j(t) per joint,
    bounds -kc - delta_kc_j < e1_j < kc - delta_kc_j) or :meth:`from_bounds` (user bounds per
    joint; kc is the smallest half-width, so |z1| < kc implies every user bound; the paper's
    Remark 7 takes the largest, which would not).  Units: rad for joint errors.
    """

    def __init__(self, kc: Any, delta_kc: Sequence[Any], lower: Optional[Sequence[Any]] = None,
                 upper: Optional[Sequence[Any]] = None, compiled: Optional[bool] = None):
        self._kc = kc
        self._delta = tuple(delta_kc)
        self.n = len(self._delta)
        if self.n == 0:
            raise ConfigError('BiasTransformation needs at least one joint')
        self._lower = None if lower is None else tuple(lower)
        self._upper = None if upper is None else tuple(upper)
        self._exp = (isinstance(kc, ExpDecay)
                     and all(isinstance(d, ExpDecay) for d in self._delta))
        if self._exp:
            self._amp = np.array([d.amplitude for d in self._delta])
            self._rate = np.array([d.rate for d in self._delta])
            self._floor = np.array([d.floor for d in self._delta])
            self._one_rate = bool(np.all(self._rate == self._rate[0]))
            self._kc3 = np.array([kc.amplitude, kc.rate, kc.floor])
        self.compiled = self._exp and lower is None and use_compiled(compiled)
        if kc.value(0.0) <= 0.0:
            raise ConfigError(f'kc(0) must be positive, got {kc.value(0.0)!r}')

    @classmethod
    def from_kc_delta(cls, kc: Any, delta_kc: Sequence[Any],
                      compiled: Optional[bool] = None) -> 'BiasTransformation':
        """Build the paper's form: kc an ExpDecay, delta_kc a list of ExpDecay (one per joint)."""
        kc = ExpDecay.from_any(kc)
        delta = [ExpDecay.from_any(d) for d in delta_kc]
        if kc.floor <= 0.0:
            raise ConfigError(f'kc floor must be > 0 (the EBLF needs kc > 0), got {kc.floor!r}')
        return cls(kc, delta, compiled=compiled)

    @classmethod
    def from_bounds(cls, lower_fns: Sequence[Any],
                    upper_fns: Sequence[Any]) -> 'BiasTransformation':
        """User bounds lower_j(t) < e1_j < upper_j(t) (objects with value/d1/d2/d3)."""
        if len(lower_fns) != len(upper_fns):
            raise ConfigError('lower and upper bounds need the same number of joints')
        for j, (lo, up) in enumerate(zip(lower_fns, upper_fns)):
            if not up.value(0.0) > lo.value(0.0):
                raise ConfigError(f'joint {j}: upper bound must exceed lower bound at t=0')
        half = [_Combo([(0.5, up), (-0.5, lo)]) for lo, up in zip(lower_fns, upper_fns)]
        delta = [_Combo([(-0.5, up), (-0.5, lo)]) for lo, up in zip(lower_fns, upper_fns)]
        kc = _MinOf(half)
        return cls(kc, delta, lower_fns, upper_fns)

    # kc(t) and its derivatives (rad, rad/s, rad/s^2, rad/s^3)
    def kc(self, t: float) -> float:
        """Evaluate kc at t (rad)."""
        return self._kc.value(t)

    def kc_d1(self, t: float) -> float:
        """Return dkc/dt."""
        return self._kc.d1(t)

    def kc_d2(self, t: float) -> float:
        """Return d2kc/dt2."""
        return self._kc.d2(t)

    def kc_d3(self, t: float) -> float:
        """Return d3kc/dt3."""
        return self._kc.d3(t)

    def kc_all(self, t: float) -> Tuple[float, float, float]:
        """Return (kc, kc', kc'') at t."""
        if self._exp:
            return self._kc.all(t)[:3]
        return self._kc.value(t), self._kc.d1(t), self._kc.d2(t)

    def delta_kc(self, t: float) -> Vector:
        """Evaluate delta_kc per joint at t (rad), numpy array."""
        if self._exp and not self.compiled:
            return self._amp * np.exp(-self._rate * t) + self._floor
        return np.array(self.delta_kc_values(t))

    def delta_kc_values(self, t: float) -> List[float]:
        """
        Return :meth:`delta_kc` as a list of floats.

        On the compiled path each joint's ``value(t)``: amp exp(-rate t) + floor on floats, the
        arithmetic of the kernels (the same bits; test_numerics checks it against
        ``_exp_bounds``), without a kernel call and an array.
        """
        if self._exp and not self.compiled:
            return self.delta_kc(t).tolist()      # the NumPy reference
        return [d.value(t) for d in self._delta]

    def delta_kc_d1(self, t: float) -> Vector:
        """Return d delta_kc / dt per joint."""
        if self._exp:
            return -self._rate * self._amp * np.exp(-self._rate * t)
        return np.array([d.d1(t) for d in self._delta])

    def delta_kc_d2(self, t: float) -> Vector:
        """Return d2 delta_kc / dt2 per joint."""
        if self._exp:
            return self._rate ** 2 * self._amp * np.exp(-self._rate * t)
        return np.array([d.d2(t) for d in self._delta])

    def delta_kc_d3(self, t: float) -> Vector:
        """Return d3 delta_kc / dt3 per joint."""
        if self._exp:
            return -self._rate ** 3 * self._amp * np.exp(-self._rate * t)
        return np.array([d.d3(t) for d in self._delta])

    def delta_all(self, t: float) -> Tuple[Vector, Vector, Vector]:
        """Return (delta_kc, delta_kc', delta_kc'') per joint at t."""
        if self._exp:
            if self._one_rate:
                e = self._amp * math.exp(-self._rate[0] * t)
            else:
                e = self._amp * np.exp(-self._rate * t)
            return e + self._floor, -self._rate * e, self._rate ** 2 * e
        return self.delta_kc(t), self.delta_kc_d1(t), self.delta_kc_d2(t)

    def bounds(self, t: float) -> Pair:
        """Return (lower, upper) per joint on e1 (rad): user bounds, or -kc - delta, kc - delta."""
        if self._lower is not None and self._upper is not None:
            return (np.array([f.value(t) for f in self._lower]),
                    np.array([f.value(t) for f in self._upper]))
        if self.compiled:
            lower, upper = _exp_bounds(np.array((float(t),)), self._kc3, self._amp, self._rate,
                                       self._floor)
            return lower[0], upper[0]
        kc = self.kc(t)
        d = self.delta_kc(t)
        return -kc - d, kc - d

    def bounds_many(self, ts: npt.ArrayLike) -> Pair:
        """Return (lower, upper) of shape (len(ts), n) for an array of times ts (s)."""
        ts = np.asarray(ts, dtype=float)
        if self.compiled:
            return _exp_bounds(np.ascontiguousarray(ts).reshape(-1), self._kc3, self._amp,
                               self._rate, self._floor)
        if self._lower is None and self._exp:
            kc = self._kc.amplitude * np.exp(-self._kc.rate * ts) + self._kc.floor
            d = self._amp * np.exp(-np.outer(ts, self._rate)) + self._floor
            return -kc[:, None] - d, kc[:, None] - d
        pairs = [self.bounds(t) for t in ts]
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])

    def delta_many(self, ts: npt.ArrayLike) -> np.ndarray:
        """Return delta_kc of shape (len(ts), n) for an array of times ts (s)."""
        ts = np.asarray(ts, dtype=float)
        if self._exp:
            return self._amp * np.exp(-np.outer(ts, self._rate)) + self._floor
        return np.array([self.delta_kc(t) for t in ts])

    def z1(self, t: float, e1: npt.ArrayLike) -> Vector:
        """Return z1 = e1 + delta_kc (bias transformation, Step 1)."""
        return np.asarray(e1, dtype=float) + self.delta_kc(t)

    def e1(self, t: float, z1: npt.ArrayLike) -> Vector:
        """Inverse map e1 = z1 - delta_kc."""
        return np.asarray(z1, dtype=float) - self.delta_kc(t)


class _MinOf:
    """Pointwise minimum of functions; derivatives are those of the active one."""

    def __init__(self, fns):
        self._fns = tuple(fns)

    def _arg(self, t):
        vals = [f.value(t) for f in self._fns]
        return self._fns[int(np.argmin(vals))]

    def value(self, t):
        return min(f.value(t) for f in self._fns)

    def d1(self, t):
        return self._arg(t).d1(t)

    def d2(self, t):
        return self._arg(t).d2(t)

    def d3(self, t):
        return self._arg(t).d3(t)


@kernel
def _exp_bounds(ts, kc3, amp, rate, floor):
    """
    (lower, upper) = (-kc - delta_kc, kc - delta_kc) at times ts (reference: bounds_many).

    kc3 = (amplitude, rate, floor) of kc; amp, rate, floor those of delta_kc per joint.
    """
    n, m = ts.shape[0], amp.shape[0]
    lower = np.empty((n, m))
    upper = np.empty((n, m))
    for i in range(n):
        kc = kc3[0] * math.exp(-kc3[1] * ts[i]) + kc3[2]
        for j in range(m):
            d = amp[j] * math.exp(-rate[j] * ts[i]) + floor[j]
            lower[i, j] = -kc - d
            upper[i, j] = kc - d
    return lower, upper
