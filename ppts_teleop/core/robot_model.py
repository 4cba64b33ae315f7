"""
Rigid-body model of a robot from a URDF (pinocchio): M(q), C(q, v), G(q), forward dynamics.

Equation of motion: M(q) v' + C(q, v) v + G(q) = tau (N m, rad, rad/s).
"""

from importlib import resources
from pathlib import Path
from typing import Any, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ppts_teleop.core.errors import ConfigError

__all__ = ['RobotModel', 'urdf_path']

Vector = npt.NDArray[np.float64]


def _vec(x: npt.ArrayLike) -> Vector:
    return np.asarray(x, dtype=float)


def urdf_path(name: str) -> str:
    """Path of a URDF shipped in ``ppts_teleop/urdf/`` (``name`` with or without .urdf)."""
    if not name.endswith('.urdf'):
        name = name + '.urdf'
    path = Path(str(resources.files('ppts_teleop').joinpath('urdf', name)))
    if not path.is_file():
        raise ConfigError(f'no URDF named {name!r} in ppts_teleop/urdf')
    return str(path)


class RobotModel:
    """Pinocchio model and data of a fixed-base robot; methods take numpy arrays of length nq."""

    def __init__(self, model: Any, name: str = ''):
        self.model = model
        self.data = model.createData()
        self.name = name or model.name
        self.nq = model.nq
        self.nv = model.nv
        if self.nq != self.nv:
            raise ConfigError('only robots with nq == nv (revolute/prismatic joints) supported')
        self.joint_names = [model.names[i] for i in range(1, model.njoints)]
        self.effort_limit = np.array(model.effortLimit, dtype=float)
        self.velocity_limit = np.array(model.velocityLimit, dtype=float)
        self.lower_limit = np.array(model.lowerPositionLimit, dtype=float)
        self.upper_limit = np.array(model.upperPositionLimit, dtype=float)
        self._zero = np.zeros(self.nv)

    @classmethod
    def from_urdf(cls, path: Union[str, Path],
                  gravity: Optional[npt.ArrayLike] = None) -> 'RobotModel':
        """Load a URDF; ``gravity`` (m/s^2, 3-vector, base frame) overrides [0, 0, -9.81]."""
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise ConfigError(f'cannot load URDF {path}: {exc}') from None
        if gravity is not None:
            g = np.asarray(gravity, dtype=float)
            if g.shape != (3,):
                raise ConfigError(f'gravity must be a 3-vector, got {gravity!r}')
            model.gravity.linear = g
        return cls(model, Path(str(path)).stem)

    def mass(self, q: npt.ArrayLike) -> Vector:
        """Joint-space inertia matrix M(q) (kg m^2), symmetric."""
        M = pin.crba(self.model, self.data, _vec(q))
        return np.triu(M) + np.triu(M, 1).T

    def coriolis(self, q: npt.ArrayLike, v: npt.ArrayLike) -> Vector:
        """Coriolis/centrifugal matrix C(q, v) (Christoffel form, M' - 2C skew)."""
        return pin.computeCoriolisMatrix(self.model, self.data, _vec(q), _vec(v)).copy()

    def gravity(self, q: npt.ArrayLike) -> Vector:
        """Gravity torque G(q) (N m)."""
        return pin.computeGeneralizedGravity(self.model, self.data, _vec(q)).copy()

    def nle(self, q: npt.ArrayLike, v: npt.ArrayLike) -> Vector:
        """C(q, v) v + G(q) (N m)."""
        return pin.nonLinearEffects(self.model, self.data, _vec(q), _vec(v)).copy()

    def inverse_dynamics(self, q: npt.ArrayLike, v: npt.ArrayLike, a: npt.ArrayLike) -> Vector:
        """Return tau = M(q) a + C(q, v) v + G(q) (N m)."""
        return pin.rnea(self.model, self.data, _vec(q), _vec(v), _vec(a)).copy()

    def forward_dynamics(self, q: npt.ArrayLike, v: npt.ArrayLike,
                         tau: npt.ArrayLike) -> Vector:
        """Return v' = M(q)^-1 (tau - C(q, v) v - G(q)) (rad/s^2)."""
        return pin.aba(self.model, self.data, _vec(q), _vec(v), _vec(tau)).copy()

    def inertia_bounds(self, samples: int = 64, seed: int = 0) -> Tuple[float, float]:
        """Return (min, max) eigenvalue of M(q) over the joint range (sampled, seeded), kg m^2."""
        rng = np.random.default_rng(seed)
        lo = np.where(np.isfinite(self.lower_limit), self.lower_limit, -np.pi)
        hi = np.where(np.isfinite(self.upper_limit), self.upper_limit, np.pi)
        lo = np.maximum(lo, -np.pi)
        hi = np.minimum(hi, np.pi)
        eigenvalues: List[npt.NDArray[Any]] = []
        for _ in range(samples):
            q = rng.uniform(lo, hi)
            eigenvalues.append(np.linalg.eigvalsh(self.mass(q)))
        ev = np.array(eigenvalues)
        return float(ev.min()), float(ev.max())
