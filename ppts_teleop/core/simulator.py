"""
Deterministic fixed-step closed loop: sampled controller, event trigger, RK4 plant.

Timeline of one controller sample k (t_k = t0 + k dt_control): the controller sees the state
measured ``feedback_delay_steps`` samples earlier, returns tau; the trigger (if any) turns it into
the held command u; the plant then runs dt_control/dt_plant RK4 steps with u held (zero-order
hold), and the constraint lower(t) < e1(t) < upper(t) is checked after EVERY plant step.
The loop is :class:`~ppts_teleop.core.closed_loop.ClosedLoop` over a :class:`~ppts_teleop.core.
sim_hardware.SimHardware`, the same as the replay's and the composed remote's.
"""

from dataclasses import dataclass, field
import math
from typing import Any, Optional

import numpy as np

from ppts_teleop.core.closed_loop import ClosedLoop, STOP
from ppts_teleop.core.controller import Controller
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.sim_hardware import check_substeps, SimHardware

__all__ = ['SimResult', 'simulate']


@dataclass
class SimResult:
    """
    Per-controller-step records (arrays, first axis = step) and per-plant-step constraint check.

    t (s), x1 (rad), x2 (rad/s), e1, e2, z1, kc, delta_kc, lower, upper, rho, sigma, tau (N m,
    controller output), u (N m, held command), fired (bool per channel).  ``violations`` counts
    plant steps with any joint outside (lower, upper); ``min_margin`` is the smallest distance to
    a bound seen at any plant step (negative when violated); ``diverged_at`` is the time the run
    stopped on a non-finite value or |u| > torque_abort, else None.
    """

    t: np.ndarray
    x1: np.ndarray
    x2: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    z1: np.ndarray
    kc: np.ndarray
    delta_kc: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    rho: np.ndarray
    sigma: np.ndarray
    tau: np.ndarray
    u: np.ndarray
    fired: np.ndarray
    plant_steps: int = 0
    violations: int = 0
    first_violation_t: float = None
    min_margin: float = math.inf
    diverged_at: float = None
    dt_control: float = 0.0
    dt_plant: float = 0.0
    extra: dict = field(default_factory=dict)

    def index(self, t):
        """Index of the last record at or before time t (s)."""
        return int(max(0, np.searchsorted(self.t, t + 1e-12, side='right') - 1))

    def norm(self, name, t):
        """Euclidean norm of the recorded vector ``name`` at time t (s)."""
        return float(np.linalg.norm(getattr(self, name)[self.index(t)]))

    def max_norm_after(self, name, t):
        """Largest norm of ``name`` over records at times >= t (s)."""
        k = self.index(t)
        return float(np.linalg.norm(getattr(self, name)[k:], axis=1).max())

    def events_share(self):
        """Share of controller steps on which at least one channel fired."""
        return float(self.fired.any(axis=1).mean()) if len(self.fired) else 0.0

    def saturation_share(self, limit):
        """Share of controller steps with |u_j| >= limit_j (1 - 1e-9) on any channel."""
        lim = np.broadcast_to(np.asarray(limit, dtype=float), self.u.shape[1:])
        return float((np.abs(self.u) >= lim * (1 - 1e-9)).any(axis=1).mean())


def _attr(step, name, default):
    return getattr(step, name, default)


def simulate(controller: Controller, plant: Any, reference_fn: Any, trigger: Any = None,
             t_end: float = 2.0, dt_control: float = 1e-3, constraint: Any = None,
             feedback_delay_steps: int = 0, t0: Optional[float] = None,
             torque_abort: float = 1e9, on_step: Any = None, x1d_fn: Any = None) -> SimResult:
    """
    Run the closed loop from the plant's current state and time to t_end (s).

    controller: ``.reset(t0)``, ``.step(t, x1, x2, ref) -> ControlStep`` (needs ``.tau``; other
    fields recorded when present).  plant: a Plant or a SimHardware around one.
    reference_fn(t) -> Reference.  trigger: EventTrigger or None
    (every sample fires).  constraint: BiasTransformation for the per-plant-step check (None:
    no check).  feedback_delay_steps: the controller at t_k sees the state of t_{k-d}.
    on_step(k, t, ctrl_step, u): optional callback (for instrumentation).  x1d_fn(ts): optional
    vectorised desired positions (len(ts), n) for the per-plant-step check (speed only; default
    evaluates reference_fn at every plant step).
    """
    hardware = plant if isinstance(plant, SimHardware) else SimHardware(plant, origin=0.0)
    plant = hardware.plant
    try:
        check_substeps(dt_control, plant.dt)
    except ConfigError:
        raise ConfigError(f'dt_control {dt_control} must be a multiple of dt_plant '
                          f'{plant.dt}') from None
    if feedback_delay_steps < 0:
        raise ConfigError('feedback_delay_steps must be >= 0')
    t0 = plant.t if t0 is None else float(t0)
    plant.t = t0
    hardware.origin = 0.0
    n_steps = int(math.floor((t_end - t0) / dt_control + 1e-9)) + 1
    n = plant.nq
    controller.reset(t0)
    if trigger is not None:
        trigger.reset()
    rec = {k: np.full((n_steps, n), np.nan) for k in
           ('x1', 'x2', 'e1', 'e2', 'z1', 'delta_kc', 'lower', 'upper', 'tau', 'u')}
    scal = {k: np.full(n_steps, np.nan) for k in ('kc', 'rho', 'sigma')}
    fired_rec = np.zeros((n_steps, n), dtype=bool)
    ts = t0 + dt_control * np.arange(n_steps)
    notify = getattr(controller, 'applied', None)  # the held command, for a predictor
    all_fired = np.ones(n, dtype=bool)
    state = {'k': 0, 'diverged': None}

    def update(t, measured):
        """Return the held command u: controller and trigger on the (delayed) measured state."""
        k = state['k']
        ref = reference_fn(t)
        st = controller.step(t, measured.q, measured.dq, ref)
        tau = np.asarray(st.tau, dtype=float)
        if trigger is not None:
            u, fired = trigger.update(t, tau)
            u = u.copy()
        else:
            u, fired = tau, all_fired
        if notify is not None:
            notify(u)
        now = loop.current
        rec['x1'][k] = now.q
        rec['x2'][k] = now.dq
        rec['e1'][k] = _attr(st, 'e1', now.q - ref.x1d)
        rec['e2'][k] = _attr(st, 'e2', now.dq - ref.dx1d)
        rec['z1'][k] = _attr(st, 'z1', np.nan)
        rec['tau'][k] = tau
        rec['u'][k] = u
        fired_rec[k] = fired
        for name in ('kc', 'rho', 'sigma'):
            scal[name][k] = _attr(st, name, np.nan)
        if on_step is not None:
            on_step(k, t, st, u)
        umax = float(np.abs(u).max())
        if not (math.isfinite(umax) and math.isfinite(float(tau.sum()))) or umax > torque_abort:
            state['diverged'] = float(t)
            return STOP
        return u

    loop = ClosedLoop(hardware, update, dt_control, feedback_delay=feedback_delay_steps,
                      prefill=True)
    violations = 0
    first_violation = None
    min_margin = math.inf
    last = n_steps
    dtp = plant.dt
    qbuf = loop.q_sub
    sub_offsets = dtp * np.arange(1, loop.substeps + 1)
    for k in range(n_steps):
        t = ts[k]
        state['k'] = k
        if not loop.step(t):
            last = k + 1
            break
        if constraint is not None:
            tps = t + sub_offsets
            x1d = x1d_fn(tps) if x1d_fn is not None else np.array(
                [reference_fn(tp).x1d for tp in tps])
            lo, up = constraint.bounds_many(tps)
            e1s = qbuf - x1d
            margins = np.minimum(e1s - lo, up - e1s).min(axis=1)
            mm = float(margins.min())
            if mm < min_margin:
                min_margin = mm
            if not mm > 0.0:
                bad = ~(margins > 0.0)
                violations += int(bad.sum())
                if first_violation is None:
                    first_violation = float(tps[int(np.argmax(bad))])
        if not math.isfinite(float(plant.q.sum() + plant.v.sum())):
            state['diverged'] = float(plant.t)
            last = k + 1
            break
    diverged = state['diverged']
    cut = slice(0, last)
    if constraint is not None and last > 0:
        rec['delta_kc'][:last] = constraint.delta_many(ts[:last])
        rec['lower'][:last], rec['upper'][:last] = constraint.bounds_many(ts[:last])
    return SimResult(
        t=ts[cut], x1=rec['x1'][cut], x2=rec['x2'][cut], e1=rec['e1'][cut], e2=rec['e2'][cut],
        z1=rec['z1'][cut], kc=scal['kc'][cut], delta_kc=rec['delta_kc'][cut],
        lower=rec['lower'][cut], upper=rec['upper'][cut], rho=scal['rho'][cut],
        sigma=scal['sigma'][cut], tau=rec['tau'][cut], u=rec['u'][cut], fired=fired_rec[cut],
        plant_steps=plant.steps, violations=violations, first_violation_t=first_violation,
        min_margin=min_margin, diverged_at=diverged, dt_control=dt_control, dt_plant=dtp)
