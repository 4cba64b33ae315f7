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
import functools
import math
from typing import Any, Callable, List, Optional, Union

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.closed_loop import ClosedLoop, STOP
from ppts_teleop.core.constraints import BiasTransformation
from ppts_teleop.core.controller import Controller, ControlStep
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.reference import Reference
from ppts_teleop.core.sim_hardware import check_substeps, SimHardware
from ppts_teleop.core.trigger_static import EventTrigger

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
    first_violation_t: Optional[float] = None
    min_margin: float = math.inf
    diverged_at: Optional[float] = None
    dt_control: float = 0.0
    dt_plant: float = 0.0
    extra: dict = field(default_factory=dict)

    def index(self, t: float) -> int:
        """Index of the last record at or before time t (s)."""
        return max(0, int(np.searchsorted(self.t, t + 1e-12, side='right')) - 1)

    def norm(self, name: str, t: float) -> float:
        """Euclidean norm of the recorded vector ``name`` at time t (s)."""
        return float(np.linalg.norm(getattr(self, name)[self.index(t)]))

    def max_norm_after(self, name: str, t: float) -> float:
        """Largest norm of ``name`` over records at times >= t (s)."""
        k = self.index(t)
        return float(np.linalg.norm(getattr(self, name)[k:], axis=1).max())

    def events_share(self) -> float:
        """Share of controller steps on which at least one channel fired."""
        return float(self.fired.any(axis=1).mean()) if len(self.fired) else 0.0

    def saturation_share(self, limit: npt.ArrayLike) -> float:
        """Share of controller steps with |u_j| >= limit_j (1 - 1e-9) on any channel."""
        lim = np.broadcast_to(np.asarray(limit, dtype=float), self.u.shape[1:])
        return float((np.abs(self.u) >= lim * (1 - 1e-9)).any(axis=1).mean())


def _check_constraint(constraint, x1d_at, ts, sub_offsets, q):
    """
    Return (violations, first violation time or None, min margin) over the plant steps run.

    ts: control sample times (m,); q: q after each plant step (m, substeps, n); x1d_at(tps):
    desired positions (len(tps), n). One vectorised pass over the whole run (the same
    arithmetic as a check after each period); a period with a NaN margin does not count
    toward the min margin.
    """
    m, sub, n = q.shape
    if m == 0:
        return 0, None, math.inf
    tps = (ts[:m, None] + sub_offsets[None, :]).reshape(-1)
    lo, up = constraint.bounds_many(tps)
    e1s = q.reshape(-1, n) - x1d_at(tps)
    margin = e1s - lo                        # min(e1 - lower, upper - e1) per joint, then
    np.minimum(margin, np.subtract(up, e1s, out=e1s), out=margin)   # joint by joint (a
    margins = functools.reduce(np.minimum, margin.T)   # min over a short axis costs more)
    per_period = margins.reshape(m, sub).min(axis=1)
    finite = per_period[~np.isnan(per_period)]
    min_margin = min(math.inf, float(finite.min())) if finite.size else math.inf
    bad = ~(margins > 0.0)
    violations = int(bad.sum())
    first = float(tps[int(np.argmax(bad))]) if violations else None
    return violations, first, min_margin


_RECORDED = ('x1', 'x2', 'e1', 'e2', 'z1', 'tau', 'u', 'fired', 'kc', 'rho', 'sigma')


def _row(value: Any, n: int) -> list:
    """Return the n values that ``record[k] = value`` stores in an (n_steps, n) float record."""
    return np.broadcast_to(np.asarray(value, dtype=float), (n,)).tolist()


def simulate(controller: Controller, plant: Union[Plant, SimHardware],
             reference_fn: Callable[[float], Reference], trigger: Optional[EventTrigger] = None,
             t_end: float = 2.0, dt_control: float = 1e-3,
             constraint: Optional[BiasTransformation] = None, feedback_delay_steps: int = 0,
             t0: Optional[float] = None, torque_abort: float = 1e9,
             on_step: Optional[Callable[[int, float, Any, np.ndarray], None]] = None,
             x1d_fn: Optional[Callable[[np.ndarray], np.ndarray]] = None) -> 'SimResult':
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
    offer = None if trigger is None else trigger.offer   # (u, fired as a list of bools)
    all_fired = [True] * n
    state: List[Any] = [0, None]   # control sample k, time of divergence
    # Records: one flat Python list, per sample the n values of each vector field then the
    # scalars (_RECORDED order), one extend per sample (a numpy row assignment costs more);
    # made arrays after the run, field by field.
    records: List[Any] = []
    record = records.extend
    shape = (n,)
    ndarray = np.ndarray
    nan = math.nan
    isfinite = math.isfinite

    def update(t, measured):
        """Return the held command u: controller and trigger on the (delayed) measured state."""
        now = loop.current
        assert measured is not None and now is not None   # prefill: a reading every period
        ref = reference_fn(t)
        st = controller.step(t, measured.q, measured.dq, ref)
        tau = np.asarray(st.tau, dtype=float)
        if offer is not None:
            u, fired = offer(t, tau)
            u = u.copy()
        else:
            u, fired = tau, all_fired
        if notify is not None:
            notify(u)
        e1: Any   # the fields of any controller output (ControlStep or not)
        e2: Any
        z1: Any
        if type(st) is ControlStep:   # the laws' output: every field there (no getattr)
            e1, e2, z1, kc, rho, sigma = st.e1, st.e2, st.z1, st.kc, st.rho, st.sigma
        else:
            e1, e2, z1 = getattr(st, 'e1', None), getattr(st, 'e2', None), getattr(st, 'z1', nan)
            kc, rho, sigma = getattr(st, 'kc', nan), getattr(st, 'rho', nan), getattr(
                st, 'sigma', nan)
        if e1 is None:
            e1 = now.q - ref.x1d
        if e2 is None:
            e2 = now.dq - ref.dx1d
        tau_l = tau.tolist()
        ul = u.tolist()
        record((*now.q.tolist(), *now.dq.tolist(),
                *(e1.tolist() if type(e1) is ndarray and e1.shape == shape else _row(e1, n)),
                *(e2.tolist() if type(e2) is ndarray and e2.shape == shape else _row(e2, n)),
                *(z1.tolist() if type(z1) is ndarray and z1.shape == shape else _row(z1, n)),
                *(tau_l if tau.shape == shape else _row(tau, n)),
                *(ul if u.shape == shape else _row(u, n)),
                *(fired if len(fired) == n else _row(fired, n)),
                kc, rho, sigma))
        if on_step is not None:
            on_step(state[0], t, st, u)
        if not (all(map(isfinite, ul)) and isfinite(sum(tau_l))) or max(
                map(abs, ul)) > torque_abort:
            state[1] = float(t)
            return STOP
        return u

    loop = ClosedLoop(hardware, update, dt_control, feedback_delay=feedback_delay_steps,
                      prefill=True)
    last = checked = n_steps
    dtp = plant.dt
    q_all = np.empty((n_steps, loop.substeps, n))   # q after every plant step, for the check
    step = loop.step
    for k, t in enumerate(ts.tolist()):
        state[0] = k
        if not step(t, q_all[k]):
            last = checked = k
            last += 1
            break
        q = plant.q.tolist()
        if not isfinite(sum(q) + sum(plant.v.tolist())):
            state[1] = float(plant.t)
            last = checked = k + 1
            break
    diverged = state[1]
    columns = {**rec, **scal, 'fired': fired_rec}
    width = 8 * n + 3   # values per sample in records
    rows = len(records) // width
    for j, name in enumerate(_RECORDED):
        out = columns[name]
        if out.ndim == 1:
            out[:rows] = np.array(records[8 * n + j - 8::width], dtype=out.dtype).reshape(rows)
        for c in range(n if out.ndim == 2 else 0):
            out[:rows, c] = np.array(records[n * j + c::width], dtype=out.dtype)
    violations, first_violation, min_margin = 0, None, math.inf
    if constraint is not None:
        x1d_at = x1d_fn if x1d_fn is not None else (
            lambda tps: np.array([reference_fn(tp).x1d for tp in tps]))
        violations, first_violation, min_margin = _check_constraint(
            constraint, x1d_at, ts, dtp * np.arange(1, loop.substeps + 1), q_all[:checked])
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
