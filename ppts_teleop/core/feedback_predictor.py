"""
State prediction over a measured, variable feedback age (a predictor for the DDS hop).

A joint state stamped ``s`` reaches the controller at ``t > s`` (transport, scheduling). The
controller needs x(t), so the measured state is integrated from s to t with the nominal model
(pinocchio ABA, explicit midpoint steps of at most ``max_step``) under the torque the plant was
applying at s, which the simulator reports in ``JointState.effort``; this is the predictor of
Smith (1957) with the measured, not an assumed, delay. Between trigger events the held command
does not change, so that torque is the right one except while a newer command is in flight.
For 2-joint arms with a closed form (``dynamics2``) the steps run as a compiled kernel
(``compiled``, default: see ``core.numerics``); pinocchio's ABA is the reference.
"""
import math
from typing import Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ppts_teleop.core.dynamics2 import midpoint2, Planar2
from ppts_teleop.core.errors import DomainError
from ppts_teleop.core.numerics import use_compiled
from ppts_teleop.core.robot_model import RobotModel

__all__ = ['FeedbackPredictor']


class FeedbackPredictor:
    """
    Predict (q, v) from a stamped state to the control time; see the module doc.

    ``max_step`` (s) is the largest integration step, ``max_age`` (s) bounds the horizon
    (older states are predicted over max_age only, and counted), ``command_delay`` (s) is the
    assumed time from sending a command to the plant applying it.
    """

    def __init__(self, model: RobotModel, max_step: float = 5e-4, max_age: float = 0.05,
                 command_delay: float = 0.0, compiled: Optional[bool] = None):
        self._pm = model.model
        self._pd = model.model.createData()
        self.max_step = float(max_step)
        self.max_age = float(max_age)
        self.command_delay = float(command_delay)
        self.horizon_clamped = 0
        planar2 = Planar2.identify(model) if use_compiled(compiled) else None
        self.compiled = planar2 is not None
        self._k = planar2.k if planar2 is not None else None

    def integrate(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                  span: float) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return (q, v) after ``span`` (s) under the torque tau (N m) held, from (q, v).

        ceil(span / max_step) explicit-midpoint (RK2) steps of equal length, at least one; the
        controller's delay predictor calls it once per held command (span = max_step = dt).
        """
        if self._k is not None:                            # the compiled path
            x = self._integrate2((*q.tolist(), *v.tolist()), tau.tolist(), span)
            return np.array(x[:2]), np.array(x[2:])
        n, h = self._steps(span)
        m, d = self._pm, self._pd
        for _ in range(n):
            a1 = pin.aba(m, d, q, v, tau)
            qm, vm = q + 0.5 * h * v, v + 0.5 * h * a1
            a2 = pin.aba(m, d, qm, vm, tau)
            q, v = q + h * vm, v + h * a2                  # explicit midpoint (RK2)
        return q, v

    def _steps(self, span: float) -> Tuple[int, float]:
        """Return the number and the length (s) of the steps over ``span`` (s)."""
        n = max(1, int(math.ceil(span / self.max_step)))
        return n, span / n

    def _integrate2(self, x: Tuple[float, ...], tau: Sequence[float],
                    span: float) -> Tuple[float, float, float, float]:
        """:meth:`integrate` on floats x = (q1, q2, v1, v2) by the compiled kernel."""
        n, h = self._steps(span)
        q1, q2, v1, v2 = x
        u1, u2 = tau
        k = self._k
        assert k is not None   # (only on the compiled path)
        return midpoint2(k, q1, q2, v1, v2, u1, u2, h, n)

    def predict(self, q: npt.ArrayLike, v: npt.ArrayLike, tau: npt.ArrayLike, stamp: float,
                t: float, commands: Sequence[Tuple[float, npt.ArrayLike]] = ()
                ) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return (q, v) at time t (s) from the state (q, v) measured at ``stamp`` (s).

        ``tau`` (N m) is the torque the plant applied at ``stamp``; ``commands`` is a sequence of
        (send time s, torque N m) in time order: each is applied from its send time plus
        ``command_delay`` on.
        """
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        tau = np.asarray(tau, dtype=float)
        q_l, v_l = q.tolist(), v.tolist()
        if not all(map(math.isfinite, (*q_l, *v_l, *tau.tolist(), stamp, t))):
            raise DomainError('non-finite state, torque or time given to the predictor')
        if t - stamp > self.max_age:
            self.horizon_clamped += 1
            stamp = t - self.max_age
        start = stamp
        newer = []                       # the commands applied after the stamp, newest first
        for sent, u in reversed(commands):
            applied = sent + self.command_delay
            if applied <= start:
                break
            newer.append((applied, u))
        spans = []                       # (span s, torque N m) held one after the other
        for applied, u in reversed(newer):
            if applied <= start:
                continue
            if applied >= t:
                break
            spans.append((applied - start, tau))
            start, tau = applied, np.asarray(u, dtype=float)
        if t > start:
            spans.append((t - start, tau))
        k = self._k
        if k is None:
            for span, tau in spans:
                q, v = self.integrate(q, v, tau, span)
            return q, v
        (q1, q2), (v1, v2) = q_l, v_l    # the compiled path on floats, one array pair at the end
        max_step = self.max_step
        for span, tau in spans:
            u1, u2 = tau.tolist()
            if 0.0 < span <= max_step:   # one step (what _steps gives, without its call)
                q1, q2, v1, v2 = midpoint2(k, q1, q2, v1, v2, u1, u2, span, 1)
            else:
                n, h = self._steps(span)
                q1, q2, v1, v2 = midpoint2(k, q1, q2, v1, v2, u1, u2, h, n)
        return np.array((q1, q2)), np.array((v1, v2))
