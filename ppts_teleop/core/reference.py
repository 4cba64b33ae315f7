"""Desired joint trajectory sample: position, velocity and acceleration."""

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ['Reference']


@dataclass(frozen=True)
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
