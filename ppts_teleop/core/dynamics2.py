"""
Closed-form dynamics of a 2-joint arm with parallel axes, and its compiled integrators.

M(q) = A + B cos q2 + S sin q2 (2x2, depends on q2 only), C(q, v) v from the Christoffel
symbols of that M, G(q) = g_a cos q1 + g_b sin q1 + (g_c cos + g_d sin)(q1 + q2) per joint:
M v' + C v + G = u (eq. 42 form).  :class:`Planar2` identifies the 17 constants once from a
pinocchio model and keeps them only if they reproduce it; the kernels below take them as one
array ``k`` (see :attr:`Planar2.k`).  Planar robot and SCARA both qualify.
"""
import math
from typing import Any, Callable, Optional, Tuple

import numpy as np

from ppts_teleop.core.numerics import kernel

__all__ = ['Planar2', 'accel2', 'mass_nle2', 'midpoint2', 'rk4_brake2', 'rk4_run2',
           'rk4_step2']

Accel = Tuple[float, float]          # (q1'', q2'') in rad/s^2
State2 = Tuple[float, float, float, float]   # (q1, q2, v1, v2)


class Planar2:
    """The closed form above, identified from a RobotModel (:meth:`identify`)."""

    def __init__(self, A: np.ndarray, B: np.ndarray, S: np.ndarray, gq: np.ndarray):
        self.A, self.B, self.S, self.gq = A, B, S, gq
        self._k = tuple(float(x) for x in (
            A[0, 0], B[0, 0], S[0, 0], A[0, 1], B[0, 1], S[0, 1], A[1, 1], B[1, 1], S[1, 1],
            *gq[0], *gq[1]))
        self.k = np.array(self._k)

    @classmethod
    def identify(cls, model: Any, tol: float = 1e-9) -> Optional['Planar2']:
        """Fit the closed form from pinocchio samples; return it if it verifies, else None."""
        if model.nq != 2:
            return None
        m0 = model.mass(np.array([0.0, 0.0]))
        m1 = model.mass(np.array([0.0, 0.5 * np.pi]))
        m2 = model.mass(np.array([0.0, np.pi]))
        A = 0.5 * (m0 + m2)
        B = 0.5 * (m0 - m2)
        S = m1 - A
        rows, rhs = [], []
        rng = np.random.default_rng(0)
        for _ in range(12):
            q = rng.uniform(-np.pi, np.pi, 2)
            c = [np.cos(q[0]), np.sin(q[0]), np.cos(q[0] + q[1]), np.sin(q[0] + q[1])]
            rows.append(c)
            rhs.append(model.gravity(q))
        gq, *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)  # (4, 2)
        fast = cls(A, B, S, gq.T.copy())
        scale = 1.0 + float(np.abs(m0).max())
        for _ in range(20):
            q = rng.uniform(-np.pi, np.pi, 2)
            v = rng.uniform(-5.0, 5.0, 2)
            tau = rng.uniform(-100.0, 100.0, 2)
            a_ref = model.forward_dynamics(q, v, tau)
            a = np.array(fast.accel(q[0], q[1], v[0], v[1], tau[0], tau[1]))
            if not np.all(np.abs(a - a_ref) <= tol * scale * (1.0 + np.abs(a_ref))):
                return None
            M = A + B * np.cos(q[1]) + S * np.sin(q[1])
            nle = -M @ np.array(fast.accel(q[0], q[1], v[0], v[1], 0.0, 0.0))
            if not (np.allclose(M, model.mass(q), rtol=tol, atol=tol * scale)
                    and np.allclose(nle, model.nle(q, v), rtol=tol, atol=tol * scale)):
                return None
        return fast

    def accel(self, q1: float, q2: float, v1: float, v2: float, u1: float,
              u2: float) -> Accel:
        """Joint accelerations (floats) for torques u1, u2 (N m)."""
        return self.accel_fn()(q1, q2, v1, v2, u1, u2)

    def accel_fn(self) -> Callable[[float, float, float, float, float, float], Accel]:
        """Return a fast closure accel(q1, q2, v1, v2, u1, u2) with the constants bound."""
        (a11, b11, s11, a12, b12, s12_, a22, b22, s22,
         g10, g11, g12, g13, g20, g21, g22, g23) = self._k
        cos, sin = math.cos, math.sin

        def accel(q1: float, q2: float, v1: float, v2: float, u1: float,
                  u2: float) -> Accel:
            c2, s2 = cos(q2), sin(q2)
            m11 = a11 + b11 * c2 + s11 * s2
            m12 = a12 + b12 * c2 + s12_ * s2
            m22 = a22 + b22 * c2 + s22 * s2
            d11 = s11 * c2 - b11 * s2                   # dM/dq2
            d12 = s12_ * c2 - b12 * s2
            d22 = s22 * c2 - b22 * s2
            c12, s12 = cos(q1 + q2), sin(q1 + q2)
            c1, s1 = cos(q1), sin(q1)
            r1 = u1 - (d11 * v1 * v2 + d12 * v2 * v2                  # Christoffel C v
                       + g10 * c1 + g11 * s1 + g12 * c12 + g13 * s12)
            r2 = u2 - (-0.5 * d11 * v1 * v1 + 0.5 * d22 * v2 * v2
                       + g20 * c1 + g21 * s1 + g22 * c12 + g23 * s12)
            det = m11 * m22 - m12 * m12
            return (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det
        return accel


@kernel
def _nle_terms(k: np.ndarray, q1: float, q2: float, v1: float,
               v2: float) -> Tuple[float, float, float, float, float]:
    """M entries and C v + G of the closed form (helper of the kernels)."""
    c2, s2 = math.cos(q2), math.sin(q2)
    m11 = k[0] + k[1] * c2 + k[2] * s2
    m12 = k[3] + k[4] * c2 + k[5] * s2
    m22 = k[6] + k[7] * c2 + k[8] * s2
    d11 = k[2] * c2 - k[1] * s2                         # dM/dq2
    d12 = k[5] * c2 - k[4] * s2
    d22 = k[8] * c2 - k[7] * s2
    c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
    c1, s1 = math.cos(q1), math.sin(q1)
    n1 = (d11 * v1 * v2 + d12 * v2 * v2                 # Christoffel C v + G
          + k[9] * c1 + k[10] * s1 + k[11] * c12 + k[12] * s12)
    n2 = (-0.5 * d11 * v1 * v1 + 0.5 * d22 * v2 * v2
          + k[13] * c1 + k[14] * s1 + k[15] * c12 + k[16] * s12)
    return m11, m12, m22, n1, n2


@kernel
def accel2(k: np.ndarray, q1: float, q2: float, v1: float, v2: float, u1: float,
           u2: float) -> Accel:
    """Return v' = M^-1 (u - C v - G) (rad/s^2, two floats) for torques u (N m)."""
    m11, m12, m22, n1, n2 = _nle_terms(k, q1, q2, v1, v2)
    r1 = u1 - n1
    r2 = u2 - n2
    det = m11 * m22 - m12 * m12
    return (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det


@kernel
def mass_nle2(k: np.ndarray, q1: float, q2: float, v1: float,
              v2: float) -> Tuple[np.ndarray, np.ndarray]:
    """Return (M (2x2), C v + G (2,)) at (q, v): what pinocchio's crba and nle give."""
    m11, m12, m22, n1, n2 = _nle_terms(k, q1, q2, v1, v2)
    M = np.empty((2, 2))
    M[0, 0] = m11
    M[0, 1] = m12
    M[1, 0] = m12
    M[1, 1] = m22
    nle = np.empty(2)
    nle[0] = n1
    nle[1] = n2
    return M, nle


@kernel
def midpoint2(k: np.ndarray, q1: float, q2: float, v1: float, v2: float, u1: float, u2: float,
              h: float, n: int) -> State2:
    """Integrate n explicit midpoint (RK2) steps of h (s) holding u (N m); return q and v."""
    for _ in range(n):
        a1, b1 = accel2(k, q1, q2, v1, v2, u1, u2)
        qm1, qm2 = q1 + 0.5 * h * v1, q2 + 0.5 * h * v2
        vm1, vm2 = v1 + 0.5 * h * a1, v2 + 0.5 * h * b1
        a2, b2 = accel2(k, qm1, qm2, vm1, vm2, u1, u2)
        q1, q2 = q1 + h * vm1, q2 + h * vm2
        v1, v2 = v1 + h * a2, v2 + h * b2
    return q1, q2, v1, v2


@kernel
def _rk4(k: np.ndarray, q1: float, q2: float, v1: float, v2: float, u1: float, u2: float,
         dt: float, h: float) -> State2:
    """One classical RK4 step of dt (h = dt / 2) holding u; return q1, q2, v1, v2."""
    a1, b1 = accel2(k, q1, q2, v1, v2, u1, u2)
    pv1, pv2 = v1 + h * a1, v2 + h * b1
    a2, b2 = accel2(k, q1 + h * v1, q2 + h * v2, pv1, pv2, u1, u2)
    qv1, qv2 = v1 + h * a2, v2 + h * b2
    a3, b3 = accel2(k, q1 + h * pv1, q2 + h * pv2, qv1, qv2, u1, u2)
    rv1, rv2 = v1 + dt * a3, v2 + dt * b3
    a4, b4 = accel2(k, q1 + dt * qv1, q2 + dt * qv2, rv1, rv2, u1, u2)
    q1 += dt / 6.0 * (v1 + 2.0 * (pv1 + qv1) + rv1)
    q2 += dt / 6.0 * (v2 + 2.0 * (pv2 + qv2) + rv2)
    v1 += dt / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
    v2 += dt / 6.0 * (b1 + 2.0 * (b2 + b3) + b4)
    return q1, q2, v1, v2


@kernel
def _force(mode: int, dist: np.ndarray, table: np.ndarray, i: int,
           tm: float) -> Tuple[float, float]:
    """
    Return the disturbance f (N m) held over step i, whose midpoint is tm.

    mode 0 none; mode 1 f_j = amp_j sin(freq_j tm) + table[k, j], dist = (amp (2), freq (2),
    hold), k = int(tm / hold + 1e-9) (0 for tm <= 0); mode 2 f = table[i] (evaluated beforehand).
    """
    if mode == 1:
        j = int(tm / dist[4] + 1e-9) if tm > 0.0 else 0
        return dist[0] * math.sin(dist[2] * tm) + table[j, 0], \
            dist[1] * math.sin(dist[3] * tm) + table[j, 1]
    if mode == 2:
        return table[i, 0], table[i, 1]
    return 0.0, 0.0


@kernel
def rk4_run2(c: np.ndarray, q: np.ndarray, v: np.ndarray, t: float, u: np.ndarray, n_steps: int,
             mode: int, dist: np.ndarray, table: np.ndarray, q_out: np.ndarray,
             out: np.ndarray) -> float:
    """
    RK4 with zero-order hold: n_steps of dt (s) from (q, v) at time t (s).

    c = (k (17 constants), lim (2), dt): u (N m) is clipped to lim and held.  The disturbance
    f (N m, :func:`_force`: mode, dist, table) is held over each step at its midpoint,
    M v' + C v + G + f = u (eq. 42).  q after step i goes to q_out[i] when q_out has rows.
    Writes out = (q1, q2, v1, v2, u1, u2) after the steps, u the clipped command (filled here:
    no array is boxed, the Python side allocates it); returns t after.
    """
    k = c[0:17]
    dt = c[19]
    h = 0.5 * dt
    u1c = min(max(u[0], -c[17]), c[17])
    u2c = min(max(u[1], -c[18]), c[18])
    q1, q2, v1, v2 = q[0], q[1], v[0], v[1]
    store = q_out.shape[0] >= n_steps
    for i in range(n_steps):
        if mode == 0:
            u1, u2 = u1c, u2c
        else:
            f1, f2 = _force(mode, dist, table, i, t + h)
            u1, u2 = u1c - f1, u2c - f2
        q1, q2, v1, v2 = _rk4(k, q1, q2, v1, v2, u1, u2, dt, h)
        t += dt
        if store:
            q_out[i, 0] = q1
            q_out[i, 1] = q2
    out[0], out[1], out[2], out[3], out[4], out[5] = q1, q2, v1, v2, u1c, u2c
    return t


@kernel
def rk4_brake2(c: np.ndarray, brake: np.ndarray, q: np.ndarray, v: np.ndarray, t: float,
               n_steps: int, mode: int, dist: np.ndarray, table: np.ndarray, q_out: np.ndarray,
               out: np.ndarray) -> float:
    """
    :func:`rk4_run2` with the drive's brake as the command: u_b = clip(-D v, -lim_b, lim_b).

    brake = (D (2), lim_b (2)); u_b is evaluated from each step's v before it (command_watchdog's
    brake, at every plant step) and held over the step.  out = (q1, q2, v1, v2, u1, u2, ub1, ub2)
    after the steps: u the command the plant applied (u_b clipped to its limits), u_b the
    brake effort of the last step; returns t after.
    """
    k = c[0:17]
    dt = c[19]
    h = 0.5 * dt
    q1, q2, v1, v2 = q[0], q[1], v[0], v[1]
    b1 = b2 = u1c = u2c = 0.0
    store = q_out.shape[0] >= n_steps
    for i in range(n_steps):
        b1 = min(max(-brake[0] * v1, -brake[2]), brake[2])
        b2 = min(max(-brake[1] * v2, -brake[3]), brake[3])
        u1c = min(max(b1, -c[17]), c[17])
        u2c = min(max(b2, -c[18]), c[18])
        if mode == 0:
            u1, u2 = u1c, u2c
        else:
            f1, f2 = _force(mode, dist, table, i, t + h)
            u1, u2 = u1c - f1, u2c - f2
        q1, q2, v1, v2 = _rk4(k, q1, q2, v1, v2, u1, u2, dt, h)
        t += dt
        if store:
            q_out[i, 0] = q1
            q_out[i, 1] = q2
    out[0], out[1], out[2], out[3], out[4], out[5] = q1, q2, v1, v2, u1c, u2c
    out[6], out[7] = b1, b2
    return t


@kernel
def rk4_step2(c: np.ndarray, q: np.ndarray, v: np.ndarray, t: float, u: np.ndarray,
              out: np.ndarray) -> float:
    """One step of :func:`rk4_run2` without disturbance (the per-step fast path): fills out."""
    dt = c[19]
    u1c = min(max(u[0], -c[17]), c[17])
    u2c = min(max(u[1], -c[18]), c[18])
    q1, q2, v1, v2 = _rk4(c[0:17], q[0], q[1], v[0], v[1], u1c, u2c, dt, 0.5 * dt)
    out[0], out[1], out[2], out[3], out[4], out[5] = q1, q2, v1, v2, u1c, u2c
    return t + dt
