"""
The 2-DoF planar robot, trajectory, disturbance, constraints and initial states of Section IV.A.

Eq. (42): M(x1) x2' + C(x1, x2) x2 + G(x1) + f(t) = u with m1 = m2 = 2 kg, l1 = l2 = 2 m,
g = 9.8 m/s^2 (point masses at the link ends, gravity in the plane of motion).
"""

import math
from typing import List, Tuple

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.constraints import BiasTransformation, ExpDecay
from ppts_teleop.core.reference import make_reference, Reference
from ppts_teleop.core.robot_model import RobotModel, urdf_path

__all__ = ['M1', 'M2', 'L1', 'L2', 'G', 'planar_model', 'closed_form', 'paper_reference',
           'paper_x1d', 'PaperDisturbance', 'paper_constraint', 'fig3_constraint',
           'teleop_constraint',
           'X1_0', 'X2_0', 'X1_0_FIG3']

Vector = npt.NDArray[np.float64]

M1 = 2.0  # kg
M2 = 2.0  # kg
L1 = 2.0  # m
L2 = 2.0  # m
G = 9.8   # m/s^2

X1_0 = np.array([3.0, -2.0])       # rad, Section IV.A
X2_0 = np.array([1.0, -1.0])       # rad/s
X1_0_FIG3 = np.array([2.0, -1.0])  # rad, comparison of Fig. 3


def planar_model() -> RobotModel:
    """Return the RobotModel of ``planar_2dof.urdf``, gravity -g along base y (in the plane)."""
    return RobotModel.from_urdf(urdf_path('planar_2dof'), gravity=[0.0, -G, 0.0])


def closed_form(q: npt.ArrayLike, v: npt.ArrayLike) -> Tuple[Vector, Vector, Vector]:
    """(M, C, G) of eq. (42) at joint angles q (rad) and velocities v (rad/s)."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    h = L1 * L2 * M2
    m11 = L1 * L1 * (M1 + M2) + L2 * L2 * M2 + 2.0 * h * c2  # eq. (42) M11
    m12 = L2 * L2 * M2 + h * c2                               # eq. (42) M12 = M21
    m22 = L2 * L2 * M2                                        # eq. (42) M22
    M = np.array([[m11, m12], [m12, m22]])
    C = np.array([[-h * s2 * v[1], -h * s2 * (v[0] + v[1])],  # eq. (42) C11, C12
                  [h * s2 * v[0], 0.0]])                      # eq. (42) C21, C22
    g1 = (M1 + M2) * L1 * G * math.cos(q[0]) + M2 * L2 * G * math.cos(q[0] + q[1])
    g2 = M2 * L2 * G * math.cos(q[0] + q[1])
    return M, C, np.array([g1, g2])


def paper_reference(t: float) -> Reference:
    """x1d = [3 sin(2t + pi/2) - 2, 2 sin(2t + pi/2) - 1.2] rad with its first two derivatives."""
    ph = 2.0 * t + _HALF_PI
    s, c = _sin(ph), _cos(ph)
    v = _array((3.0 * s - 2.0, 2.0 * s - 1.2, 6.0 * c, 4.0 * c, -12.0 * s, -8.0 * s))
    return make_reference(v[0:2], v[2:4], v[4:6])   # one allocation (the closed loop's hot path)


_HALF_PI = math.pi / 2
_sin, _cos, _array = math.sin, math.cos, np.array   # paper_reference runs once per period


def paper_x1d(ts: npt.ArrayLike) -> Vector:
    """Vectorised x1d at an array of times ts (s): shape (len(ts), 2) (for the simulator)."""
    ph = 2.0 * np.asarray(ts, dtype=float)[:, None] + math.pi / 2
    return np.array([3.0, 2.0]) * np.sin(ph) + np.array([-2.0, -1.2])


class PaperDisturbance:
    """
    f(t) = [10 sin 8t + w1, 10 sin 10t + w2] N m with w_j ~ N(5, 10).

    N(5, 10) is read as mean 5, VARIANCE 10 (standard deviation sqrt(10) = 3.16 N m), the usual
    N(mu, sigma^2) notation.  The random part is held for ``hold`` seconds (1 ms) and is a
    deterministic function of the seed and the hold index, whatever order it is queried in.
    """

    def __init__(self, seed: int = 0, mean: float = 5.0, variance: float = 10.0,
                 hold: float = 1e-3, amplitude: float = 10.0):
        self.seed = seed
        self.mean = float(mean)
        self.std = math.sqrt(float(variance))
        self.hold = float(hold)
        self.amplitude = float(amplitude)
        self._rng = np.random.default_rng(seed)
        self._w = np.empty((0, 2))
        self._wl: List[List[float]] = []
        self._n = 0
        self._amp2 = np.array([self.amplitude, self.amplitude])
        self._freq2 = np.array([8.0, 10.0])

    def _block(self, k: int) -> Vector:
        while k >= len(self._w):
            more = self._rng.normal(self.mean, self.std, size=(max(4096, len(self._w)), 2))
            self._w = np.vstack([self._w, more])
        self._wl = self._w.tolist()
        self._n = len(self._wl)
        return self._w[k]

    def __call__(self, t: float) -> Vector:
        """Return f(t) (N m) as a numpy array."""
        return np.array(self.pair(t))

    def sinusoid_noise(self, t_end: float) -> Tuple[Vector, Vector, float, Vector]:
        """
        Return (amplitude, frequency, hold, noise table) of f up to t_end (s), for the kernel.

        f_j(t) = amplitude_j sin(frequency_j t) + table[k, j] with k = int(t / hold + 1e-9).
        """
        k = int(t_end / self.hold + 1e-9) + 1
        if k >= self._n:
            self._block(k)
        return self._amp2, self._freq2, self.hold, self._w

    def pair(self, t: float) -> Tuple[float, float]:
        """Return f(t) (N m) as a tuple of two floats (fast path of the plant)."""
        k = int(t / self.hold + 1e-9) if t > 0.0 else 0
        if k >= self._n:
            self._block(k)
        w = self._wl[k]
        return (self.amplitude * math.sin(8.0 * t) + w[0],
                self.amplitude * math.sin(10.0 * t) + w[1])


def paper_constraint() -> BiasTransformation:
    """Return kc = 4.6 e^{-4.5t} + 1e-4, delta_kc = 0.4 e^{-4.5t} + 1e-4 (Section IV.A)."""
    return BiasTransformation.from_kc_delta(ExpDecay(4.6, 4.5, 1e-4),
                                            [ExpDecay(0.4, 4.5, 1e-4)] * 2)


def fig3_constraint() -> BiasTransformation:
    """Return kc = 3.6 e^{-4.7t} + 1e-4, delta_kc = 0.5 e^{-4t} + 1e-4 (Fig. 3)."""
    return BiasTransformation.from_kc_delta(ExpDecay(3.6, 4.7, 1e-4),
                                            [ExpDecay(0.5, 4.0, 1e-4)] * 2)


def teleop_constraint(n: int = 2) -> BiasTransformation:
    """Return kc = 4 e^{-4.6t} + 1e-3, delta_kc = 0.1 e^{-4.6t} + 1e-3 (Section IV.B)."""
    return BiasTransformation.from_kc_delta(ExpDecay(4.0, 4.6, 1e-3),
                                            [ExpDecay(0.1, 4.6, 1e-3)] * n)
