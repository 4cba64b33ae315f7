"""
Parameters of the practical PPTS controller: :class:`PracticalConfig` and its dict/YAML reading.

The installed ``config/controller_practical.yaml`` documents the defaults. The law is
:mod:`ppts_teleop.core.controller_practical`.

Departures (each a config flag, each switched off alone in test/core/test_controller_practical.py;
docs/practical_controller.md tabulates what breaks):

1. ``known_input_gain`` - Step 1 uses the known input gain A1 = I of a robot and delivers the
   feedforward directly: upsilon1 = x1d' - delta_kc' - g(z1, t) z1 with g the eq. (20) gains,
   instead of the norm-matching form (19) with an adaptive a1 (backstepping with a known
   virtual-input gain; Krstic, Kanellakopoulos & Kokotovic 1995, "Nonlinear and Adaptive
   Control Design", ch. 2).  Off: eq. (19) with the adaptive a1 hat of eq. (21).
2. ``model_based`` - Step 2 by certainty equivalence on the nominal model M, C, G (pinocchio):
   tau = M (varpi_2 - xi1 z1 - k2 z2) + C x2 + G + f_hat (computed torque inside
   backstepping; Slotine & Li 1991, "Applied Nonlinear Control", sec. 9.3).  Off: the
   model-free norm-matching form of eqs. (36)-(38).
3. ``gain_budget`` - the damping thresholds iota1, iota2 of Remark 5 chosen each sample so that
   the linear-region loop gains equal budget1/dt and budget2/dt (x' = -g x under a zero-order
   hold contracts only for g dt < 2; Franklin, Powell & Workman 1998, "Digital Control of
   Dynamic Systems", ch. 4).  Off: the paper's fixed iota1 = iota2 = ``iota`` = 0.05.
4. ``exact_derivative`` - varpi_2 = d upsilon1/dt along the measured x2 computed exactly:
   analytic in the vector part, complex step on the scalar gain (Squire & Trapp 1998, SIAM
   Review 40(1), "Using complex variables to estimate derivatives of real functions").
   Off: backward difference of upsilon1 over one control period.
5. ``velocity_shaping`` - the feedback part of upsilon1 limited smoothly to the time-optimal
   braking curve sqrt(2 a_b |z1|) (a_b: the deceleration the torque limit leaves), so every
   velocity asked for can be stopped within the torque limit (bang-bang braking curve of
   time-optimal control; Kirk 1970, "Optimal Control Theory", sec. 5.3).  Off: unshaped.
6. ``disturbance_estimate`` - an adaptive estimate f_hat of the lumped disturbance torque in
   place of the bound estimates theta_hat psi: M^-1 f_hat' = -gamma_n z2 (gamma_n =
   (adapt_ratio budget2/dt)^2, normalised by the inertia) with the paper's leakage
   -rho f_hat (sigma-modification of eq. 38; Ioannou & Sun 1996, "Robust Adaptive Control",
   sec. 8.5) by default, 'projection' on |f_hat_j| <= d_max (same reference), or 'off'.
7. ``conditional_adaptation`` - f_hat adapts only while z2 is in the linear region
   (|z2| <= 2 iota2) and tau does not saturate (anti-windup by conditional integration;
   Astrom & Hagglund 1995, "PID Controllers", sec. 3.5).  Off: always adapts.
8. ``delay_compensation`` - feedback ``feedback_delay_steps`` samples old (the DDS hop):
   'predict' integrates the nominal model over the delay with the commands sent (predictor
   feedback; Smith 1957; Krstic 2009, "Delay Compensation for Nonlinear, Adaptive, and PDE
   Systems"); 'derate' divides the gain budget by (1 + delay); 'none'.

Options that are not departures by default: ``direction_preserving`` (scale the acceleration
demand into the torque limit instead of clipping per joint; Dahl & Nielsen 1990) - made no
difference in the measurements.  The torque is always clipped to the limit (the actuator does).
"""

from dataclasses import dataclass, fields, replace
import math
import os
from typing import Any, Mapping, Optional, Tuple, Union

import numpy as np

from ppts_teleop.core.constraints import (BiasTransformation, decay_triple, decay_triples,
                                          ExpDecay, Triple)
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.sigma import PPTSDesign

__all__ = ['PracticalConfig']


@dataclass(frozen=True)
class PracticalConfig:
    """
    Parameters of :class:`PracticalController` (units in brackets).

    Design (Theorem 1): T [s] settling time, eps [rad] radius on |z1| after T, a [1/s],
    alpha [1/s] (None: ln2/T), iota_sigma (damping of 1/sigma, Remark 5).
    Constraint: kc = (amplitude, rate, floor), delta_kc = one triple or one per joint.
    Sampling: dt [s] control period, feedback_delay_steps, torque_limit [N m] (None: the
    model's URDF effort limits), budget1/budget2 (loop gain x dt in the linear region of step 1
    and step 2), iota (fixed thresholds when ``gain_budget`` is off), epsilon1 (mu_c, eq. 15).
    Departures: known_input_gain, model_based, gain_budget, exact_derivative,
    velocity_shaping, disturbance_estimate ('leakage'|'projection'|'off') with adapt_ratio
    (estimator bandwidth / step-2 gain) or gamma_d (the normalised estimator gain gamma_n in
    1/s^2, overrides adapt_ratio) and d_max [N m] (projection bound; None: 0.1 x limit),
    conditional_adaptation, direction_preserving,
    delay_compensation ('predict'|'derate'|'none').
    """

    T: float = 1.0
    eps: float = 0.028
    a: float = 5.0
    alpha: Optional[float] = None
    iota_sigma: float = 0.05
    kc: Triple = (4.0, 4.6, 1e-3)
    delta_kc: Tuple[Triple, ...] = ((0.1, 4.6, 1e-3),)
    n: int = 2
    dt: float = 1e-3
    feedback_delay_steps: int = 0
    torque_limit: Optional[Tuple[float, ...]] = None
    budget1: float = 0.5
    budget2: float = 1.0
    iota: float = 0.05
    epsilon1: float = 1e-5
    brake_share: float = 0.8
    adapt_ratio: float = 0.3
    gamma_d: Optional[float] = None
    d_max: Optional[float] = None
    # model-free step 2 (eqs. 36-38) and eq. (19) parameters
    epsilon2: float = 1.0
    sigma_a1: float = 0.5
    sigma_a2: float = 0.5
    sigma_theta: float = 3.0
    a_hat_max: float = 100.0
    initial_error_bound: Optional[float] = None
    initial_velocity_bound: float = 0.0
    # departures
    known_input_gain: bool = True
    model_based: bool = True
    gain_budget: bool = True
    exact_derivative: bool = True
    velocity_shaping: bool = True
    disturbance_estimate: str = 'leakage'
    delay_compensation: str = 'predict'
    conditional_adaptation: bool = True
    direction_preserving: bool = False
    check_settling_time: bool = True

    def __post_init__(self) -> None:
        for name in ('T', 'eps', 'a', 'dt', 'budget1', 'budget2', 'iota', 'epsilon1',
                     'iota_sigma', 'brake_share', 'epsilon2'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f'{name} must be a positive finite number, got {v!r}')
        if self.brake_share >= 1.0:
            raise ConfigError(f'brake_share must be in (0, 1), got {self.brake_share}')
        if self.budget1 >= 1.0 or self.budget2 >= 1.5:
            raise ConfigError('budget1 must be < 1 and budget2 < 1.5 (zero-order-hold stability)')
        if self.budget1 >= self.budget2:
            raise ConfigError('budget1 must be below budget2 (step 2 must be the faster loop)')
        if self.disturbance_estimate not in ('projection', 'leakage', 'off'):
            raise ConfigError("disturbance_estimate must be 'projection', 'leakage' or 'off'")
        if self.delay_compensation not in ('predict', 'derate', 'none'):
            raise ConfigError("delay_compensation must be 'predict', 'derate' or 'none'")
        if not (isinstance(self.feedback_delay_steps, int) and 0 <= self.feedback_delay_steps
                <= 10):
            raise ConfigError('feedback_delay_steps must be an integer in [0, 10]')
        if not (0.0 <= self.adapt_ratio <= 0.5):
            raise ConfigError(f'adapt_ratio must be in [0, 0.5], got {self.adapt_ratio!r}')
        if self.gamma_d is not None and not (math.isfinite(self.gamma_d) and self.gamma_d >= 0):
            raise ConfigError(f'gamma_d must be >= 0 (1/s^2) or None, got {self.gamma_d!r}')
        if self.d_max is not None and self.d_max < 0:
            raise ConfigError('d_max must be >= 0')
        PPTSDesign.from_spec(self.T, self.eps, self.a, self.alpha)  # Theorem 1 checks
        self.constraint()

    @classmethod
    def from_dict(cls, d: Optional[Mapping[str, Any]]) -> 'PracticalConfig':
        """Build from a dict (YAML/JSON); unknown keys are refused with their names."""
        d = dict(d or {})
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ConfigError(f'unknown PracticalConfig fields: {unknown}')
        if 'kc' in d:
            d['kc'] = decay_triple(d['kc'], 'kc')
        if 'delta_kc' in d:
            d['delta_kc'] = decay_triples(d['delta_kc'], 'delta_kc')
        if d.get('torque_limit') is not None:
            tl = d['torque_limit']
            d['torque_limit'] = tuple(float(x) for x in np.atleast_1d(tl))
        if 'alpha' in d and d['alpha'] is not None and float(d['alpha']) <= 0.0:
            d['alpha'] = None
        if 'feedback_delay_steps' in d:
            d['feedback_delay_steps'] = int(d['feedback_delay_steps'])
        if 'n' in d:
            d['n'] = int(d['n'])
        return cls(**d)

    @classmethod
    def from_yaml(cls, path: Union[str, 'os.PathLike[str]'],
                  section: str = 'practical_controller') -> 'PracticalConfig':
        """Read ``section: ros__parameters: {...}`` (or a plain mapping) from a YAML file."""
        import yaml
        try:
            with open(path, encoding='utf-8') as fh:
                data = yaml.safe_load(fh) or {}
        except OSError as exc:
            raise ConfigError(f'cannot read {path}: {exc}') from None
        if section in data:
            data = data[section]
        if isinstance(data, dict) and 'ros__parameters' in data:
            data = data['ros__parameters']
        if not isinstance(data, dict):
            raise ConfigError(f'{path}: no mapping of PracticalConfig fields')
        return cls.from_dict(data)

    @classmethod
    def planar_paper(cls, **overrides: Any) -> 'PracticalConfig':
        """
        Section IV.A planar robot: kc = 4.6 e^{-4.5t} + 1e-4, delta_kc = 0.4 e^{-4.5t} + 1e-4.

        eps = 0.028 rad (the paper's sqrt(2b/alpha)), torque limit 3000 N m (the paper gives
        none; the constraint and initial state need about 2000 N m at t = 0.05 s).
        """
        base = {'T': 1.0, 'eps': 0.028, 'a': 5.0, 'kc': (4.6, 4.5, 1e-4),
                'delta_kc': ((0.4, 4.5, 1e-4),), 'torque_limit': (3000.0,), 'dt': 1e-3}
        base.update(overrides)
        return cls.from_dict(base)

    @classmethod
    def teleop_default(cls, **overrides: Any) -> 'PracticalConfig':
        """Section IV.B: kc = 4 e^{-4.6t} + 1e-3, delta_kc = 0.1 e^{-4.6t} + 1e-3, T = 1 s."""
        base = {'T': 1.0, 'eps': 0.01, 'a': 5.0, 'kc': (4.0, 4.6, 1e-3),
                'delta_kc': ((0.1, 4.6, 1e-3),), 'dt': 1e-3, 'feedback_delay_steps': 1}
        base.update(overrides)
        return cls.from_dict(base)

    def design(self) -> PPTSDesign:
        """Return the Theorem 1 design: T, eps, a, alpha and b."""
        return PPTSDesign.from_spec(self.T, self.eps, self.a, self.alpha)

    def constraint(self) -> BiasTransformation:
        """Return the bias transformation of kc and delta_kc (one triple: every joint)."""
        kc = ExpDecay(*self.kc)
        deltas = [ExpDecay(*x) for x in self.delta_kc]
        if len(deltas) == 1:
            deltas = deltas * self.n
        if len(deltas) != self.n:
            raise ConfigError(f'delta_kc has {len(deltas)} entries for n = {self.n} joints')
        return BiasTransformation.from_kc_delta(kc, deltas)

    def with_(self, **changes: Any) -> 'PracticalConfig':
        """Copy with some fields changed (validated again)."""
        return replace(self, **changes)
