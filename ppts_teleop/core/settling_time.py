"""
The admissible settling time of the sampled practical loop: how small T may be.

A settling time T is admissible when the sampled loop, within its torque limit and gain budgets,
can bring |z1| from its initial value into the eps-ball by T (docs/practical_controller.md).
:class:`SettlingTime` holds what that depends on (braking deceleration, loop gains, feedback
delay) and gives T_min; :class:`~ppts_teleop.core.controller_practical.PracticalController`
refuses a T below it.
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.constraints import BiasTransformation
from ppts_teleop.core.errors import ConfigError, InadmissibleSettlingTime
from ppts_teleop.core.practical_config import PracticalConfig
from ppts_teleop.core.reference import Reference
from ppts_teleop.core.robot_model import RobotModel

__all__ = ['SettlingTime', 'loop_gains', 'model_bounds']


def loop_gains(cfg: PracticalConfig) -> Tuple[float, float]:
    """
    Return (g1_max, k2_max) (1/s): the linear-region loop gains budget1/dt and budget2/dt.

    With ``delay_compensation = 'derate'`` both are divided by (1 + feedback_delay_steps).
    """
    d = cfg.feedback_delay_steps
    derate = (1.0 + d) if (cfg.delay_compensation == 'derate' and d > 0) else 1.0
    return cfg.budget1 / (cfg.dt * derate), cfg.budget2 / (cfg.dt * derate)


def model_bounds(model: Optional[RobotModel], n: int) -> Tuple[float, float, float]:
    """Return (min inertia, max inertia (kg m^2), max |gravity torque| (N m)) of the model."""
    if model is None:
        return (1.0, 1.0, 0.0)
    lo, hi = model.inertia_bounds(samples=64, seed=0)
    rng = np.random.default_rng(1)
    gmax = 0.0
    for _ in range(64):
        q = rng.uniform(-np.pi, np.pi, n)
        gmax = max(gmax, float(np.max(np.abs(model.gravity(q)))))
    return (lo, hi, gmax)


@dataclass(frozen=True)
class SettlingTime:
    """
    The admissible-T analysis of one configured loop (units: rad, rad/s, rad/s^2, s, N m).

    ``a_brake`` is the braking deceleration the torque limit leaves, ``g1_max``/``k2_max`` the
    loop gains, ``inertia`` the (min, max, gravity) bounds of :func:`model_bounds`.
    """

    config: PracticalConfig
    torque_limit: float
    inertia: Tuple[float, float, float]
    a_brake: float
    g1_max: float
    k2_max: float
    initial_error_bound: float

    @classmethod
    def of(cls, cfg: PracticalConfig, torque_limit: npt.ArrayLike, d_max: float,
           model: Optional[RobotModel], kc0: float) -> 'SettlingTime':
        """
        Analyse ``cfg`` with the torque limits (N m), disturbance bound d_max (N m) and model.

        a_b = brake_share (limit - gravity - d_max) / max inertia; kc0 (rad) is the initial
        error bound unless the config gives one.
        """
        limit = float(np.min(torque_limit))
        inertia = model_bounds(model, cfg.n)
        lo, hi, gmax = inertia
        spare = limit - gmax - d_max
        if spare <= 0:
            raise ConfigError(f'torque limit {limit:.4g} N m does not exceed '
                              f'gravity {gmax:.4g} + disturbance bound {d_max:.4g} N m')
        g1_max, k2_max = loop_gains(cfg)
        z0 = cfg.initial_error_bound if cfg.initial_error_bound is not None else kc0
        return cls(cfg, limit, inertia, cfg.brake_share * spare / hi, g1_max, k2_max, z0)

    def min_settling_time(self, initial_error: Optional[float] = None,
                          initial_velocity: Optional[float] = None) -> float:
        """
        Smallest T (s) this sampled loop can honour from |z1(0)| = initial_error (rad).

        T_min = (1 + d) dt + v0 / a_b + 2 sqrt(D / a_b) + ln(z_lin / eps)^+ / g1 + 4 / k2
        with D = |z1(0)| - eps + v0^2 / (2 a_b) (distance to the eps-ball, plus the overshoot of
        an initial velocity v0 away from it), a_b the braking deceleration the torque limit
        leaves (see a_brake), z_lin = 2 a_b / g1^2 the error where the braking curve meets the
        linear region of gain g1 = budget1/dt, k2 = budget2/dt; the rest-to-rest time
        2 sqrt(D/a_b) is multiplied by 1.5 for the smooth (not bang-bang) shaping (measured
        margin, see docs/practical_controller.md).
        """
        cfg = self.config
        z0 = self.initial_error_bound if initial_error is None else float(initial_error)
        v0 = cfg.initial_velocity_bound if initial_velocity is None else float(initial_velocity)
        ab = self.a_brake
        dist = max(z0 - cfg.eps, 0.0) + v0 * v0 / (2.0 * ab)
        g1, k2 = self.g1_max, self.k2_max
        z_lin = 2.0 * ab / (g1 * g1)
        t = (1 + cfg.feedback_delay_steps) * cfg.dt + v0 / ab + 2.0 * math.sqrt(dist / ab)
        if z_lin > cfg.eps:
            t += math.log(z_lin / cfg.eps) / g1
        return t + 4.0 / k2

    def check_config(self) -> None:
        """Raise InadmissibleSettlingTime if the configured T is below min_settling_time."""
        cfg = self.config
        t_min = self.min_settling_time()
        if cfg.T < t_min:
            raise InadmissibleSettlingTime(
                f'T = {cfg.T:.4g} s is below the admissible settling time {t_min:.4g} s of '
                f'this sampled loop (dt = {cfg.dt:g} s, torque limit '
                f'{self.torque_limit:.4g} N m, inertia up to {self.inertia[1]:.4g} '
                f'kg m^2, initial |z1| up to {self.initial_error_bound:.4g} rad); see '
                f'min_settling_time()')

    def start_margin(self, bt: BiasTransformation, x1: npt.ArrayLike, x2: npt.ArrayLike,
                     ref: Reference) -> Tuple[float, float, float]:
        """
        Return (|z1(0)|, outward speed v0, T_min) for a start from (x1, x2) under ``bt``.

        v0 = max(0, z1' . z1 / |z1|) (rad/s) is the speed away from the eps-ball.
        """
        delta, ddelta, _ = bt.delta_all(0.0)
        z1 = np.asarray(x1, dtype=float) - ref.x1d + delta
        z1d = np.asarray(x2, dtype=float) - ref.dx1d + ddelta
        nz = float(np.linalg.norm(z1))
        v0 = max(0.0, float(z1 @ z1d) / nz) if nz > 0 else 0.0
        return nz, v0, self.min_settling_time(nz, v0)

    def check_start(self, bt: BiasTransformation, x1: npt.ArrayLike, x2: npt.ArrayLike,
                    ref: Reference) -> float:
        """
        Refuse a start whose T is below the admissible settling time or outside kc(0).

        Raises InadmissibleSettlingTime (a ConfigError) with the reason; returns T_min (s).
        """
        nz, v0, t_min = self.start_margin(bt, x1, x2, ref)
        kc0 = bt.kc(0.0)
        if not nz < kc0:
            raise InadmissibleSettlingTime(
                f'initial |z1| = {nz:.4g} rad is not inside the barrier kc(0) = {kc0:.4g} rad')
        cfg = self.config
        if cfg.T < t_min:
            raise InadmissibleSettlingTime(
                f'T = {cfg.T:.4g} s is below the admissible {t_min:.4g} s from '
                f'|z1(0)| = {nz:.4g} rad moving out at {v0:.3g} rad/s (dt = '
                f'{cfg.dt:g} s, braking {self.a_brake:.4g} rad/s^2)')
        return t_min
