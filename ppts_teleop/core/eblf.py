"""The exponential-type barrier Lyapunov function (EBLF) of eq. (13) and its gain xi1 (eq. 14)."""

import math
from typing import Tuple

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.errors import DomainError

__all__ = ['eblf', 'xi1']


def _ratio(z1: npt.ArrayLike, kc: float) -> Tuple[float, float]:
    zz = float(np.dot(z1, z1))
    gap = kc * kc - zz
    if not gap > 0.0:
        raise DomainError(f'|z1| = {math.sqrt(zz):.6g} is not inside the barrier kc = {kc:.6g}')
    return zz, gap


def eblf(z1: npt.ArrayLike, kc: float) -> float:
    """V_E = kc^2/2 (exp(z1'z1 / (kc^2 - z1'z1)) - 1), eq. (13); DomainError if |z1| >= kc."""
    zz, gap = _ratio(z1, kc)
    return 0.5 * kc * kc * math.expm1(zz / gap)  # eq. (13)


def xi1(z1: npt.ArrayLike, kc: float) -> float:
    """xi1 = kc^4 exp(z1'z1 / (kc^2 - z1'z1)) / (kc^2 - z1'z1)^2, eq. (14); >= 1, = 1 at z1 = 0."""
    zz, gap = _ratio(z1, kc)
    return kc ** 4 * math.exp(zz / gap) / (gap * gap)  # eq. (14)
