"""
Mode ``paper``: the adaptive backstepping PPTS controller exactly as printed (n = 2).

Step 1 is eqs. (19)-(21), step n = 2 is eqs. (36)-(38) with the robust regressor of Section III.B,
rho = a + |sigma'| / sigma (Theorem 1, eq. 3) and the damped reciprocals of Remark 5.  The printed
text is garbled in several places; each spot is resolved by a reading listed below and argued in
``docs/paper_mode.md``.  Nothing here is tuned to make the loop work: this mode exists to measure
what the printed law does when it is sampled (it diverges within milliseconds, see the docs), the
working controller is :mod:`ppts_teleop.core.controller_practical`.

Readings (R1-R10):

R1  eq. (20): upsilon1 = mu_c z1 - x1d' + delta_kc' + theta1_hat psi1
    + rho (kc^2 - |z1|^2)^2 z1 / (2 kc^2 |z1|^2) + xi1 z1 / (2 |z1|^2)
    + (rho^2 - b/sigma) z1 / (xi1 |z1|^2), with mu_c = sqrt((kc'/kc)^2 + eps1) (eq. 15).
    This is the reading under which b/sigma survives in the bound on V1' and rho^2 cancels the
    rho^2/2 + rho^2/2 of (23)-(24).
R2  rho = a + |sigma'| / sigma, the gain of condition (3); sigma of eq. (2), right derivative at
    t_T (Remark 3).
R3  Remark 5 as printed: z / |z|^2 -> z / (|z|^2 + iota^2) for z1 and z2, and 1/sigma ->
    sigma / (sigma^2 + iota^2) (``damped_reciprocal``) in rho and in b/sigma; iota = iota1 = 0.05
    everywhere (the paper gives only iota1).
R4  varpi2 (eq. 34) is the whole time derivative of upsilon1_bar along the known signals: x1d and
    its derivatives, kc, delta_kc and theirs, sigma through rho and b/sigma, the estimates through
    a1_hat' and theta1_hat' (eq. 21), and x1 through x1' = x2 (A1 = I for a robot, x2 measured;
    ``varpi_includes_x2=False`` drops that term, as the printed sum of eq. 34 does).  The
    derivative is exact: one complex-step evaluation (step ``complex_step``), never a difference.
R5  f1 = 0 (the robot has no known parametric term in x1' = x2, so the b1 block of psi1 is 0);
    f2 = col(cos x1, sin x1, x2, 1), the functions that gravity and Coriolis terms are built of.
R6  psi2 = col(z2 f2'f2 / sqrt(|z2|^2 f2'f2 + eps^2),
    z2 |x_bar2|^2 / sqrt(|z2|^2 |x_bar2|^2 + eps^2), z2 / sqrt(|z2|^2 + eps^2),
    z2 kappa^2 |z1|^2 / sqrt(kappa^2 |z1|^2 |z2|^2 + eps^2), psi1), the
    blocks of theta2 = [b2, h2, a2 theta2_bar, a1, theta1] after eq. (40), kappa = xi1 (eq. 30 for
    k = 2) squared in both places (the form for which x <= x^2/sqrt(x^2+eps^2) + eps bounds the
    cross term xi1 z1' z2).
R7  eps1 = 1e-5 in step 1 (and in mu_c), eps = 1 in step 2 (the paper's "epsilon = 1").
R8  step-2 adaptation gains and initial estimates are not given: sigma_a2 = sigma_a1 = 0.5,
    sigma_theta2 = sigma_theta1 = 3, a1_hat(0) = a2_hat(0) = 1, theta_hat(0) = 0.
R9  the adaptive laws (21), (38) are integrated by explicit Euler over the controller sample,
    estimates held between samples; the event trigger (9)-(10) is applied outside (simulator).
R10 outside the barrier (|z1| >= kc) the EBLF and xi1 are undefined: tau is NaN and ``failure``
    says why, so the simulator stops with ``diverged_at``.
"""

from dataclasses import dataclass
import math
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.constraints import (BiasTransformation, decay_triple, decay_triples,
                                          ExpDecay)
from ppts_teleop.core.controller import ControlStep
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.reference import Reference
from ppts_teleop.core.sigma import damped_reciprocal, Sigma

__all__ = ['PaperConfig', 'PaperController', 'upsilon1_bar', 'Step1Signals', 'VARPI_GROUPS',
           'directional_derivative']

# float, complex (complex step) or Decimal object arrays
Array = npt.NDArray[Any]

# Inputs of upsilon1_bar grouped by origin, for the breakdown of varpi2 (R4).
VARPI_GROUPS = {
    'all': ('x1', 'x1d', 'dx1d', 'delta', 'd_delta', 'kc', 'dkc', 'rho', 'sinv', 'a1_hat',
            'theta1_hat'),
    'x2': ('x1',),
    'reference': ('x1d', 'dx1d'),
    'constraint': ('delta', 'd_delta', 'kc', 'dkc'),
    'sigma': ('rho', 'sinv'),
    'a1_hat': ('a1_hat',),
    'theta1_hat': ('theta1_hat',),
}


def _decay(spec: Any, name: str) -> ExpDecay:
    try:
        return ExpDecay.from_any(spec)
    except ConfigError as exc:
        raise ConfigError(f'{name}: {exc}') from None


@dataclass(frozen=True)
class PaperConfig:
    """
    Parameters of the printed controller; defaults are Section IV.A's (T = 0.6 s).

    T (s), a (1/s), b, alpha (1/s) of Theorem 1; eps1, eps2 the smoothing constants of steps 1
    and 2; sigma_* the adaptation gains; a1_hat0, a2_hat0 initial gain estimates; iota1, iota2,
    iota_sigma the damped-reciprocal thresholds of Remark 5; kc and delta_kc as
    (amplitude, rate, floor) of exponential decays (rad); complex_step the step of the
    complex-step derivative.
    """

    T: float = 0.6
    a: float = 5.0
    b: float = 1e-4
    alpha: float = 0.25
    eps1: float = 1e-5
    eps2: float = 1.0
    sigma_a1: float = 0.5
    sigma_theta1: float = 3.0
    sigma_a2: float = 0.5
    sigma_theta2: float = 3.0
    a1_hat0: float = 1.0
    a2_hat0: float = 1.0
    iota1: float = 0.05
    iota2: float = 0.05
    iota_sigma: float = 0.05
    kc: tuple = (4.6, 4.5, 1e-4)
    delta_kc: tuple = ((0.4, 4.5, 1e-4), (0.4, 4.5, 1e-4))
    varpi_includes_x2: bool = True
    complex_step: float = 1e-30

    def __post_init__(self) -> None:
        positive = ('T', 'a', 'b', 'alpha', 'eps1', 'eps2', 'sigma_a1', 'sigma_theta1',
                    'sigma_a2', 'sigma_theta2', 'iota1', 'iota2', 'iota_sigma', 'complex_step')
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ConfigError(f'{name} must be a positive finite number, got {value!r}')
        for name in ('a1_hat0', 'a2_hat0'):
            if not math.isfinite(getattr(self, name)):
                raise ConfigError(f'{name} must be finite')
        if not self.a > self.alpha:
            raise ConfigError(f'Theorem 1 needs a > alpha, got a={self.a}, alpha={self.alpha}')
        Sigma(self.T, self.alpha)  # raises ConfigError unless alpha is in (0, ln2/T]
        if len(self.delta_kc) != 2:
            raise ConfigError(f'the paper mode is written for n = 2 joints, got '
                              f'{len(self.delta_kc)} delta_kc entries')
        self.constraint()

    @classmethod
    def from_dict(cls, d: Optional[Mapping[str, Any]]) -> 'PaperConfig':
        """Build from a mapping of field names (unknown keys are refused with ConfigError)."""
        d = dict(d or {})
        names = set(cls.__dataclass_fields__)
        unknown = sorted(set(d) - names)
        if unknown:
            raise ConfigError(f'unknown paper-mode parameters: {", ".join(unknown)}')
        if 'kc' in d:
            d['kc'] = decay_triple(d['kc'], 'kc')
        if 'delta_kc' in d:                            # one triple: the same on both joints
            d['delta_kc'] = decay_triples(d['delta_kc'], 'delta_kc', copies=2)
        for key, value in list(d.items()):
            if key not in ('kc', 'delta_kc', 'varpi_includes_x2') and isinstance(value, int):
                d[key] = float(value)
        return cls(**d)

    def constraint(self) -> BiasTransformation:
        """Return the BiasTransformation of kc and delta_kc (Remark 7)."""
        return BiasTransformation.from_kc_delta(_decay(self.kc, 'kc'),
                                                [_decay(s, 'delta_kc') for s in self.delta_kc])


@dataclass
class Step1Signals:
    """
    Known signals that upsilon1_bar depends on (any numeric type: float, complex, Decimal).

    x1d, dx1d (rad, rad/s), delta (delta_kc), d_delta (its rate), kc, dkc, rho (1/s), sinv (the
    damped reciprocal of sigma) and the estimates a1_hat, theta1_hat (n x 2n).
    """

    x1d: Any
    dx1d: Any
    delta: Any
    d_delta: Any
    kc: Any
    dkc: Any
    rho: Any
    sinv: Any
    a1_hat: Any
    theta1_hat: Any


def _sum(v: Array) -> Any:
    return v.sum()


def upsilon1_bar(x1: Array, s: Step1Signals, consts: Tuple[Any, Any, Any],
                 sqrt: Callable[[Any], Any],
                 exp: Callable[[Any], Any]) -> Tuple[Array, Dict[str, Any]]:
    """
    Auxiliary stabilising function of Step 1, eqs. (19)-(20) with readings R1, R3, R5.

    Written on plain arithmetic so that it runs on float, complex (complex-step derivative) and
    Decimal object arrays (high-precision reference in the tests).  ``consts`` = (eps1, iota1, b)
    in the number type of the arrays; ``sqrt`` and ``exp`` act on scalars of that type.
    Returns (upsilon1_bar, parts) with parts = dict(z1, zz, xi1, psi1, upsilon1).
    """
    eps1, iota1, b = consts
    z1 = x1 - s.x1d + s.delta                                   # z1 = e1 + delta_kc (Step 1)
    zz = _sum(z1 * z1)
    gap = s.kc * s.kc - zz
    xi = s.kc ** 4 * exp(zz / gap) / (gap * gap)                # eq. (14) xi1
    mu_c = sqrt((s.dkc / s.kc) ** 2 + eps1)                     # eq. (15) mu_c
    x1x1 = _sum(x1 * x1)
    psi_f = z1 * 0                                              # R5: f1 = 0, first block of psi1
    psi_h = z1 * x1x1 / sqrt(zz * x1x1 + eps1 * eps1)           # eq. (17) h1 block of psi1
    psi1 = np.concatenate([psi_f, psi_h])
    dz = zz + iota1 * iota1                                     # Remark 5: damped |z1|^2
    ups1 = (mu_c * z1 - s.dx1d + s.d_delta + s.theta1_hat.dot(psi1)
            + s.rho * gap * gap * z1 / (2 * s.kc * s.kc * dz)
            + xi * z1 / (2 * dz)
            + (s.rho * s.rho - b * s.sinv) * z1 / (xi * dz))    # eq. (20), reading R1
    uu = _sum(ups1 * ups1)
    a2 = s.a1_hat * s.a1_hat
    ubar = -a2 * uu * z1 / sqrt(a2 * uu * zz + eps1 * eps1)     # eq. (19)
    return ubar, {'z1': z1, 'zz': zz, 'xi1': xi, 'psi1': psi1, 'upsilon1': ups1}


def _csqrt(x: Any) -> Any:
    return np.sqrt(x)


def _cexp(x: Any) -> Any:
    return np.exp(x)


def directional_derivative(values: Mapping[str, Any], rates: Mapping[str, Any],
                           consts: Tuple[Any, Any, Any], h: float,
                           keys: Optional[Sequence[str]] = None) -> Array:
    """
    Return d upsilon1_bar / dt along ``rates`` of the inputs in ``keys`` (default: all).

    ``values`` and ``rates`` map the names of :data:`VARPI_GROUPS` ['all'] to floats or arrays;
    one complex-step evaluation with step h gives the derivative exactly up to round-off
    (no subtraction, so h can be 1e-30).  Returns an array (rad/s^2).
    """
    keys = VARPI_GROUPS['all'] if keys is None else keys
    arg = {k: (v + 1j * h * rates[k]) if k in keys else (v + 0j) for k, v in values.items()}
    x1 = arg.pop('x1')
    ubar_c, _ = upsilon1_bar(x1, Step1Signals(**arg), consts, _csqrt, _cexp)
    return ubar_c.imag / h


class PaperController:
    """
    The printed controller (eqs. 19-21, 36-38), n = 2, same interface as the practical one.

    ``step`` returns a ControlStep; ``last`` holds diagnostics of the latest call (xi1, |upsilon1|,
    |varpi2|, estimates and their rates); ``failure`` is None or (t, reason) once the law left its
    domain.  Units: rad, rad/s, N m, s.
    """

    def __init__(self, config: Union[PaperConfig, Mapping[str, Any], None] = None):
        if config is None:
            config = PaperConfig()
        elif isinstance(config, dict):
            config = PaperConfig.from_dict(config)
        elif not isinstance(config, PaperConfig):
            raise ConfigError(f'PaperController needs a PaperConfig, got {type(config).__name__}')
        self.config = config
        self.constraint = config.constraint()
        self.n = 2
        self.record_terms = False
        self.reset(0.0)

    def reset(self, t0: float = 0.0) -> None:
        """Restart at time t0 (s): sigma from t0, estimates at their initial values (R8)."""
        c = self.config
        n = self.n
        self.t0 = float(t0)
        self.sigma = Sigma(c.T, c.alpha, self.t0)
        self.a1_hat = float(c.a1_hat0)
        self.theta1_hat = np.zeros((n, 2 * n))
        self.a2_hat = float(c.a2_hat0)
        self.theta2_hat = np.zeros((n, 4 * n + 2 * n))
        self._rates: Optional[Tuple[Any, ...]] = None
        self._t_prev: Optional[float] = None
        self.failure: Optional[Tuple[float, str]] = None
        self.last: Dict[str, Any] = {}

    def applied(self, u: npt.ArrayLike) -> None:
        """Take note of the held command u (N m): the printed law has no predictor."""

    def _integrate(self, t: float) -> None:
        # R9: explicit Euler of eqs. (21), (38) over the elapsed sample
        if self._rates is not None and self._t_prev is not None and t > self._t_prev:
            h = t - self._t_prev
            a1d, th1d, a2d, th2d = self._rates
            self.a1_hat += h * a1d
            self.theta1_hat = self.theta1_hat + h * th1d
            self.a2_hat += h * a2d
            self.theta2_hat = self.theta2_hat + h * th2d
        self._t_prev = t

    def _time_signals(self, t: float) -> Tuple[float, float, float, float, float]:
        """sigma, rho, damped 1/sigma and their time derivatives (R2, R3)."""
        c = self.config
        sg = self.sigma.value(t)
        sd = self.sigma.rate(t)
        io2 = c.iota_sigma ** 2
        sinv = damped_reciprocal(sg, c.iota_sigma)              # Remark 5 on 1/sigma (R3)
        dsinv = sd * (io2 - sg * sg) / (sg * sg + io2) ** 2
        rho = c.a + abs(sd) * sinv                              # rho = a + |sigma'|/sigma (R2)
        # sigma'' = alpha |sigma'| on both pieces of eq. (2), so d|sigma'|/dt = alpha sigma'
        drho = c.alpha * sd * sinv + abs(sd) * dsinv
        return sg, rho, drho, sinv, dsinv

    def step(self, t: float, x1: npt.ArrayLike, x2: npt.ArrayLike,
             ref: Reference) -> ControlStep:
        """One controller sample at t (s) with measured x1 (rad), x2 (rad/s), reference ref."""
        t = float(t)
        x1 = np.asarray(x1, dtype=float)
        x2 = np.asarray(x2, dtype=float)
        self._integrate(t)
        bt = self.constraint
        kc, dkc, ddkc = bt.kc_all(t)
        delta, d_delta, dd_delta = bt.delta_all(t)
        sg, rho, drho, sinv, dsinv = self._time_signals(t)
        e1 = x1 - ref.x1d
        e2 = x2 - ref.dx1d
        lower, upper = bt.bounds(t)
        z1 = e1 + delta
        nan = np.full(self.n, np.nan)

        def out(tau: Array) -> ControlStep:
            return ControlStep(tau=tau, z1=z1, e1=e1, e2=e2, kc=kc, delta_kc=delta, lower=lower,
                               upper=upper, rho=rho, sigma=sg)

        if self.failure is not None:
            return out(nan)
        if not float(z1 @ z1) < kc * kc:
            self.failure = (t, f'|z1| = {np.linalg.norm(z1):.4g} >= kc = {kc:.4g}: the EBLF '
                               f'(eq. 13) and xi1 (eq. 14) are undefined (R10)')
            return out(nan)
        with np.errstate(all='ignore'):
            tau, rates, diag = self._law(t, x1, x2, ref, kc, dkc, ddkc, delta, d_delta,
                                         dd_delta, rho, drho, sinv, dsinv)
        finite = bool(np.all(np.isfinite(tau)) and all(np.all(np.isfinite(r)) for r in rates))
        if not finite:
            self.failure = (t, 'non-finite value in the control law (overflow)')
            return out(nan)
        self._rates = rates
        self.last = diag
        return out(tau)

    def _law(self, t, x1, x2, ref, kc, dkc, ddkc, delta, d_delta, dd_delta, rho, drho, sinv,
             dsinv):
        c = self.config
        n = self.n
        consts = (c.eps1, c.iota1, c.b)
        s = Step1Signals(ref.x1d, ref.dx1d, delta, d_delta, kc, dkc, rho, sinv,
                         self.a1_hat, self.theta1_hat)
        ubar, p = upsilon1_bar(x1, s, consts, np.sqrt, np.exp)
        z1, xi, psi1, ups1 = p['z1'], p['xi1'], p['psi1'], p['upsilon1']
        a1_dot = c.sigma_a1 * xi * float(z1 @ ups1) - rho * self.a1_hat             # eq. (21)
        th1_dot = c.sigma_theta1 * xi * np.outer(z1, psi1) - rho * self.theta1_hat  # eq. (21)
        # varpi2 = d upsilon1_bar / dt along known signals and estimates (R4), exact complex step
        dx1 = x2 if c.varpi_includes_x2 else np.zeros(n)
        rates = {'x1': dx1, 'x1d': ref.dx1d, 'dx1d': ref.ddx1d, 'delta': d_delta,
                 'd_delta': dd_delta, 'kc': dkc, 'dkc': ddkc, 'rho': drho, 'sinv': dsinv,
                 'a1_hat': a1_dot, 'theta1_hat': th1_dot}
        values = {'x1': x1, 'x1d': ref.x1d, 'dx1d': ref.dx1d, 'delta': delta,
                  'd_delta': d_delta, 'kc': kc, 'dkc': dkc, 'rho': rho, 'sinv': sinv,
                  'a1_hat': self.a1_hat, 'theta1_hat': self.theta1_hat}
        varpi2 = directional_derivative(values, rates, consts, c.complex_step)      # eq. (34)
        terms = None
        if self.record_terms:
            terms = {g: directional_derivative(values, rates, consts, c.complex_step, keys)
                     for g, keys in VARPI_GROUPS.items() if g != 'all'}
        # Step n = 2
        z2 = x2 - ubar                                                              # z2 = x2 - ῡ1
        zz1 = float(z1 @ z1)
        zz2 = float(z2 @ z2)
        e2 = c.eps2
        f2 = np.concatenate([np.cos(x1), np.sin(x1), x2, [1.0]])                    # R5
        ff = float(f2 @ f2)
        xb = float(x1 @ x1 + x2 @ x2)
        kap2 = xi * xi                                                              # eq. (30)
        psi2 = np.concatenate([
            z2 * ff / math.sqrt(zz2 * ff + e2 * e2),
            z2 * xb / math.sqrt(zz2 * xb + e2 * e2),
            z2 / math.sqrt(zz2 + e2 * e2),
            z2 * kap2 * zz1 / math.sqrt(kap2 * zz1 * zz2 + e2 * e2),
            psi1])                                                                  # R6
        ups2 = (self.theta2_hat @ psi2 - varpi2 + 0.5 * rho * z2
                + rho * rho * z2 / (zz2 + c.iota2 ** 2))                            # eq. (37)
        uu2 = float(ups2 @ ups2)
        a2sq = self.a2_hat * self.a2_hat
        tau = -a2sq * uu2 * z2 / math.sqrt(a2sq * uu2 * zz2 + e2 * e2)             # eq. (36)
        a2_dot = c.sigma_a2 * float(z2 @ ups2) - rho * self.a2_hat                  # eq. (38)
        th2_dot = c.sigma_theta2 * np.outer(z2, psi2) - rho * self.theta2_hat       # eq. (38)
        diag = {'xi1': xi, 'upsilon1_norm': float(np.linalg.norm(ups1)),
                'upsilon1_bar': ubar, 'varpi2': varpi2, 'z2': z2,
                'upsilon2_norm': math.sqrt(uu2), 'a1_hat': self.a1_hat, 'a2_hat': self.a2_hat,
                'a1_dot': a1_dot, 'a2_dot': a2_dot,
                'theta1_norm': float(np.linalg.norm(self.theta1_hat)),
                'theta2_norm': float(np.linalg.norm(self.theta2_hat)),
                'gain_step2': a2sq * uu2 / e2, 'varpi2_terms': terms}
        return tau, (a1_dot, th1_dot, a2_dot, th2_dot), diag
