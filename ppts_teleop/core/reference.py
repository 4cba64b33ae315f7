"""Desired joint trajectory sample: position, velocity and acceleration."""

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ['make_reference', 'Reference']


@dataclass(frozen=True, slots=True)
class Reference:
    """x1d (rad), dx1d (rad/s), ddx1d (rad/s^2) as numpy arrays of one length."""

    x1d: np.ndarray
    dx1d: np.ndarray
    ddx1d: np.ndarray

    @classmethod
    def hold(cls, x1d: npt.ArrayLike) -> 'Reference':
        """Return a constant reference at x1d with zero velocity and acceleration."""
        x = np.asarray(x1d, dtype=float)
        return cls(x.copy(), np.zeros_like(x), np.zeros_like(x))


# Reference built without its dataclass __init__ (one per control period in the loops):
# object.__new__ and the slot setters, in field order.
_set_x1d, _set_dx1d, _set_ddx1d = (Reference.__dict__[name].__set__
                                   for name in Reference.__slots__)


def make_reference(x1d: np.ndarray, dx1d: np.ndarray, ddx1d: np.ndarray) -> Reference:
    """Return Reference(x1d, dx1d, ddx1d), the same frozen object its __init__ makes."""
    ref = object.__new__(Reference)
    _set_x1d(ref, x1d)
    _set_dx1d(ref, dx1d)
    _set_ddx1d(ref, ddx1d)
    return ref
