"""
Kinematics of the horizontal 2-DoF SCARA: forward kinematics, analytic IK, workspace mapping.

The model is ``ppts_teleop/urdf/scara_2dof.urdf`` loaded with pinocchio. Positions are planar
(x, y) in metres in the robot base frame (the frame of ``scara_base_link``; both joint axes are
vertical). Angles in rad.

The inverse kinematics is the closed-form solution of the planar two-link arm on a chosen elbow
branch, followed by a damped-least-squares check/refinement with pinocchio's frame Jacobian
(the scheme of pinocchio's ``examples/inverse-kinematics.py``). Targets outside the usable
annulus ``[r_min + margin, r_max - margin]`` (``r_max = l1 + l2`` is the extended singularity,
``r_min`` the larger of the folded singularity ``|l1 - l2|`` and the radius at the elbow joint
limit) are clamped radially onto it, and targets outside the joint-1 range are clamped onto it;
the result says so, so that a node can warn.
"""
from dataclasses import dataclass
import math
from typing import Any, Optional, Tuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ppts_teleop.core.errors import ConfigError, DomainError

__all__ = ['URDF_NAME', 'TOOL_FRAME', 'IKResult', 'WorkspaceMap', 'Scara', 'default_urdf_path']

URDF_NAME = 'scara_2dof.urdf'
TOOL_FRAME = 'scara_tool'

Vector = npt.NDArray[np.float64]


def default_urdf_path() -> str:
    """Path of the packaged SCARA URDF (``ppts_teleop/urdf/scara_2dof.urdf``)."""
    try:
        from ppts_teleop.core.robot_model import urdf_path
        return str(urdf_path(URDF_NAME))
    except ImportError:
        from pathlib import Path
        return str(Path(__file__).resolve().parents[1] / 'urdf' / URDF_NAME)


def _finite_vector(value: npt.ArrayLike, size: int, what: str) -> Vector:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size != size:
        raise DomainError(f'{what} must have {size} entries, got {arr.size}')
    if not all(map(math.isfinite, arr.tolist())):
        raise DomainError(f'{what} is not finite: {arr.tolist()}')
    return arr


@dataclass(frozen=True)
class IKResult:
    """
    Outcome of :meth:`Scara.ik`.

    ``q`` joint angles (rad); ``target`` the requested position (m); ``reached`` FK(q) (m);
    ``clamped`` True when the target was moved onto the usable workspace; ``reason`` one of
    ``''``, ``'radius_max'``, ``'radius_min'``, ``'joint1_limit'``; ``residual`` the
    remaining distance between FK(q) and the (clamped) goal (m).
    """

    q: np.ndarray
    target: np.ndarray
    reached: np.ndarray
    clamped: bool
    reason: str
    residual: float


@dataclass(frozen=True)
class WorkspaceMap:
    """
    Map from the master (operator) frame to the robot base frame.

    ``p_base = offset + scale * Rz(yaw) @ p_master[:2]`` with ``scale`` (dimensionless),
    ``yaw`` (rad) and ``offset`` (x, y) in metres. The z of the master is ignored (the robot is
    planar).
    """

    scale: float = 1.0
    yaw: float = 0.0
    offset: tuple = (0.25, 0.0)

    def __post_init__(self) -> None:
        if not math.isfinite(self.scale) or self.scale <= 0.0:
            raise ConfigError(f'workspace scale must be > 0, got {self.scale}')
        if not math.isfinite(self.yaw):
            raise ConfigError(f'workspace yaw must be finite, got {self.yaw}')
        if len(self.offset) != 2 or not all(math.isfinite(float(v)) for v in self.offset):
            raise ConfigError(f'workspace offset must be two finite numbers, got {self.offset}')

    def rotation(self) -> Vector:
        """Return the 2x2 rotation Rz(yaw)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s], [s, c]])

    def position(self, p_master: npt.ArrayLike) -> Vector:
        """Map a point of the master frame (2 or 3 entries, m) to base-frame x, y (m)."""
        p = np.asarray(p_master, dtype=float).reshape(-1)
        if p.size not in (2, 3):
            raise DomainError(f'master position must have 2 or 3 entries, got {p.size}')
        if not all(map(math.isfinite, p.tolist())):
            raise DomainError(f'master position is not finite: {p.tolist()}')
        return np.asarray(self.offset, dtype=float) + self.scale * self.rotation() @ p[:2]

    def velocity(self, v_master: npt.ArrayLike) -> Vector:
        """Map a linear master velocity, m/s, to base-frame vx, vy (m/s)."""
        v = np.asarray(v_master, dtype=float).reshape(-1)
        if v.size not in (2, 3) or not np.all(np.isfinite(v)):
            raise DomainError(f'master velocity must be 2 or 3 finite numbers, got {v.tolist()}')
        return self.scale * self.rotation() @ v[:2]


class Scara:
    """
    Kinematics of the 2-DoF SCARA loaded from its URDF with pinocchio.

    ``margin`` (m) keeps targets away from the elbow singularities (full extension and the
    folded/joint-limit radius); ``elbow`` (+1 or -1) picks the sign of q2 of the analytic IK.
    """

    def __init__(self, urdf: Optional[str] = None, margin: float = 0.01, elbow: int = 1,
                 tool_frame: str = TOOL_FRAME, model: Any = None):
        if elbow not in (1, -1):
            raise ConfigError(f'elbow must be +1 or -1, got {elbow}')
        if not math.isfinite(margin) or margin < 0.0:
            raise ConfigError(f'workspace margin must be >= 0, got {margin}')
        self.model = model if model is not None else pin.buildModelFromUrdf(
            urdf or default_urdf_path())
        if self.model.nq != 2:
            raise ConfigError(f'the SCARA model must have 2 joints, got nq={self.model.nq}')
        self.data = self.model.createData()
        if not self.model.existFrame(tool_frame):
            raise ConfigError(f'frame {tool_frame!r} is not in the model')
        self.tool_id = self.model.getFrameId(tool_frame)
        self.elbow = elbow
        self.margin = float(margin)
        self.lower = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper = np.array(self.model.upperPositionLimit, dtype=float)
        # Link lengths from the model: joint-2 placement and the tool placement in link 2.
        self.l1 = float(np.linalg.norm(self.model.jointPlacements[2].translation[:2]))
        self.l2 = float(np.linalg.norm(self.model.frames[self.tool_id].placement.translation[:2]))
        self.base_xy = np.array(self.model.jointPlacements[1].translation[:2], dtype=float)
        l1, l2 = self.l1, self.l2
        q2_max = min(abs(self.lower[1]), abs(self.upper[1]), math.pi)
        r_fold = math.sqrt(max(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * math.cos(q2_max), 0.0))
        self.r_max = l1 + l2
        self.r_min = max(abs(l1 - l2), r_fold)
        self.r_lo = self.r_min + self.margin
        self.r_hi = self.r_max - self.margin
        if self.r_lo >= self.r_hi:
            raise ConfigError(f'margin {margin} m leaves no usable workspace '
                              f'(r in [{self.r_min:.4f}, {self.r_max:.4f}] m)')

    def oMtool(self, q: npt.ArrayLike) -> Any:
        """Pose (pin.SE3) of the tool frame in the base frame at joint angles ``q`` (rad)."""
        return pin.SE3(self._tool(q))

    def _tool(self, q: npt.ArrayLike) -> Any:
        """Return the tool frame's pose in this model's data after the FK at ``q`` (no copy)."""
        q = _finite_vector(q, 2, 'joint position')
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.tool_id]

    def fk(self, q: npt.ArrayLike) -> Vector:
        """Planar tool position (x, y) in m at ``q`` (rad)."""
        return self._tool(q).translation[:2].copy()

    def fk_many(self, qs: npt.ArrayLike) -> Vector:
        """
        Planar tool positions (x, y) in m, one row per row of joint angles ``qs`` (rad).

        The closed form of the planar chain (the one :meth:`analytic_ik` inverts), vectorised;
        it agrees with :meth:`fk` to round-off.
        """
        qs = np.asarray(qs, dtype=float).reshape(-1, 2)
        q1, q12 = qs[:, 0], qs[:, 0] + qs[:, 1]
        out = np.empty((len(qs), 2))
        out[:, 0] = self.base_xy[0] + self.l1 * np.cos(q1) + self.l2 * np.cos(q12)
        out[:, 1] = self.base_xy[1] + self.l1 * np.sin(q1) + self.l2 * np.sin(q12)
        return out

    def jacobian(self, q: npt.ArrayLike) -> Vector:
        """2x2 planar position Jacobian d(x, y)/dq (m/rad), base-aligned frame."""
        q = _finite_vector(q, 2, 'joint position')
        J = pin.computeFrameJacobian(self.model, self.data, q, self.tool_id,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J[:2, :2].copy()

    def clamp_target(self, p: npt.ArrayLike) -> Tuple[Vector, str]:
        """Return ``(goal, reason)``: ``p`` (m) moved radially onto the usable annulus."""
        p = _finite_vector(p, 2, 'target position')
        d = p - self.base_xy
        r = float(np.hypot(d[0], d[1]))
        if r > self.r_hi + 1e-12:
            return self.base_xy + d * (self.r_hi / r), 'radius_max'
        if r < self.r_lo - 1e-12:
            if r < 1e-12:
                d, r = np.array([1.0, 0.0]), 1.0
            return self.base_xy + d * (self.r_lo / r), 'radius_min'
        return p, ''

    def analytic_ik(self, p: npt.ArrayLike, elbow: Optional[int] = None) -> Vector:
        """Closed-form joint angles (rad) for a reachable planar point ``p`` (m)."""
        p = _finite_vector(p, 2, 'target position')
        elbow = self.elbow if elbow is None else elbow
        x, y = p - self.base_xy
        l1, l2 = self.l1, self.l2
        c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        q2 = elbow * math.acos(min(1.0, max(-1.0, c2)))
        q1 = math.atan2(y, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
        q1 = (q1 + math.pi) % (2.0 * math.pi) - math.pi
        return np.array([q1, q2])

    def refine(self, q: npt.ArrayLike, goal: npt.ArrayLike, iters: int = 10,
               damping: float = 1e-6, tol: float = 1e-12) -> Vector:
        """
        Damped-least-squares refinement of ``q`` (rad) toward ``goal`` (m) within limits.

        dq = J^T (J J^T + damping I)^-1 (goal - fk(q)), as in pinocchio's IK example.
        """
        q = np.array(q, dtype=float)
        goal = _finite_vector(goal, 2, 'goal position')
        for _ in range(iters):
            err = goal - self.fk(q)
            if float(np.linalg.norm(err)) < tol:
                break
            J = self.jacobian(q)
            dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(2), err)
            q = np.clip(q + dq, self.lower, self.upper)
        return np.asarray(q, dtype=float)

    def ik(self, p: npt.ArrayLike, elbow: Optional[int] = None) -> IKResult:
        """
        Joint angles (rad) for the planar target ``p`` (m), clamped into the workspace.

        Raises DomainError for non-finite input. See :class:`IKResult`.
        """
        target = _finite_vector(p, 2, 'target position')
        goal, reason = self.clamp_target(target)
        q = self.analytic_ik(goal, elbow)
        if q[0] < self.lower[0] or q[0] > self.upper[0]:
            q[0] = min(max(q[0], self.lower[0]), self.upper[0])
            goal = self.fk(q)
            reason = reason or 'joint1_limit'
        q = np.clip(q, self.lower, self.upper)
        q = self.refine(q, goal, iters=3)
        reached = self.fk(q)
        return IKResult(q=q, target=target, reached=reached, clamped=bool(reason), reason=reason,
                        residual=float(np.linalg.norm(reached - goal)))

    def joint_velocity(self, q: npt.ArrayLike, v: npt.ArrayLike,
                       damping: float = 1e-10) -> Vector:
        """Joint velocity (rad/s) that moves the tool at planar velocity ``v`` (m/s) at ``q``."""
        v = _finite_vector(v, 2, 'tool velocity')
        J = self.jacobian(q)
        return J.T @ np.linalg.solve(J @ J.T + damping * np.eye(2), v)

    def manipulability(self, q: npt.ArrayLike) -> float:
        """|det J| (m^2), zero at the elbow singularities."""
        return float(abs(np.linalg.det(self.jacobian(q))))
