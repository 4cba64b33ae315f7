"""
The `practical` PPTS controller: the paper's structure, sampled, with named departures.

Structure kept from the paper (Section III.A, n = 2 backstepping steps for a robot
x1' = x2, M(x1) x2' + C x2 + G + f = u):

- sigma(t) of eq. (2) and rho = a + |sigma'| / sigma with the damped reciprocal (Remark 5);
- bias transformation z1 = e1 + delta_kc (Remark 7) and the EBLF V_E(z1, kc) of eq. (13)
  with its gain xi1 (eq. 14);
- Step 1: virtual control built from every term of eq. (20): mu_c z1, the rho-EBLF term
  rho (kc^2 - |z1|^2)^2 z1 / (2 kc^2 |z1|^2), the Young term xi1 z1 / (2 |z1|^2) and
  (rho^2 - b/sigma) z1 / (xi1 |z1|^2), each 1/|z1|^2 and 1/sigma damped (Remark 5);
- Step 2: z2 = x2 - upsilon1, the terms of eq. (37): varpi_2 (the time derivative of
  upsilon1), rho z2 / 2, rho^2 z2 / |z2|^2 (damped), the cross term xi1 z1 and an adaptive
  disturbance term; the event trigger (eqs. 9-10) is applied outside, by EventTrigger.

Departures from the printed law: eight config flags, each switched off alone in
test/core/test_controller_practical.py; their meaning and references are in
:mod:`ppts_teleop.core.practical_config`, docs/practical_controller.md tabulates
what breaks without each.

Units: rad, rad/s, rad/s^2, N m, s.  Theorem 1 bounds |z1| (not e1): with z1 -> 0,
e1 -> -delta_kc, so |e1(T)| is about sqrt(n) delta_kc(T).
"""

import cmath
import math
from sys import getrefcount as _refcount
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ppts_teleop.core import controller_kernel as _ck
from ppts_teleop.core.controller import (_set_kc, _set_rho, _set_sigma, ControlStep,
                                         make_control_step)
from ppts_teleop.core.dynamics2 import Planar2
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.feedback_predictor import FeedbackPredictor
from ppts_teleop.core.numerics import use_compiled
from ppts_teleop.core.practical_config import PracticalConfig
from ppts_teleop.core.reference import Reference
from ppts_teleop.core.robot_model import RobotModel
from ppts_teleop.core.settling_time import SettlingTime

# ControlStep and PracticalConfig are re-exported: they were defined here before the split.
__all__ = ['ControlStep', 'PracticalConfig', 'PracticalController']

# _step_compiled runs once per control period: its module lookups bound once
_empty, _N_OUT, _practical_step2 = np.empty, _ck.N_OUT, _ck.practical_step2
_H = 1e-30  # complex-step increment (exact to round-off for analytic functions)
_R_MAX = 0.99   # |z1|/kc used when a measurement lies outside the barrier (EBLF undefined)
_S_MAX = 60.0   # cap of |z1|^2 / (kc^2 - |z1|^2) in exp() (xi1 <= ~1e26 / (1 - r^2)^2)


def _floats(value: Any, n: int, name: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f'{name} must be finite, got {value!r}')
    return arr


class PracticalController:
    """
    The practical PPTS controller (module doc); ``step`` once per control period.

    ``model`` is a RobotModel (pinocchio); needed when ``model_based`` or the default torque
    limit or ``min_settling_time`` is used.  Raises InadmissibleSettlingTime if T is below
    :meth:`min_settling_time` (unless ``check_settling_time`` is False).  ``compiled``: run
    ``step`` by the numba kernel of ``controller_kernel`` where it covers the configuration
    (None: unless PPTS_NUMERICS=reference; False: this NumPy/pinocchio reference); the
    attribute ``compiled`` tells which path runs.
    """

    def __init__(self, config: Union[PracticalConfig, Dict[str, Any]],
                 model: Optional[RobotModel] = None, compiled: Optional[bool] = None):
        if isinstance(config, dict):
            config = PracticalConfig.from_dict(config)
        self.config = cfg = config
        self.model = model
        self.n = n = cfg.n
        if model is not None and model.nq != n:
            raise ConfigError(f'config n = {n} but the model has {model.nq} joints')
        if cfg.model_based and model is None:
            raise ConfigError('model_based needs a RobotModel')
        if cfg.torque_limit is not None:
            self.torque_limit = _floats(cfg.torque_limit, n, 'torque_limit')
        elif model is not None and np.all(model.effort_limit > 0):
            self.torque_limit = model.effort_limit.astype(float).copy()
        else:
            raise ConfigError('torque_limit not given and the model has no effort limits')
        if np.any(self.torque_limit <= 0):
            raise ConfigError('torque_limit must be positive')
        self.design = cfg.design()
        self.bt = cfg.constraint()
        self.delay = cfg.feedback_delay_steps
        self.d_max = (0.1 * float(self.torque_limit.min()) if cfg.d_max is None
                      else float(cfg.d_max))
        self.admissible = SettlingTime.of(cfg, self.torque_limit, self.d_max, model,
                                          self.bt.kc(0.0))
        self.g1_max = self.admissible.g1_max            # 1/s, linear-region gain of step 1
        self.k2_max = self.admissible.k2_max            # 1/s, linear-region gain of step 2
        self.a_brake = self.admissible.a_brake          # rad/s^2, braking deceleration
        self.gamma_n = ((cfg.adapt_ratio * self.k2_max) ** 2 if cfg.gamma_d is None
                        else float(cfg.gamma_d))              # 1/s^2, estimator loop gain
        if model is not None:
            self._pm = model.model
            self._pd = model.model.createData()
            # the delay predictor: one explicit-midpoint hold per control period (reference path)
            self._predictor = FeedbackPredictor(model, max_step=cfg.dt, compiled=False)
        self._il = np.tril_indices(n, -1)
        planar2 = Planar2.identify(model) if model is not None and use_compiled(compiled) else None
        self.compiled = planar2 is not None and _ck.supports(self, planar2)
        if planar2 is not None and self.compiled:
            self._kp = _ck.pack(self, planar2, _H, _R_MAX, _S_MAX)
            self._ks = np.zeros(_ck.N_STATE)
            # the kernel reads its command history only to predict over a feedback delay
            self._predicts = bool(self._kp[_ck.P_DELAY] > 0 and self._kp[_ck.P_PREDICT] != 0.0)
        self.reset(0.0)
        if cfg.check_settling_time:
            self.admissible.check_config()

    # ----------------------------------------------------------------- admissible T
    def min_settling_time(self, initial_error: Optional[float] = None,
                          initial_velocity: Optional[float] = None) -> float:
        """Smallest T (s) from |z1(0)| = initial_error (rad): SettlingTime.min_settling_time."""
        return self.admissible.min_settling_time(initial_error, initial_velocity)

    def start_margin(self, x1: npt.ArrayLike, x2: npt.ArrayLike, ref: Reference,
                     t0: Optional[float] = None) -> Tuple[float, float, float]:
        """Return (|z1(t0)|, outward speed v0 (rad/s), T_min (s)) for a start from (x1, x2)."""
        return self.admissible.start_margin(self.bt, x1, x2, ref)

    def check_start(self, x1: npt.ArrayLike, x2: npt.ArrayLike, ref: Reference,
                    t0: Optional[float] = None) -> float:
        """Refuse a start below the admissible T or outside kc(0); return T_min (s)."""
        return self.admissible.check_start(self.bt, x1, x2, ref)

    def reset(self, t0: float = 0.0) -> None:
        """Start the PPTS clock at t0 (s) and clear the adaptive states and histories."""
        self.t0 = float(t0)
        self.sigma = self.design.sigma(self.t0)
        self.f_hat = np.zeros(self.n)
        self.a1_hat = 1.0
        self.a2_hat = 1.0
        self.theta_hat = np.zeros(2)
        self._prev_ups1: Optional[np.ndarray] = None
        self._tau_hist: List[np.ndarray] = []
        self._last_t: Optional[float] = None
        self.saturated = 0
        self.steps = 0
        self._reuse: Optional[list] = None   # _step_compiled's output built anew
        if self.compiled:
            self._ks[:] = 0.0
            self._ks[_ck.S_T0] = self.t0

    # ----------------------------------------------------------------- time functions
    def _time_terms(self, t):
        """Complex (value + i h derivative) of sigma, rho, b/sigma, kc, kc', mu_c at t."""
        cfg = self.config
        design = self.design
        tt = t - self.t0
        t_T = self.sigma.t_T
        al = design.alpha
        if t < t_T:
            e = math.exp(al * (t_T - t))
            sg, sgd = e - 1.0, -al * e
            s_c = complex(sg, _H * sgd)
            abs_rate = al * (s_c + 1.0)               # |sigma'| = alpha (sigma + 1) before t_T
        else:
            e = math.exp(al * (t - t_T))
            sg, sgd = e, al * e
            s_c = complex(sg, _H * sgd)
            abs_rate = al * s_c                       # |sigma'| = alpha sigma after t_T
        ios2 = cfg.iota_sigma ** 2
        inv_s = s_c / (s_c * s_c + ios2)              # damped 1/sigma (Remark 5)
        rho = design.a + abs_rate * inv_s             # rho = a + |sigma'| / sigma
        b_s = design.b * inv_s                        # b / sigma, eq. (20)
        kc, kcd, kcdd = self.bt.kc_all(tt)
        kc_c = complex(kc, _H * kcd)
        kcd_c = complex(kcd, _H * kcdd)
        q = kcd_c / kc_c
        mu = cmath.sqrt(q * q + cfg.epsilon1)         # mu_c = sqrt((kc'/kc)^2 + eps1), eq. (15)
        return sg, rho, b_s, kc_c, mu

    # ----------------------------------------------------------------- step 1
    def _gain1(self, zz, rho, b_s, kc, mu):
        """
        Scalar gain g of upsilon1 = ... - g z1 from the eq. (20) terms (complex-safe).

        g = mu_c + N(|z1|^2, t) / w with N the eq. (20) numerators and w = |z1|^2 + iota1^2
        (Remark 5's damped reciprocal).  With ``gain_budget`` the threshold iota1 is chosen
        each sample as the smallest that keeps the secant gain g at or below
        g1_max = budget1/dt (the map z -> z - dt g z contracts |z| for g dt < 2); the xi1 term
        grows as |z1| -> kc, so iota1 grows there and g stays at g1_max.
        """
        cfg = self.config
        kc2 = kc * kc
        gap = kc2 - zz
        s = zz / gap
        if s.real > _S_MAX:                                   # overflow guard, |z1| -> kc
            s = complex(_S_MAX, s.imag)
        xi = kc2 * kc2 * cmath.exp(s) / (gap * gap)           # eq. (14)
        r2b = rho * rho - b_s
        N = (rho * gap * gap / (2.0 * kc2)                    # eq. (20): rho (kc^2-|z1|^2)^2 ...
             + xi / 2.0                                       # eq. (20): xi1 z1 / (2 |z1|^2)
             + r2b / xi)                                      # eq. (20): (rho^2 - b/sigma) ...
        if cfg.gain_budget:
            w = N / (self.g1_max - mu)                        # secant gain g = g1_max ...
            w_min = zz + (1e-3 * kc) ** 2
            if w_min.real > w.real:                           # ... or below it (large |z1|)
                w = w_min
        else:
            w = zz + cfg.iota ** 2
        g = mu + N / w                                        # eq. (20) gains, damped 1/|z1|^2
        return g, xi, w - zz

    def _shape(self, g, zz):
        """Braking-consistent factor: |g z1| limited smoothly to sqrt(2 a_b |z1|)."""
        vb2 = 2.0 * self.a_brake * cmath.sqrt(zz + (0.01 * self.config.eps) ** 2)
        return g / cmath.sqrt(1.0 + g * g * zz / vb2)

    # ----------------------------------------------------------------- step 1
    def _step1(self, t, x1, x2, ref, update=True):
        """Virtual control upsilon1, its time derivative and the step-1 signals."""
        cfg = self.config
        tt = t - self.t0
        sg, rho_c, b_s, kc_c, mu_c = self._time_terms(t)
        delta, ddelta, dddelta = self.bt.delta_all(tt)
        e1 = x1 - ref.x1d
        z1 = e1 + delta                                        # z1 = e1 + delta_kc (Step 1)
        z1d = x2 - ref.dx1d + ddelta                           # z1' along the measured x2
        zz = float(z1 @ z1)
        zzd = 2.0 * float(z1 @ z1d)
        kc = kc_c.real
        if not zz < (_R_MAX * kc) ** 2:                        # outside the barrier: clamp
            zz_safe = (_R_MAX * kc) ** 2
            z1g = z1 * math.sqrt(zz_safe / zz)
            zz, zzd = zz_safe, 0.0
        else:
            z1g = z1
        zz_c = complex(zz, _H * zzd)
        g_c, xi_c, iota2 = self._gain1(zz_c, rho_c, b_s, kc_c, mu_c)
        if cfg.velocity_shaping:
            g_c = self._shape(g_c, zz_c)
        xi1 = xi_c.real
        ff = ref.dx1d - ddelta                                 # x1d' - delta_kc'
        ffd = ref.ddx1d - dddelta
        if cfg.known_input_gain:
            g, gd = g_c.real, g_c.imag / _H
            ups1 = ff - g * z1g                                # upsilon1 (departure 1)
            ups1_dot = ffd - gd * z1g - g * z1d                # exact d upsilon1 / dt
        else:
            ups1, ups1_dot = self._ups1_paper(z1g, z1d, ff, ffd, g_c, xi1, zz_c,
                                              rho_c.real, update)
        return (ups1, ups1_dot, z1, z1g, e1, delta, kc, xi1, rho_c.real, sg, g_c.real,
                iota2.real)

    def virtual_control(self, t: float, x1: npt.ArrayLike, x2: npt.ArrayLike,
                        ref: Reference) -> Tuple[np.ndarray, np.ndarray]:
        """Return (upsilon1, d upsilon1/dt) at t (s) for state (x1, x2), without side effects."""
        out = self._step1(t, np.asarray(x1, dtype=float), np.asarray(x2, dtype=float), ref,
                          update=False)
        return out[0], out[1]

    # ----------------------------------------------------------------- step
    def step(self, t: float, x1: npt.ArrayLike, x2: npt.ArrayLike,
             ref: Reference) -> ControlStep:
        """Compute tau (N m) at time t (s) from joint angles x1 (rad), velocities x2 (rad/s)."""
        if self.compiled:
            return self._step_compiled(t, x1, x2, ref)
        cfg = self.config
        x1 = np.asarray(x1, dtype=float)
        x2 = np.asarray(x2, dtype=float)
        if self.delay and cfg.delay_compensation == 'predict' and self.model is not None:
            for tau_k in self._tau_hist[-self.delay:]:          # the commands sent since
                x1, x2 = self._predictor.integrate(x1, x2, tau_k - self.f_hat, cfg.dt)
        (ups1, ups1_dot, z1, z1g, e1, delta, kc, xi1, rho, sg, g1,
         iota2) = self._step1(t, x1, x2, ref)
        e2 = x2 - ref.dx1d
        if not cfg.exact_derivative:
            if self._prev_ups1 is None or self._last_t is None or t <= self._last_t:
                ups1_dot = np.zeros(self.n)
            else:
                ups1_dot = (ups1 - self._prev_ups1) / (t - self._last_t)
        self._prev_ups1 = ups1
        z2 = x2 - ups1                                         # z2 = x2 - upsilon1 (Step 2)
        z2z2 = float(z2 @ z2)
        if cfg.gain_budget:
            iota2_2 = rho * rho / max(self.k2_max - rho / 2.0, 1e-9)
        else:
            iota2_2 = cfg.iota ** 2
        k2 = rho / 2.0 + rho * rho / (z2z2 + iota2_2)          # eq. (37): rho/2 + rho^2/|z2|^2
        if cfg.model_based:
            tau = self._step2_model(x1, x2, z1g, z2, ups1_dot, xi1, k2, rho,
                                    z2z2 <= 4.0 * iota2_2)
        else:
            tau = self._step2_free(x1, x2, z1g, z2, ups1_dot, xi1, k2, rho)
        lim = self.torque_limit
        if (np.abs(tau) > lim).any():
            self.saturated += 1
            tau = np.minimum(np.maximum(tau, -lim), lim)
        self._tau_hist.append(tau)
        if len(self._tau_hist) > max(self.delay, 1):
            del self._tau_hist[0]
        self._last_t = t
        self.steps += 1
        lower = -kc - delta
        upper = kc - delta
        return ControlStep(tau, z1, e1, e2, kc, delta, lower, upper, rho, sg,
                           {'xi1': xi1, 'z2': z2, 'k2': k2, 'g1': g1,
                            'iota1': math.sqrt(abs(iota2)), 'f_hat': self.f_hat})

    def _step_compiled(self, t, x1, x2, ref):
        """:meth:`step` by ``controller_kernel.practical_step2`` (same arithmetic)."""
        if self._reuse is None or list(map(_refcount, self._reuse)) != self._counts:
            self._new_output()      # the last step (or one of its arrays) is still held
        step, asarray = self._step, np.asarray
        _practical_step2(float(t), asarray(x1, dtype=float), asarray(x2, dtype=float),
                         asarray(ref.x1d, dtype=float), asarray(ref.dx1d, dtype=float),
                         asarray(ref.ddx1d, dtype=float), self._ks, self._kp, self._out)
        kc, rho, sg, xi1, k2, g1, iota1, saturated = self._scalars.tolist()
        if saturated:
            self.saturated += 1
        self.steps += 1
        self._last_t = t
        _set_kc(step, kc)
        _set_rho(step, rho)
        _set_sigma(step, sg)
        extra = self._extra
        extra['xi1'], extra['k2'], extra['g1'], extra['iota1'] = xi1, k2, g1, iota1
        return step

    def _new_output(self):
        """
        Make the kernel's output buffer and the ControlStep on its views (``_step_compiled``).

        The step refills them while their reference counts (``sys.getrefcount``) are those they
        had when built: a step, array, view or dict still held by a caller keeps its values.
        """
        out = _empty(_N_OUT)
        views = tau, z1, e1, e2, delta, lower, upper, z2, f_hat = [out[j:j + 2] for j in
                                                                   range(0, 18, 2)]
        self._out, self._scalars, self.f_hat = out, out[18:], f_hat
        self._extra = extra = {'xi1': 0.0, 'z2': z2, 'k2': 0.0, 'g1': 0.0, 'iota1': 0.0,
                               'f_hat': f_hat}
        self._step = make_control_step(tau, z1, e1, e2, 0.0, delta, lower, upper, 0.0, 0.0,
                                       extra)
        self._reuse = [out, self._step, extra, *views]
        del out, views, tau, z1, e1, e2, delta, lower, upper, z2, f_hat, extra
        self._counts = list(map(_refcount, self._reuse))

    def applied(self, u: npt.ArrayLike) -> None:
        """
        Tell the controller the command actually held (after the trigger), for the predictor.

        Call once per step after ``step``; without it the predictor assumes tau was applied.
        """
        if self.compiled:
            if not self._predicts:   # the history is never read: nothing to correct
                return
            ks = self._ks
            n = int(ks[_ck.S_HIST_N])
            if n:
                u0, u1 = np.asarray(u, dtype=float).tolist()
                j = _ck.S_HIST + 2 * n - 2
                ks[j], ks[j + 1] = u0, u1
            return
        if self._tau_hist:
            self._tau_hist[-1] = np.array(u, dtype=float)

    def _ups1_paper(self, z1, z1d, ff, ffd, g_c, xi1, zz_c, rho, update):
        """
        Eq. (19) norm-matching virtual control with adaptive a1 hat (eq. 21), exact derivative.

        upsilon1 = -a1^2 |v|^2 z1 / sqrt(a1^2 |v|^2 |z1|^2 + eps1^2) with v the eq. (20) vector
        (theta1 psi1 = 0 for a robot: x1' = x2 has no disturbance).
        """
        cfg = self.config
        g, gd = g_c.real, g_c.imag / _H
        v = g * z1 - ff                                        # upsilon1 of eq. (20)
        vd = gd * z1 + g * z1d - ffd
        vv = float(v @ v)
        vvd = 2.0 * float(v @ vd)
        a1_dot = cfg.sigma_a1 * xi1 * float(z1 @ v) - rho * self.a1_hat   # eq. (21)
        a1_c = complex(self.a1_hat, _H * a1_dot)
        vv_c = complex(vv, _H * vvd)
        e1sq = cfg.epsilon1 ** 2
        nscale = -(a1_c * a1_c * vv_c) / cmath.sqrt(a1_c * a1_c * vv_c * zz_c + e1sq)  # eq. (19)
        if update:
            self.a1_hat = min(max(self.a1_hat + cfg.dt * a1_dot, 0.0), cfg.a_hat_max)
        return nscale.real * z1, (nscale.imag / _H) * z1 + nscale.real * z1d

    def _step2_model(self, x1, x2, z1, z2, ups1_dot, xi1, k2, rho, linear):
        """
        Certainty equivalence on M, C, G (departure 2) with the eq. (37) terms.

        ``linear``: z2 is inside the damped (linear) region |z2| <= 2 iota2; with
        ``conditional_adaptation`` the estimate f_hat is updated only there and only while tau
        does not saturate (anti-windup by conditional integration, Astrom & Hagglund 1995,
        "PID Controllers", sec. 3.5), so transients the loop cannot follow are not integrated.
        """
        cfg = self.config
        m, d = self._pm, self._pd
        M = pin.crba(m, d, x1)                                 # upper triangle filled
        M[self._il] = M.T[self._il]
        nle = pin.nonLinearEffects(m, d, x1, x2)
        xi_c = min(xi1, self.g1_max * self.k2_max)             # cross term within the PD budget
        acc = ups1_dot - xi_c * z1 - k2 * z2                   # varpi_2 - xi1 z1 - k2 z2, eq. (37)
        base = nle + self.f_hat
        tau_acc = M @ acc
        tau = tau_acc + base
        lim = self.torque_limit
        saturating = bool((np.abs(tau) > lim).any())
        if saturating and cfg.direction_preserving:
            tau = base + self._scale_into(tau_acc, base, lim) * tau_acc
        if cfg.disturbance_estimate != 'off' and self.gamma_n > 0 and not (
                cfg.conditional_adaptation and (saturating or not linear)):
            fd = -self.gamma_n * (M @ z2)                      # M^-1 f_hat' = -gamma_n z2
            if cfg.disturbance_estimate == 'leakage':
                fd = fd - rho * self.f_hat                     # sigma-modification, eq. (38)
            f_new = self.f_hat + cfg.dt * fd
            if cfg.disturbance_estimate == 'projection':
                f_new = np.clip(f_new, -self.d_max, self.d_max)  # projection on |f_hat_j| <= d_max
            self.f_hat = f_new
        return tau

    @staticmethod
    def _scale_into(v, base, lim):
        """
        Largest s in [0, 1] with |base + s v| <= lim per joint (0 if base alone exceeds it).

        Direction-preserving torque limit: the acceleration demand is scaled as a whole, not
        clipped per joint, so that M^-1 (tau - base) keeps its direction (input scaling;
        Dahl & Nielsen 1990, IEEE TRA 6(3), "Torque-limited path following by online
        trajectory time scaling").
        """
        s = 1.0
        for vj, bj, lj in zip(v, base, lim):
            if vj > 0.0:
                s = min(s, (lj - bj) / vj)
            elif vj < 0.0:
                s = min(s, (-lj - bj) / vj)
        return max(s, 0.0)

    def _step2_free(self, x1, x2, z1, z2, ups1_dot, xi1, k2, rho):
        """Model-free eqs. (36)-(38): tau = -a2^2 |v|^2 z2 / sqrt(a2^2 |v|^2 |z2|^2 + eps^2)."""
        cfg = self.config
        z2z2 = float(z2 @ z2)
        xbar2 = float(x1 @ x1 + x2 @ x2)
        e2sq = cfg.epsilon2 ** 2
        psi = np.array([1.0 / math.sqrt(z2z2 + e2sq),                    # bounded part
                        xbar2 / math.sqrt(z2z2 * xbar2 + e2sq)])         # |x|-proportional
        th_psi = (self.theta_hat @ psi) * z2                              # theta2 hat psi2
        v = th_psi - ups1_dot + xi1 * z1 + k2 * z2                        # upsilon2, eq. (37)
        vv = float(v @ v)
        a2 = self.a2_hat
        tau = -(a2 * a2 * vv) * z2 / math.sqrt(a2 * a2 * vv * z2z2 + e2sq)   # eq. (36)
        a2_dot = cfg.sigma_a2 * float(z2 @ v) - rho * a2                 # eq. (38)
        th_dot = cfg.sigma_theta * float(z2z2) * psi - rho * self.theta_hat  # eq. (38)
        if cfg.disturbance_estimate == 'off':
            th_dot = np.zeros(2)
        self.a2_hat = min(max(a2 + cfg.dt * a2_dot, 0.0), cfg.a_hat_max)
        self.theta_hat = np.clip(self.theta_hat + cfg.dt * th_dot, 0.0, 1e4)
        return tau
