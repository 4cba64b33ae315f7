"""
Fixed-step RK4 plant with zero-order hold: M(q) v' + C(q, v) v + G(q) + f(t) = u (eq. 42 form).

``disturbance(t)`` returns f (N m) and is evaluated once per plant step at its midpoint and held
over the step (the same zero-order hold as the command).  ``effort_limit`` clips u (N m).
For 2-joint arms with parallel axes (planar robot, SCARA) the dynamics are identified once in
closed form and checked against pinocchio (``fast=True``); otherwise pinocchio's ABA is used.
The closed form runs as a compiled kernel (``compiled``, default: see ``core.numerics``); the
Python loop below is its reference.  A disturbance with a ``sinusoid_noise(t_end)`` method
(amplitude, frequency, hold, noise table; see ``dynamics2.rk4_run2``) is evaluated inside the
kernel; any other callable is evaluated here, once per plant step.
"""

from typing import Any, Callable, Optional, Tuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ppts_teleop.core.dynamics2 import Planar2 as _Planar2, rk4_brake2, rk4_run2, rk4_step2
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.numerics import use_compiled
from ppts_teleop.core.robot_model import RobotModel

__all__ = ['Plant']

State = Tuple[np.ndarray, np.ndarray]      # (q rad, v rad/s)


class Plant:
    """Plant of a RobotModel integrated with classical RK4 at a fixed step dt (s)."""

    def __init__(self, model: RobotModel, dt: float, effort_limit: Optional[npt.ArrayLike] = None,
                 disturbance: Optional[Callable[[float], Any]] = None, fast: bool = True,
                 compiled: Optional[bool] = None):
        if not (dt > 0.0):
            raise ConfigError(f'plant dt must be positive, got {dt!r}')
        self.model = model
        self.dt = float(dt)
        self.nq = model.nq
        self.effort_limit: Optional[np.ndarray]
        if effort_limit is None:
            self.effort_limit = None
        else:
            lim = np.broadcast_to(np.asarray(effort_limit, dtype=float), (self.nq,)).copy()
            if np.any(lim <= 0):
                raise ConfigError(f'effort_limit must be positive, got {effort_limit!r}')
            self.effort_limit = lim
        self.disturbance = disturbance
        self._pm = model.model
        self._pd = model.model.createData()
        self._fast = _Planar2.identify(model) if fast else None
        self._accel = self._fast.accel_fn() if self._fast is not None else None
        self.compiled = self._fast is not None and use_compiled(compiled)
        if self._fast is not None and self.compiled:
            lim = np.full(2, np.inf) if self.effort_limit is None else self.effort_limit
            self._c = np.concatenate((self._fast.k, lim, [self.dt]))   # see rk4_run2
            self._no_q = np.empty((0, 2))
            self._no_table = np.empty((0, 2))
            self._dist = np.zeros(5)
            self._spec_of: Any = None       # the disturbance whose table is kept (see
            self._spec_table = self._no_table   # _sinusoid_noise) and the time it covers (s)
            self._spec_until = -np.inf
        self.reset(np.zeros(self.nq), np.zeros(self.nq))

    def reset(self, q: npt.ArrayLike, v: npt.ArrayLike, t: float = 0.0) -> None:
        """Set the state: joint positions q (rad), velocities v (rad/s), time t (s)."""
        self.q = np.array(q, dtype=float).reshape(self.nq)
        self.v = np.array(v, dtype=float).reshape(self.nq)
        self.t = float(t)
        self.steps = 0
        self.last_u = np.zeros(self.nq)

    def run(self, u: npt.ArrayLike, n_steps: int, q_out: Optional[np.ndarray] = None) -> State:
        """Advance n_steps holding u (N m); q after step i goes to q_out[i]; return (q, v)."""
        if self.compiled:
            return self._run_compiled(u, n_steps, q_out)
        acc = self._accel
        if acc is None:
            for i in range(n_steps):
                self.step(u)
                if q_out is not None:
                    q_out[i] = self.q
            return self.q, self.v
        ua = np.asarray(u, dtype=float)
        if self.effort_limit is not None:
            ua = np.clip(ua, -self.effort_limit, self.effort_limit)
        dt = self.dt
        h = 0.5 * dt
        q1, q2 = float(self.q[0]), float(self.q[1])
        v1, v2 = float(self.v[0]), float(self.v[1])
        t = self.t
        dist = getattr(self.disturbance, 'pair', self.disturbance)
        u1c, u2c = float(ua[0]), float(ua[1])
        for i in range(n_steps):
            if dist is not None:
                f0, f1 = dist(t + h)                             # eq. (42): ... + f = u
                u1, u2 = u1c - float(f0), u2c - float(f1)
            else:
                u1, u2 = u1c, u2c
            a1, b1 = acc(q1, q2, v1, v2, u1, u2)
            pv1, pv2 = v1 + h * a1, v2 + h * b1
            a2, b2 = acc(q1 + h * v1, q2 + h * v2, pv1, pv2, u1, u2)
            qv1, qv2 = v1 + h * a2, v2 + h * b2
            a3, b3 = acc(q1 + h * pv1, q2 + h * pv2, qv1, qv2, u1, u2)
            rv1, rv2 = v1 + dt * a3, v2 + dt * b3
            a4, b4 = acc(q1 + dt * qv1, q2 + dt * qv2, rv1, rv2, u1, u2)
            q1 += dt / 6.0 * (v1 + 2.0 * (pv1 + qv1) + rv1)
            q2 += dt / 6.0 * (v2 + 2.0 * (pv2 + qv2) + rv2)
            v1 += dt / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
            v2 += dt / 6.0 * (b1 + 2.0 * (b2 + b3) + b4)
            self.steps += 1
            t += dt
            if q_out is not None:
                q_out[i, 0] = q1
                q_out[i, 1] = q2
        self.t = t
        self.q = np.array([q1, q2])
        self.v = np.array([v1, v2])
        self.last_u = ua
        return self.q, self.v

    def _run_compiled(self, u, n_steps, q_out):
        """Plant.run by the rk4_run2 kernel (same arithmetic as the loop in :meth:`run`)."""
        u = np.asarray(u, dtype=float)
        x = np.empty(6)   # the kernels' output: q and v are views of it, never written again
        if self.disturbance is None and n_steps == 1 and q_out is None:
            t = rk4_step2(self._c, self.q, self.v, float(self.t), u, x)
        else:
            mode, table = self._disturbance_args(n_steps)
            t = rk4_run2(self._c, self.q, self.v, float(self.t), u, n_steps, mode, self._dist,
                         table, self._no_q if q_out is None else q_out, x)
        self._ran(x, t, n_steps)
        self.last_u = x[4:6] if self.effort_limit is not None else u
        return self.q, self.v

    def run_braking(self, brake: np.ndarray, n_steps: int,
                    q_out: Optional[np.ndarray] = None) -> np.ndarray:
        """
        Advance n_steps with u_b = clip(-D v, -lim_b, lim_b) from each step's v as the command.

        ``brake`` = (D (2), lim_b (2)), see ``CommandWatchdog.brake``; the compiled plant only
        (the ``rk4_brake2`` kernel; the reference is that brake's step by step). Returns u_b of
        the last step (N m); ``last_u`` is the command applied (u_b clipped to effort_limit).
        """
        if not self.compiled:
            raise ConfigError('run_braking needs the compiled closed-form plant')
        x = np.empty(8)
        mode, table = self._disturbance_args(n_steps)
        t = rk4_brake2(self._c, brake, self.q, self.v, float(self.t), n_steps, mode, self._dist,
                       table, self._no_q if q_out is None else q_out, x)
        self._ran(x, t, n_steps)
        self.last_u = x[4:6]
        return x[6:8]

    def _disturbance_args(self, n_steps):
        """Return the kernels' (mode, table) for the next n_steps of the disturbance."""
        dist = self.disturbance
        if dist is None:
            return 0, self._no_table
        t_end = self.t + (n_steps + 1) * self.dt
        if dist is self._spec_of and t_end < self._spec_until:
            return 1, self._spec_table      # the table asked for before covers it
        if getattr(dist, 'sinusoid_noise', None) is not None:
            return 1, self._sinusoid_noise(dist, t_end)
        return 2, self._disturbance_table(dist, n_steps)

    def _ran(self, x, t, n_steps):
        """Take the state the kernel wrote into ``x`` (q and v are views of it) at time t."""
        self.q = x[0:2]
        self.v = x[2:4]
        self.t = t
        self.steps += n_steps

    def _sinusoid_noise(self, dist, t_end):
        """
        Return the noise table of ``dist.sinusoid_noise(t_end)``, its other values in _dist.

        The table is kept for the next calls up to the time its rows cover: while
        int(t_end / hold + 1e-9) + 1 stays below its length, the disturbance would return the
        same table (rows are drawn once, in order, never changed).
        """
        amp, freq, hold, table = dist.sinusoid_noise(t_end)
        d = self._dist
        d[0], d[1], d[2], d[3], d[4] = amp[0], amp[1], freq[0], freq[1], hold
        self._spec_of, self._spec_table = dist, table
        self._spec_until = (len(table) - 1.5) * hold
        return table

    def _disturbance_table(self, dist, n_steps):
        """Return f (N m) of a Python disturbance at the next n_steps midpoints (as in run)."""
        dist = getattr(dist, 'pair', dist)
        h = 0.5 * self.dt
        t = self.t
        table = np.empty((n_steps, 2))
        for i in range(n_steps):
            f0, f1 = dist(t + h)
            table[i, 0], table[i, 1] = float(f0), float(f1)
            t += self.dt
        return table

    def step(self, u: npt.ArrayLike) -> State:
        """Advance one dt holding the torque u (N m); return (q, v) after the step."""
        if self.compiled:
            return self._run_compiled(u, 1, None)
        if self._fast is not None:
            return self.run(u, 1)
        ua = np.asarray(u, dtype=float)
        if self.effort_limit is not None:
            ua = np.clip(ua, -self.effort_limit, self.effort_limit)
        dt = self.dt
        if self.disturbance is not None:
            ua = ua - self.disturbance(self.t + 0.5 * dt)  # eq. (42): M v' + C v + G + f = u
        self.last_u = ua
        m, d = self._pm, self._pd
        q, v = self.q, self.v
        h = 0.5 * dt
        a1 = pin.aba(m, d, q, v, ua)
        q2, v2 = q + h * v, v + h * a1
        a2 = pin.aba(m, d, q2, v2, ua)
        q3, v3 = q + h * v2, v + h * a2
        a3 = pin.aba(m, d, q3, v3, ua)
        q4, v4 = q + dt * v3, v + dt * a3
        a4 = pin.aba(m, d, q4, v4, ua)
        self.q = q + (dt / 6.0) * (v + 2.0 * (v2 + v3) + v4)
        self.v = v + (dt / 6.0) * (a1 + 2.0 * (a2 + a3) + a4)
        self.steps += 1
        self.t = self.t + dt
        return self.q, self.v
