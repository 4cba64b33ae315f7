"""
Comparison controller of Fig. 3: finite-time backstepping with a finite-time performance funnel.

The paper compares against "finite-time control method with prescribed performance [6]" with
K1 = K2 = 2, alpha1 = alpha2 = 5, gamma1 = 4, gamma2 = 5/7, mu = 0.001, rho = 9/11, T = 1 s, and
reference [6] is not in the text we have.  No published law using exactly these names was found
(see ``docs/paper_mode.md``, section "Comparison controller"), so this is the CLOSEST standard
construction of that kind, assembled from three published ingredients:

* a finite-time performance function (FTPF) that reaches its final width exactly at the settling
  time T and stays there, as introduced by Y. Liu, X. Liu and Y. Jing, "Adaptive neural networks
  finite-time tracking control for non-strict feedback systems via prescribed performance",
  Information Sciences 468 (2018) 29-46.  Here it is the solution of the finite-time stable ODE
  h' = -c (h - mu)^gamma2 started at h(0) = gamma1 with c chosen so that h(T) = mu:
  h(t) = mu + (gamma1 - mu) (1 - t/T)^(1/(1 - gamma2)) for t < T, h = mu afterwards;
* the prescribed-performance error transformation eps = atanh(e1 / h) of C. P. Bechlioulis and
  G. A. Rovithakis, "Robust adaptive control of feedback linearizable MIMO nonlinear systems with
  prescribed performance", IEEE Trans. Automatic Control 53(9) (2008) 2090-2099;
* finite-time backstepping with fractional-power terms sig^rho(x) = sign(x) |x|^rho, rho = 9/11 a
  ratio of odd integers, as in J. Yu, P. Shi and L. Zhao, "Finite-time command filtered
  backstepping control for a class of nonlinear systems", Automatica 92 (2018) 173-180.

The search tool returned only the abstract of the Liu, Liu & Jing paper; the volume and page
numbers of the three references are given from the literature and were not checked by it.

Mapping of the printed names: gamma1 = h(0) (rad, must exceed |e1_j(0)|), gamma2 = the exponent of
the FTPF ODE, mu = h(T) (rad, final funnel half-width), T = settling time of the funnel (s),
rho = the fractional power, K1, K2 (1/s) linear gains and alpha1, alpha2 the gains of the
fractional terms of steps 1 and 2.  Two things are not printed and are chosen here: the
derivative of sig^rho is singular at 0 (rho < 1), so below |x| < ``switch`` sig^rho is replaced by
its C1 quadratic continuation (the usual singularity-free switch); and outside the funnel
(|e1_j| >= h) atanh is undefined, so e1_j / h is clipped to +-``q_max`` and each clipped sample
is counted in ``funnel_exits``.

Law (per joint j, r_j = 1 / (h (1 - q_j^2)), q = e1 / h):
  x2_virtual = x1d' + h' q - h (1 - q^2) (K1 eps + alpha1 sig^rho(eps))
  z2 = x2 - x2_virtual
  tau = M(x1) (x2_virtual' - K2 z2 - alpha2 sig^rho(z2) - r eps) + C(x1, x2) x2 + G(x1)
with x2_virtual' by the complex-step method (exact, along x1' = x2 and the reference).  With
V = |eps|^2/2 + |z2|^2/2 this gives V' = -K1|eps|^2 - alpha1 sum|eps_j|^(1+rho) - K2|z2|^2
- alpha2 sum|z2_j|^(1+rho) - z2' M^-1 f: practical finite-time convergence inside the funnel.
The disturbance f is not compensated (the method has no estimate of it).
"""

from dataclasses import dataclass
import math
from typing import Any, Mapping, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.controller import ControlStep
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.reference import Reference
from ppts_teleop.core.robot_model import RobotModel

__all__ = ['ComparisonConfig', 'FiniteTimePerformance', 'ComparisonController', 'sig_power']

# real, or complex along the complex step
Array = npt.NDArray[Any]


@dataclass(frozen=True)
class ComparisonConfig:
    """Gains and funnel of the comparison law; defaults are the paper's Fig. 3 values."""

    K1: float = 2.0
    K2: float = 2.0
    alpha1: float = 5.0
    alpha2: float = 5.0
    gamma1: float = 4.0
    gamma2: float = 5.0 / 7.0
    mu: float = 0.001
    rho: float = 9.0 / 11.0
    T: float = 1.0
    switch: float = 1e-3
    q_max: float = 1.0 - 1e-9
    complex_step: float = 1e-30

    def __post_init__(self) -> None:
        for name in ('K1', 'K2', 'alpha1', 'alpha2', 'gamma1', 'mu', 'T', 'switch',
                     'complex_step'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ConfigError(f'{name} must be a positive finite number, got {value!r}')
        if not 0.0 < self.gamma2 < 1.0:
            raise ConfigError(f'gamma2 must be in (0, 1) for finite-time decay, got {self.gamma2}')
        if not 0.0 < self.rho < 1.0:
            raise ConfigError(f'rho must be in (0, 1), got {self.rho}')
        if not self.gamma1 > self.mu:
            raise ConfigError(f'gamma1 = h(0) must exceed mu = h(T), got {self.gamma1}, {self.mu}')
        if not 0.0 < self.q_max < 1.0:
            raise ConfigError(f'q_max must be in (0, 1), got {self.q_max}')

    @classmethod
    def from_dict(cls, d: Optional[Mapping[str, Any]]) -> 'ComparisonConfig':
        """Build from a mapping of field names; unknown keys raise ConfigError."""
        d = dict(d or {})
        unknown = sorted(set(d) - set(cls.__dataclass_fields__))
        if unknown:
            raise ConfigError(f'unknown comparison parameters: {", ".join(unknown)}')
        return cls(**{k: float(v) for k, v in d.items()})


@dataclass(frozen=True)
class FiniteTimePerformance:
    """
    h(t) = mu + (gamma1 - mu) (1 - (t - t0)/T)^(1/(1-gamma2)) before t0 + T, mu after (rad).

    The solution of h' = -c (h - mu)^gamma2 with c = (gamma1 - mu)^(1-gamma2) / ((1-gamma2) T):
    h(t0) = gamma1, h(t0 + T) = mu exactly, h' continuous, h'' continuous for gamma2 >= 1/2.

    >>> h = FiniteTimePerformance(4.0, 5 / 7, 0.001, 1.0)
    >>> h.value(0.0), h.value(1.0), h.value(2.0)
    (4.0, 0.001, 0.001)
    """

    gamma1: float
    gamma2: float
    mu: float
    T: float
    t0: float = 0.0

    @property
    def exponent(self) -> float:
        """1 / (1 - gamma2)."""
        return 1.0 / (1.0 - self.gamma2)

    def _s(self, t: Any) -> Any:
        return max(0.0, 1.0 - (t - self.t0) / self.T)

    def value(self, t: Any) -> Any:
        """h(t) (rad)."""
        return self.mu + (self.gamma1 - self.mu) * self._s(t) ** self.exponent

    def d1(self, t: Any) -> Any:
        """h'(t) (rad/s)."""
        p = self.exponent
        return -(self.gamma1 - self.mu) * p / self.T * self._s(t) ** (p - 1.0)

    def d2(self, t: Any) -> Any:
        """h''(t) (rad/s^2)."""
        p = self.exponent
        return (self.gamma1 - self.mu) * p * (p - 1.0) / self.T ** 2 * self._s(t) ** (p - 2.0)

    def rate_constant(self) -> float:
        """Return c of h' = -c (h - mu)^gamma2 (rad^(1-gamma2)/s)."""
        return (self.gamma1 - self.mu) ** (1.0 - self.gamma2) / ((1.0 - self.gamma2) * self.T)


def sig_power(x: npt.ArrayLike, rho: float, switch: float) -> Array:
    """
    sign(x) |x|^rho, replaced below |x| < switch by its C1 continuation l1 x + l2 x |x|.

    l1 = (2 - rho) switch^(rho-1), l2 = (rho - 1) switch^(rho-2) match value and slope at
    |x| = switch.  Elementwise on real or complex arrays: for the complex step |x| is continued
    analytically as x sign(Re x).

    >>> round(float(sig_power(-8.0, 1 / 3, 1e-3)), 12)
    -2.0
    """
    x = np.asarray(x)
    ax = x * np.where(np.real(x) < 0.0, -1.0, 1.0)                  # |x|, analytic continuation
    big = np.real(ax) >= switch
    safe = np.where(big, ax, switch)
    outer = x * safe ** (rho - 1.0)
    l1 = (2.0 - rho) * switch ** (rho - 1.0)
    l2 = (rho - 1.0) * switch ** (rho - 2.0)
    inner = l1 * x + l2 * x * ax
    return np.where(big, outer, inner)


class ComparisonController:
    """
    Finite-time prescribed-performance backstepping (see the module text), same interface.

    ``model`` is a RobotModel (M, C, G of the plant, nominal); the disturbance is unknown.
    ``funnel_exits`` counts samples with |e1_j| >= q_max h.
    """

    def __init__(self, config: Union[ComparisonConfig, Mapping[str, Any], None] = None,
                 model: Optional[RobotModel] = None):
        if config is None:
            config = ComparisonConfig()
        elif isinstance(config, Mapping):
            config = ComparisonConfig.from_dict(config)
        if model is None:
            from ppts_teleop.core.planar_robot import planar_model
            model = planar_model()
        self.config = config
        self.model = model
        self.reset(0.0)

    def reset(self, t0: float = 0.0) -> None:
        """Restart the funnel at t0 (s)."""
        c = self.config
        self.perf = FiniteTimePerformance(c.gamma1, c.gamma2, c.mu, c.T, float(t0))
        self.funnel_exits = 0

    def applied(self, u: npt.ArrayLike) -> None:
        """Take note of the held command u (N m): this law has no predictor."""

    def _virtual(self, x1: Array, x1d: Array, dx1d: Array, h: Any,
                 dh: Any) -> Tuple[Array, Array, Array]:
        c = self.config
        q = (x1 - x1d) / h
        q = np.where(np.real(q) > c.q_max, c.q_max, np.where(np.real(q) < -c.q_max, -c.q_max, q))
        eps = 0.5 * np.log((1.0 + q) / (1.0 - q))                    # eps = atanh(e1 / h)
        gain = h * (1.0 - q * q)                                     # 1 / r
        x2v = dx1d + dh * q - gain * (c.K1 * eps + c.alpha1 * sig_power(eps, c.rho, c.switch))
        return x2v, eps, gain

    def step(self, t: float, x1: npt.ArrayLike, x2: npt.ArrayLike,
             ref: Reference) -> ControlStep:
        """Torque (N m) at t (s) from x1 (rad), x2 (rad/s) and the reference."""
        c = self.config
        x1 = np.asarray(x1, dtype=float)
        x2 = np.asarray(x2, dtype=float)
        h, dh, ddh = self.perf.value(t), self.perf.d1(t), self.perf.d2(t)
        e1 = x1 - ref.x1d
        if np.any(np.abs(e1) >= c.q_max * h):
            self.funnel_exits += 1
        x2v, eps, gain = self._virtual(x1, ref.x1d, ref.dx1d, h, dh)
        k = c.complex_step
        j = 1j * k
        x2v_c, _, _ = self._virtual(x1 + j * x2, ref.x1d + j * ref.dx1d,
                                    ref.dx1d + j * ref.ddx1d, h + j * dh, dh + j * ddh)
        dx2v = x2v_c.imag / k                                        # exact d x2_virtual / dt
        z2 = x2 - x2v
        acc = dx2v - c.K2 * z2 - c.alpha2 * sig_power(z2, c.rho, c.switch) - eps / gain
        tau = self.model.mass(x1) @ acc + self.model.nle(x1, x2)     # computed torque
        return ControlStep(tau=tau, z1=eps, e1=e1, e2=x2 - ref.dx1d, kc=h,
                           delta_kc=np.zeros_like(e1), lower=-h * np.ones_like(e1),
                           upper=h * np.ones_like(e1), rho=float('nan'), sigma=float('nan'))
