"""
Compiled step of the practical PPTS controller for 2 joints (numba, scalar code).

The same arithmetic, in the same order, as the NumPy/pinocchio reference in
``controller_practical`` (``PracticalController.step`` with ``compiled=False``): predictor over
the feedback delay, time terms of sigma and kc with their complex-step derivatives, Step 1
(eq. 20 gains, Remark 5 damping, gain budget, velocity shaping), Step 2 by certainty
equivalence on the closed-form M, C, G of ``dynamics2`` (eq. 37), the disturbance estimate
(eq. 38 leakage or projection) and the torque clip.  Covered: ``known_input_gain`` and
``model_based`` on, every other option either way; other configurations use the reference.

The controller's state lives in one array ``s`` (see ``S_*``), its constants in ``p``
(``P_*``, filled by :func:`pack`).  Agreement with the reference to 1e-12 is tested in
test/core/test_controller_kernel.py.
"""
import cmath
import math
from typing import Optional, TYPE_CHECKING

import numpy as np

from ppts_teleop.core.dynamics2 import _nle_terms, midpoint2, Planar2
from ppts_teleop.core.numerics import kernel

if TYPE_CHECKING:
    from ppts_teleop.core.controller_practical import PracticalController

__all__ = ['N_OUT', 'N_STATE', 'MAX_DELAY', 'pack', 'practical_step2', 'supports']

MAX_DELAY = 10
# state s
S_T0, S_FHAT, S_PREV, S_HAS_PREV, S_LAST_T, S_HAS_LAST, S_HIST_N, S_HIST = 0, 1, 3, 5, 6, 7, 8, 9
N_STATE = S_HIST + 2 * MAX_DELAY
N_OUT = 26
# constants p
(P_T, P_ALPHA, P_A, P_B, P_IOS2, P_EPS1, P_KC_AMP, P_KC_RATE, P_KC_FLOOR, P_D_AMP, P_D_RATE,
 P_D_RATE2, P_D_FLOOR, P_ONE_RATE, P_BUDGET, P_G1_MAX, P_IOTA2, P_SHAPING, P_A_BRAKE, P_SHAPE2,
 P_EXACT, P_K2_MAX, P_XI_CAP, P_LIM, P_DIRECTION, P_DIST, P_GAMMA_N, P_DT, P_D_MAX, P_COND,
 P_DELAY, P_PREDICT, P_H, P_R_MAX, P_S_MAX, P_K) = (
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 13, 15, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 29, 30,
    31, 32, 33, 34, 35, 36, 37, 38, 39, 40)
N_PARAMS = P_K + 17
_DIST = {'off': 0.0, 'leakage': 1.0, 'projection': 2.0}


def supports(ctl: 'PracticalController', planar2: Optional[Planar2]) -> bool:
    """Return True when the kernel covers controller ``ctl`` (closed form ``planar2`` or None)."""
    cfg = ctl.config
    return (planar2 is not None and ctl.n == 2 and cfg.known_input_gain and cfg.model_based
            and ctl.bt._exp and ctl.delay <= MAX_DELAY)


def pack(ctl: 'PracticalController', planar2: Planar2, h: float, r_max: float,
         s_max: float) -> np.ndarray:
    """Constants p of controller ``ctl`` (values computed exactly as the reference does)."""
    cfg = ctl.config
    design = ctl.design
    bt = ctl.bt
    p = np.zeros(N_PARAMS)
    p[P_T], p[P_ALPHA], p[P_A], p[P_B] = cfg.T, design.alpha, design.a, design.b
    p[P_IOS2], p[P_EPS1] = cfg.iota_sigma ** 2, cfg.epsilon1
    kc = bt._kc
    p[P_KC_AMP], p[P_KC_RATE], p[P_KC_FLOOR] = kc.amplitude, kc.rate, kc.floor
    p[P_D_AMP:P_D_AMP + 2] = bt._amp
    p[P_D_RATE:P_D_RATE + 2] = bt._rate
    p[P_D_RATE2:P_D_RATE2 + 2] = bt._rate ** 2
    p[P_D_FLOOR:P_D_FLOOR + 2] = bt._floor
    p[P_ONE_RATE] = float(bt._one_rate)
    p[P_BUDGET], p[P_G1_MAX], p[P_IOTA2] = float(cfg.gain_budget), ctl.g1_max, cfg.iota ** 2
    p[P_SHAPING], p[P_A_BRAKE] = float(cfg.velocity_shaping), ctl.a_brake
    p[P_SHAPE2] = (0.01 * cfg.eps) ** 2
    p[P_EXACT], p[P_K2_MAX] = float(cfg.exact_derivative), ctl.k2_max
    p[P_XI_CAP] = ctl.g1_max * ctl.k2_max
    p[P_LIM:P_LIM + 2] = ctl.torque_limit
    p[P_DIRECTION], p[P_DIST] = float(cfg.direction_preserving), _DIST[cfg.disturbance_estimate]
    p[P_GAMMA_N], p[P_DT], p[P_D_MAX] = ctl.gamma_n, cfg.dt, ctl.d_max
    p[P_COND] = float(cfg.conditional_adaptation)
    p[P_DELAY] = ctl.delay
    p[P_PREDICT] = float(cfg.delay_compensation == 'predict')
    p[P_H], p[P_R_MAX], p[P_S_MAX] = h, r_max, s_max
    p[P_K:P_K + 17] = planar2.k
    return p


@kernel
def _scale_into(v0, v1, b0, b1, l0, l1):
    """Largest s in [0, 1] with |b + s v| <= l per joint (PracticalController._scale_into)."""
    s = 1.0
    if v0 > 0.0:
        s = min(s, (l0 - b0) / v0)
    elif v0 < 0.0:
        s = min(s, (-l0 - b0) / v0)
    if v1 > 0.0:
        s = min(s, (l1 - b1) / v1)
    elif v1 < 0.0:
        s = min(s, (-l1 - b1) / v1)
    return max(s, 0.0)


@kernel
def practical_step2(t: float, x1: np.ndarray, x2: np.ndarray, x1d: np.ndarray, dx1d: np.ndarray,
                    ddx1d: np.ndarray, s: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """
    One control period at t (s) from x1 (rad), x2 (rad/s) and the reference; updates s.

    Writes out (N_OUT): tau, z1, e1, e2, delta_kc, lower, upper, z2, f_hat (two entries each),
    then kc, rho, sigma, xi1, k2, g1, iota1 and 1.0 if tau was clipped (else 0.0).
    """
    H = p[P_H]
    k = p[P_K:P_K + 17]
    t0 = s[S_T0]
    q1, q2, w1, w2 = x1[0], x1[1], x2[0], x2[1]
    delay = int(p[P_DELAY])
    n_hist = int(s[S_HIST_N])
    if delay > 0 and p[P_PREDICT] != 0.0:                   # predictor over the delay (RK2)
        for i in range(max(n_hist - delay, 0), n_hist):
            u1 = s[S_HIST + 2 * i] - s[S_FHAT]
            u2 = s[S_HIST + 2 * i + 1] - s[S_FHAT + 1]
            q1, q2, w1, w2 = midpoint2(k, q1, q2, w1, w2, u1, u2, p[P_DT], 1)
    # ---- time terms: sigma (eq. 2), rho, b/sigma, kc, mu_c (eq. 15), value + i H derivative
    tt = t - t0
    t_T = t0 + p[P_T]
    al = p[P_ALPHA]
    if t < t_T:
        e = math.exp(al * (t_T - t))
        sg, sgd = e - 1.0, -al * e
        s_c = complex(sg, H * sgd)
        abs_rate = al * (s_c + 1.0)
    else:
        e = math.exp(al * (t - t_T))
        sg, sgd = e, al * e
        s_c = complex(sg, H * sgd)
        abs_rate = al * s_c
    inv_s = s_c / (s_c * s_c + p[P_IOS2])                   # damped 1/sigma (Remark 5)
    rho_c = p[P_A] + abs_rate * inv_s                       # rho = a + |sigma'| / sigma
    b_s = p[P_B] * inv_s
    ekc = p[P_KC_AMP] * math.exp(-p[P_KC_RATE] * tt)
    r = p[P_KC_RATE]
    kc, kcd, kcdd = ekc + p[P_KC_FLOOR], -r * ekc, r * r * ekc
    kc_c = complex(kc, H * kcd)
    kcd_c = complex(kcd, H * kcdd)
    qk = kcd_c / kc_c
    mu = cmath.sqrt(qk * qk + p[P_EPS1])                    # eq. (15)
    # ---- delta_kc and its derivatives (bias transformation, Remark 7)
    if p[P_ONE_RATE] != 0.0:
        ex = math.exp(-p[P_D_RATE] * tt)
        e0, e1_ = p[P_D_AMP] * ex, p[P_D_AMP + 1] * ex
    else:
        e0 = p[P_D_AMP] * math.exp(-p[P_D_RATE] * tt)
        e1_ = p[P_D_AMP + 1] * math.exp(-p[P_D_RATE + 1] * tt)
    d0, d1 = e0 + p[P_D_FLOOR], e1_ + p[P_D_FLOOR + 1]
    dd0, dd1 = -p[P_D_RATE] * e0, -p[P_D_RATE + 1] * e1_
    ddd0, ddd1 = p[P_D_RATE2] * e0, p[P_D_RATE2 + 1] * e1_
    # ---- Step 1
    ea, eb = q1 - x1d[0], q2 - x1d[1]
    z1a, z1b = ea + d0, eb + d1                             # z1 = e1 + delta_kc
    z1da, z1db = w1 - dx1d[0] + dd0, w2 - dx1d[1] + dd1
    zz = z1a * z1a + z1b * z1b
    zzd = 2.0 * (z1a * z1da + z1b * z1db)
    zmax = (p[P_R_MAX] * kc) ** 2
    if not zz < zmax:                                       # outside the barrier: clamp
        f = math.sqrt(zmax / zz)
        zga, zgb = z1a * f, z1b * f
        zz, zzd = zmax, 0.0
    else:
        zga, zgb = z1a, z1b
    zz_c = complex(zz, H * zzd)
    kc2 = kc_c * kc_c
    gap = kc2 - zz_c
    sr = zz_c / gap
    if sr.real > p[P_S_MAX]:
        sr = complex(p[P_S_MAX], sr.imag)
    xi = kc2 * kc2 * cmath.exp(sr) / (gap * gap)             # eq. (14)
    r2b = rho_c * rho_c - b_s
    N = rho_c * gap * gap / (2.0 * kc2) + xi / 2.0 + r2b / xi  # eq. (20) numerators
    if p[P_BUDGET] != 0.0:
        w = N / (p[P_G1_MAX] - mu)
        c = 1e-3 * kc_c
        w_min = zz_c + c * c
        if w_min.real > w.real:
            w = w_min
    else:
        w = zz_c + p[P_IOTA2]
    g_c = mu + N / w                                        # eq. (20) gains, damped 1/|z1|^2
    iota2 = (w - zz_c).real
    if p[P_SHAPING] != 0.0:                                 # braking curve sqrt(2 a_b |z1|)
        vb2 = 2.0 * p[P_A_BRAKE] * cmath.sqrt(zz_c + p[P_SHAPE2])
        g_c = g_c / cmath.sqrt(1.0 + g_c * g_c * zz_c / vb2)
    xi1 = xi.real
    g, gd = g_c.real, g_c.imag / H
    ua = dx1d[0] - dd0 - g * zga                            # upsilon1 (departure 1)
    ub = dx1d[1] - dd1 - g * zgb
    uda = ddx1d[0] - ddd0 - gd * zga - g * z1da             # exact d upsilon1 / dt
    udb = ddx1d[1] - ddd1 - gd * zgb - g * z1db
    rho = rho_c.real
    if p[P_EXACT] == 0.0:
        if s[S_HAS_PREV] == 0.0 or s[S_HAS_LAST] == 0.0 or t <= s[S_LAST_T]:
            uda, udb = 0.0, 0.0
        else:
            uda = (ua - s[S_PREV]) / (t - s[S_LAST_T])
            udb = (ub - s[S_PREV + 1]) / (t - s[S_LAST_T])
    s[S_PREV], s[S_PREV + 1], s[S_HAS_PREV] = ua, ub, 1.0
    # ---- Step 2 (eq. 37) by certainty equivalence on M, C, G
    z2a, z2b = w1 - ua, w2 - ub                             # z2 = x2 - upsilon1
    z2z2 = z2a * z2a + z2b * z2b
    if p[P_BUDGET] != 0.0:
        iota2_2 = rho * rho / max(p[P_K2_MAX] - rho / 2.0, 1e-9)
    else:
        iota2_2 = p[P_IOTA2]
    k2 = rho / 2.0 + rho * rho / (z2z2 + iota2_2)          # eq. (37): rho/2 + rho^2/|z2|^2
    m11, m12, m22, n1, n2 = _nle_terms(k, q1, q2, w1, w2)
    xi_c = min(xi1, p[P_XI_CAP])
    acc0 = uda - xi_c * zga - k2 * z2a                      # varpi_2 - xi1 z1 - k2 z2
    acc1 = udb - xi_c * zgb - k2 * z2b
    f0, f1 = s[S_FHAT], s[S_FHAT + 1]
    base0, base1 = n1 + f0, n2 + f1
    ta0, ta1 = m11 * acc0 + m12 * acc1, m12 * acc0 + m22 * acc1
    tau0, tau1 = ta0 + base0, ta1 + base1
    l0, l1 = p[P_LIM], p[P_LIM + 1]
    saturating = abs(tau0) > l0 or abs(tau1) > l1
    if saturating and p[P_DIRECTION] != 0.0:
        sc = _scale_into(ta0, ta1, base0, base1, l0, l1)
        tau0, tau1 = base0 + sc * ta0, base1 + sc * ta1
    mode = p[P_DIST]
    if mode != 0.0 and p[P_GAMMA_N] > 0.0 and not (
            p[P_COND] != 0.0 and (saturating or not z2z2 <= 4.0 * iota2_2)):
        gn = -p[P_GAMMA_N]
        fd0 = gn * (m11 * z2a + m12 * z2b)                  # M^-1 f_hat' = -gamma_n z2
        fd1 = gn * (m12 * z2a + m22 * z2b)
        if mode == 1.0:
            fd0, fd1 = fd0 - rho * f0, fd1 - rho * f1       # sigma-modification, eq. (38)
        f0, f1 = f0 + p[P_DT] * fd0, f1 + p[P_DT] * fd1
        if mode == 2.0:
            dm = p[P_D_MAX]
            f0, f1 = min(max(f0, -dm), dm), min(max(f1, -dm), dm)
        s[S_FHAT], s[S_FHAT + 1] = f0, f1
    saturated = abs(tau0) > l0 or abs(tau1) > l1
    if saturated:
        tau0, tau1 = min(max(tau0, -l0), l0), min(max(tau1, -l1), l1)
    keep = max(delay, 1)                                    # the commands for the predictor
    if n_hist >= keep:
        for i in range(keep - 1):
            s[S_HIST + 2 * i] = s[S_HIST + 2 * i + 2]
            s[S_HIST + 2 * i + 1] = s[S_HIST + 2 * i + 3]
        n_hist = keep - 1
    s[S_HIST + 2 * n_hist], s[S_HIST + 2 * n_hist + 1] = tau0, tau1
    s[S_HIST_N] = n_hist + 1
    s[S_LAST_T], s[S_HAS_LAST] = t, 1.0
    out[0], out[1], out[2], out[3], out[4], out[5] = tau0, tau1, z1a, z1b, ea, eb
    out[6], out[7], out[8], out[9] = w1 - dx1d[0], w2 - dx1d[1], d0, d1
    out[10], out[11], out[12], out[13] = -kc - d0, -kc - d1, kc - d0, kc - d1
    out[14], out[15], out[16], out[17] = z2a, z2b, s[S_FHAT], s[S_FHAT + 1]
    out[18], out[19], out[20], out[21], out[22] = kc, rho, sg, xi1, k2
    out[23], out[24], out[25] = g, math.sqrt(abs(iota2)), 1.0 if saturated else 0.0
