"""
The trigger choice of the remote: ``periodic``, ``static`` (eq. 10) or ``dynamic`` (Girard).

``periodic`` sends every sample (eq. 10 with beta = gamma = 0: |tau - u| >= 0 always holds);
``static`` is the paper's relative threshold (:class:`EventTrigger`, eqs. 9-11); ``dynamic`` adds
Girard's internal variable (:class:`DynamicEventTrigger`), which keeps eq. (11) with
gamma' = gamma + eta_max/theta. docs/trigger.md gives the argument and the measurements.
"""
from typing import Optional

import numpy.typing as npt

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.trigger_dynamic import DynamicEventTrigger
from ppts_teleop.core.trigger_static import EventTrigger

__all__ = ['EventTrigger', 'DynamicEventTrigger', 'TRIGGER_KINDS', 'make_trigger']

TRIGGER_KINDS = ('periodic', 'static', 'dynamic')


def make_trigger(kind: str, beta: npt.ArrayLike, gamma: npt.ArrayLike,
                 lam: Optional[npt.ArrayLike] = None, theta: Optional[npt.ArrayLike] = None,
                 eta_max: Optional[npt.ArrayLike] = None, n: Optional[int] = None,
                 dt: Optional[float] = None) -> EventTrigger:
    """
    Build the trigger ``kind`` (one of TRIGGER_KINDS).

    beta, gamma (N m) of eq. 10; lam (1/s), theta (s), eta_max (N m s) of the dynamic rule
    (used by ``dynamic`` only); dt (s) the nominal sample period; n the channel count.
    """
    if kind == 'periodic':
        return EventTrigger(0.0, 0.0, n=n)
    if kind == 'static':
        return EventTrigger(beta, gamma, n=n)
    if kind == 'dynamic':
        if lam is None or theta is None or eta_max is None:
            raise ConfigError('trigger dynamic needs lambda, theta and eta_max')
        return DynamicEventTrigger(beta, gamma, lam, theta, eta_max, n=n, dt=dt)
    raise ConfigError(f'trigger must be one of {TRIGGER_KINDS}, got {kind!r}')
