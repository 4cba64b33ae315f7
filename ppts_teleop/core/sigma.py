"""
The piecewise exponential function sigma(t) of eq. (2) and the PPTS design rule of Theorem 1.

Theorem 1: if V' <= -(a + |sigma'|/sigma) V + b/sigma + c with a > alpha, b > c, then
V(t_T) <= b/alpha and V stays below b/alpha afterwards.  With V >= |z1|^2/2 this bounds
|z1| <= eps = sqrt(2 b / alpha) from t_T = t0 + T on.
"""

from dataclasses import dataclass
import math
from typing import Any, Optional, Tuple

import numpy as np

from ppts_teleop.core.errors import ConfigError

__all__ = ['Sigma', 'PPTSDesign', 'damped_reciprocal', 'comparison_solution', 'LN2']

LN2 = math.log(2.0)


def damped_reciprocal(x: Any, iota: float) -> Any:
    """
    Return x / (x*x + iota*iota), the damped reciprocal of Remark 5 (1/x for |x| >> iota).

    Works on floats and numpy arrays; ``iota`` > 0 keeps it finite at x = 0.
    """
    return x / (x * x + iota * iota)


@dataclass(frozen=True)
class Sigma:
    """
    sigma(t) of eq. (2): exp(alpha (t_T - t)) - 1 before t_T, exp(alpha (t - t_T)) after.

    T (s) is the settling time, alpha (1/s) in (0, ln2/T], t0 (s) the initial time.
    """

    T: float
    alpha: float
    t0: float = 0.0

    def __post_init__(self) -> None:
        if not (self.T > 0.0 and math.isfinite(self.T)):
            raise ConfigError(f'settling time T must be positive and finite, got {self.T!r}')
        if not (0.0 < self.alpha <= LN2 / self.T * (1.0 + 1e-12)):
            raise ConfigError(
                f'alpha must be in (0, ln2/T] = (0, {LN2 / self.T:.6g}], got {self.alpha!r}')

    @property
    def t_T(self) -> float:
        """Return the settling instant t0 + T (s)."""
        return self.t0 + self.T

    def value(self, t: float) -> float:
        """Return sigma(t) (dimensionless), eq. (2)."""
        t_T = self.t0 + self.T
        if t < t_T:
            return math.exp(self.alpha * (t_T - t)) - 1.0  # eq. (2), t in [t0, t_T)
        return math.exp(self.alpha * (t - t_T))  # eq. (2), t >= t_T

    def rate(self, t: float) -> float:
        """Return d sigma / dt (1/s); the right derivative at t_T (Remark 3)."""
        t_T = self.t0 + self.T
        if t < t_T:
            return -self.alpha * math.exp(self.alpha * (t_T - t))
        return self.alpha * math.exp(self.alpha * (t - t_T))

    def rho(self, t: float, a: float, iota_sigma: float = 0.0) -> float:
        """Return rho = a + |sigma'| / sigma (1/s); iota_sigma > 0: damped (Remark 5)."""
        s = self.value(t)
        if iota_sigma > 0.0:
            return a + abs(self.rate(t)) * damped_reciprocal(s, iota_sigma)
        return a + abs(self.rate(t)) / s


@dataclass(frozen=True)
class PPTSDesign:
    """
    Theorem 1 design: settling time T (s), radius eps on |z1|, gain a (1/s), alpha (1/s), b.

    Build with :meth:`from_spec`; b = alpha eps^2 / 2 so that sqrt(2 b / alpha) = eps.
    """

    T: float
    eps: float
    a: float
    alpha: float
    b: float

    @classmethod
    def from_spec(cls, T: float, eps: float, a: float,
                  alpha: Optional[float] = None) -> 'PPTSDesign':
        """
        Design from the user's T (s) and eps (|z1| radius); alpha defaults to ln2/T.

        >>> d = PPTSDesign.from_spec(1.0, 0.028, 5.0)
        >>> round(d.alpha, 6), round(d.b, 9)
        (0.693147, 0.000271719)
        """
        if not (isinstance(T, (int, float)) and math.isfinite(T) and T > 0.0):
            raise ConfigError(f'T must be a positive finite time (s), got {T!r}')
        if not (isinstance(eps, (int, float)) and math.isfinite(eps) and eps > 0.0):
            raise ConfigError(f'eps must be a positive finite radius, got {eps!r}')
        alpha = LN2 / T if alpha is None else float(alpha)
        if not (0.0 < alpha <= LN2 / T * (1.0 + 1e-12)):
            raise ConfigError(f'alpha must be in (0, ln2/T] = (0, {LN2 / T:.6g}], got {alpha!r}')
        if not (math.isfinite(a) and a > alpha):
            raise ConfigError(f'Theorem 1 needs a > alpha = {alpha:.6g}, got a = {a!r}')
        b = alpha * eps * eps / 2.0  # Theorem 1: Omega = {V <= b/alpha}, eps = sqrt(2b/alpha)
        return cls(float(T), float(eps), float(a), alpha, b)

    def sigma(self, t0: float = 0.0) -> Sigma:
        """Return the function sigma of this design started at t0 (s)."""
        return Sigma(self.T, self.alpha, t0)

    def rho(self, t: float, iota_sigma: float = 0.0, t0: float = 0.0) -> float:
        """Evaluate rho = a + |sigma'| * damped_reciprocal(sigma, iota_sigma) at t (1/s)."""
        return self.sigma(t0).rho(t, self.a, iota_sigma)

    @property
    def bound(self) -> float:
        """Return b / alpha, the level of V that Theorem 1 guarantees from t_T on."""
        return self.b / self.alpha


def comparison_solution(design: PPTSDesign, V0: float, c: float = 0.0, iota_sigma: float = 0.0,
                        t_end: Optional[float] = None, dt: float = 1e-5,
                        t0: float = 0.0) -> Tuple[np.ndarray, np.ndarray]:
    """
    Integrate the comparison system V' = -rho V + b/sigma + c (for tests and docs).

    Exact exponential integrator for the linear ODE with rho, b/sigma and c frozen at each step's
    midpoint (stable across the singularity of 1/sigma at t_T).  Returns (t, V) arrays.  With
    iota_sigma > 0, rho and 1/sigma use the damped reciprocal.
    """
    sig = design.sigma(t0)
    t_end = sig.t_T + 1.0 if t_end is None else t_end
    n = int(round((t_end - t0) / dt))
    ts = t0 + dt * np.arange(n + 1)
    V = np.empty(n + 1)
    V[0] = V0
    for k in range(n):
        tm = ts[k] + 0.5 * dt
        s = sig.value(tm)
        inv = damped_reciprocal(s, iota_sigma) if iota_sigma > 0.0 else 1.0 / s
        p = design.a + abs(sig.rate(tm)) * inv
        q = design.b * inv + c
        decay = math.exp(-p * dt)
        V[k + 1] = V[k] * decay + q / p * (1.0 - decay)
    return ts, V
