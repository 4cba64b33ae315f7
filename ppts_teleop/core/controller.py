"""
What every control law shares: its output :class:`ControlStep` and the :class:`Controller` face.

The practical law (``controller_practical``), the printed law (``controller_paper``) and the
comparison law (``comparison``) all satisfy :class:`Controller`; the closed loop
(``simulator.simulate``), the remote's loop and ``paper_results`` take any of them.
"""

from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.reference import Reference

__all__ = ['ControlStep', 'Controller', 'make_control_step']


@dataclass(frozen=True, slots=True)
class ControlStep:
    """
    One controller output: tau (N m) and the signals it was computed from.

    z1, e1 (rad), e2 (rad/s) vectors; kc (rad) scalar; delta_kc, lower, upper (rad) vectors;
    rho (1/s) and sigma scalars.  ``extra`` holds controller-specific diagnostics.
    """

    tau: np.ndarray
    z1: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    kc: float
    delta_kc: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    rho: float
    sigma: float
    extra: Optional[Dict[str, Any]] = field(default=None)


@runtime_checkable
class Controller(Protocol):
    """
    A sampled control law: ``reset`` once, then ``step`` and ``applied`` once per period.

    ``step(t, x1, x2, ref)`` returns the torque for time t (s) from joint angles x1 (rad) and
    velocities x2 (rad/s) against the reference sample ``ref``; ``applied(u)`` tells the law
    the command u (N m) actually held after the event trigger (a law with a predictor uses it,
    the others ignore it).
    """

    def reset(self, t0: float = 0.0) -> None:
        """Start the law's clock at t0 (s) and clear its adaptive states."""

    def step(self, t: float, x1: npt.ArrayLike, x2: npt.ArrayLike,
             ref: Reference) -> ControlStep:
        """Return the ControlStep (tau in N m) at time t (s)."""

    def applied(self, u: npt.ArrayLike) -> None:
        """Take note of the command u (N m) held after the trigger."""


# ControlStep built without its dataclass __init__ (half the cost; the compiled step's budget
# is a few microseconds): object.__new__ and the slot setters, in field order.
(_set_tau, _set_z1, _set_e1, _set_e2, _set_kc, _set_delta, _set_lower, _set_upper, _set_rho,
 _set_sigma, _set_extra) = (ControlStep.__dict__[name].__set__ for name in ControlStep.__slots__)


def make_control_step(tau: np.ndarray, z1: np.ndarray, e1: np.ndarray, e2: np.ndarray,
                      kc: float, delta_kc: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                      rho: float, sigma: float,
                      extra: Optional[Dict[str, Any]]) -> ControlStep:
    """Return ControlStep(tau, ..., extra), the same frozen object its __init__ makes."""
    step = object.__new__(ControlStep)
    _set_tau(step, tau)
    _set_z1(step, z1)
    _set_e1(step, e1)
    _set_e2(step, e2)
    _set_kc(step, kc)
    _set_delta(step, delta_kc)
    _set_lower(step, lower)
    _set_upper(step, upper)
    _set_rho(step, rho)
    _set_sigma(step, sigma)
    _set_extra(step, extra)
    return step
