"""
Dynamic event trigger: Girard's internal variable eta on top of the static rule of eq. (10).

A. Girard, "Dynamic triggering mechanisms for event-triggered control", IEEE Trans. Automatic
Control 60(7):1992-1997, 2015, eqs. (9)-(10): with the static margin of the held command u_j

    s_j = beta_j |u_j| + gamma_j - |tau_j - u_j|          (eq. 10 of the paper fires at s_j <= 0)

each channel carries eta_j >= 0 with eta_j' = -lambda eta_j + s_j and fires when
eta_j + theta s_j <= 0. Sampled at the control instants t_k (periodic event-triggered control,
as in Heemels, Donkers & Teel, IEEE TAC 58(4), 2013), s_j held over [t_k, t_k+1):

    eta_j(t_k+1) = exp(-lambda h) eta_j(t_k) + (1 - exp(-lambda h)) / lambda * s_j(t_k+)

with s_j(t_k+) taken after the update (at an event s_j = beta_j|tau_j| + gamma_j > 0). Between
events eta_j + theta s_j > 0, so eta_j(t_k+1) >= 0 whenever theta >= (exp(lambda h) - 1)/lambda
(checked against the nominal period). eta_j is capped at eta_max_j, so every non-event sample keeps

    |tau_j - u_j| < beta_j |u_j| + gamma_j + eta_max_j / theta         (eq. 11 with gamma')

the input-error bound of the PPTS proof with gamma' = gamma + eta_max/theta (docs/trigger.md).
theta -> infinity, or eta_max = 0, gives back eq. (10).
"""
from typing import Optional

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.trigger_static import EventTrigger

__all__ = ['DynamicEventTrigger']


class DynamicEventTrigger(EventTrigger):
    """
    Girard's dynamic trigger per channel; lam (1/s), theta (s), eta_max (N m s) per channel.

    ``dt`` (s), the nominal sample period, is used to check theta >= (exp(lam dt) - 1)/lam, the
    condition for eta >= 0 in the sampled form. ``eta0`` (N m s) is eta after a reset.
    """

    def __init__(self, beta: npt.ArrayLike, gamma: npt.ArrayLike, lam: npt.ArrayLike,
                 theta: npt.ArrayLike, eta_max: npt.ArrayLike, n: Optional[int] = None,
                 dt: Optional[float] = None, eta0: npt.ArrayLike = 0.0,
                 refresh_all: bool = True) -> None:
        lam, theta, eta_max, eta0 = (np.atleast_1d(np.asarray(v, dtype=float))
                                     for v in (lam, theta, eta_max, eta0))
        if not (np.all(np.isfinite(lam)) and np.all(lam > 0) and np.all(np.isfinite(theta))
                and np.all(theta > 0) and np.all(np.isfinite(eta_max)) and np.all(eta_max >= 0)
                and np.all(eta0 >= 0) and np.all(eta0 <= eta_max)):
            raise ConfigError('dynamic trigger needs lambda > 0, theta > 0, finite eta_max >= 0 '
                              'and 0 <= eta0 <= eta_max')
        if dt is not None and np.any(theta < np.expm1(lam * dt) / lam):
            raise ConfigError(f'dynamic trigger needs theta >= (exp(lambda dt) - 1)/lambda = '
                              f'{np.max(np.expm1(lam * dt) / lam):.4g} s at dt = {dt} s '
                              '(else eta can turn negative between events)')
        self._dyn0 = (lam, theta, eta_max, eta0)
        self.refresh_all = bool(refresh_all)
        if n is None and max(v.size for v in self._dyn0) > 1:
            n = max(v.size for v in self._dyn0)
        super().__init__(beta, gamma, n=n)

    def _size(self, n: int) -> None:
        super()._size(n)
        try:
            self.lam, self.theta, self.eta_max, self._eta0 = (
                np.broadcast_to(v, (self.n,)).copy() for v in self._dyn0)
        except ValueError:
            raise ConfigError(f'lambda/theta/eta_max do not fit {self.n} channels') from None

    def reset(self) -> None:
        """Forget the held command, the event history and eta (back to eta0)."""
        super().reset()
        self.eta = self._eta0.copy()
        self.eta_clips = 0        # samples on which eta would have gone below 0 (jitter on h)
        self._t_last: Optional[float] = None

    @property
    def gap_gamma(self) -> np.ndarray:
        """Return gamma' = gamma + eta_max/theta (N m) of |tau - u| < beta|u| + gamma'."""
        return self.gamma + self.eta_max / self.theta

    def _fires(self, t: float, tau: np.ndarray) -> np.ndarray:
        if self._t_last is not None:
            self._integrate(float(t) - self._t_last)
        return self.eta + self.theta * self.margin(tau) <= 0.0  # Girard (2015), eq. (10)

    def _held(self, t: float, tau: np.ndarray) -> None:
        """Keep the margin of the command now held: it drives eta until the next sample."""
        self._t_last = float(t)
        self._pending = self.margin(tau)

    def _integrate(self, h: float) -> None:
        """Advance eta over a hold of h (s), margin held (Girard's eq. 9, exact for a ZOH)."""
        a = np.exp(-self.lam * h)
        eta = a * self.eta - np.expm1(-self.lam * h) / self.lam * self._pending
        if np.any(eta < 0.0):
            self.eta_clips += 1
        self.eta = np.clip(eta, 0.0, self.eta_max)
