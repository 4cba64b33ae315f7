"""
The remote side's logic, without ROS: command poses in, effort commands out, figures kept.

One :class:`RemoteLoop` holds the pipeline of the SCARA remote: workspace map (master -> robot
base) -> IK (clamped into the usable annulus) -> reference generator sample, and per control
period: watchdog -> reference (x1d, dx1d, ddx1d) -> PracticalController -> EventTrigger (eqs.
9-10). The ``remote`` node wires it to topics and timers; the deterministic replay drives it step
by step on bag time, so both run exactly the same code. Times are seconds on one clock scale.

The PPTS clock starts (t0 = 0 of sigma, kc, delta_kc) at the first control period in which a
command and fresh feedback are both present; stale data do not restart it. A jump of this
loop's clock (:mod:`~ppts_teleop.core.clock_jump`) moves every time held by it: the PPTS time t
runs on (the funnel kc(t) never jumps), what arrived before it counts as long ago.
While the remote controls, the held command is re-sent after ``command_keepalive`` s without
a send (``Tick.keepalive``, core/keepalive.py): no trigger event, the control is unchanged.
"""
from collections import deque
from dataclasses import dataclass
import math
from typing import Any, Deque, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ppts_teleop.core.clock_jump import ClockJump, shifted
from ppts_teleop.core.controller import ControlStep
from ppts_teleop.core.controller_practical import PracticalConfig, PracticalController
from ppts_teleop.core.errors import DomainError
from ppts_teleop.core.feedback_predictor import FeedbackPredictor
from ppts_teleop.core.keepalive import KeepAlive
from ppts_teleop.core.params.remote import controller_dict, RemoteConfig
from ppts_teleop.core.reference import Reference
from ppts_teleop.core.reference_generator import (DuplicateStamp, FutureStamp, ReferenceConfig,
                                                  ReferenceGenerator)
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.core.run_stats import OTHER_CLOCK, RunStats
from ppts_teleop.core.safety import CommandLimits, Deadman, SafetyConfig
from ppts_teleop.core.scara import Scara, WorkspaceMap
from ppts_teleop.core.trigger import make_trigger
from ppts_teleop.core.watchdog import Watchdog, WatchdogConfig, WatchdogState

__all__ = ['RunStats', 'RemoteLoop', 'Tick', 'PoseResult', 'controller_dict', 'RUNTIME',
           'OTHER_CLOCK', 'safety_config']

RUNTIME = ('trigger.', 'watchdog.', 'workspace.scale', 'workspace.yaw', 'workspace.offset',
           'feedback.command_delay', 'feedback.max_age', 'state_decimation', 'command_keepalive')
"""Parameter names (or prefixes) :meth:`RemoteLoop.reconfigure` applies; the rest are read-only."""

JUMP_BACK_TOLERANCE = 2.0
"""
s: a step back of the remote's ``now`` up to this is no clock jump. Its ``now`` values come from
the control periods and from the arrivals; in-process (``remote_composed``) the periods run on a
catch-up grid up to 1 s behind the arrivals' now, which a 1 ms tolerance took for jumps back.
"""


def _box(values: Sequence[float]) -> Tuple[float, float, float, float]:
    x_min, x_max, y_min, y_max = (float(v) for v in values)
    return x_min, x_max, y_min, y_max


def _flat(x: Any) -> np.ndarray:
    """Return ``x`` as a flat float array (a flat float array as it is, no new view)."""
    if type(x) is np.ndarray and x.ndim == 1 and x.dtype == np.float64:
        return x
    return np.asarray(x, dtype=float).reshape(-1)


def _two_finite(x: np.ndarray) -> bool:
    """Tell whether the flat array ``x`` holds two finite values."""
    if x.size != 2:
        return False
    a, b = x.tolist()
    return math.isfinite(a) and math.isfinite(b)


def safety_config(p: RemoteConfig) -> SafetyConfig:
    """Return the SafetyConfig of the remote's config ``p``."""
    return SafetyConfig(require_enable=bool(p.enable_topic), enable_timeout=p.enable_timeout,
                        workspace_box=_box(p.workspace_box), speed_limit=p.command_speed_limit)


@dataclass(frozen=True)
class PoseResult:
    """What became of one command pose: ``accepted``; ``clamped`` to the workspace; ``reason``."""

    accepted: bool
    clamped: bool = False
    reason: str = ''


@dataclass
class Tick:
    """
    One control period's outcome.

    ``send_zero``: feedback went stale, publish one zero-effort command. ``started``: tracking
    started this period, with ``|z1(0)|`` (rad). ``step``/``u``/``fired``: the controller's output,
    the held command and the joints whose trigger fired (None when no control ran).
    ``publish``: an effort command is to be sent (some joint's trigger fired).
    ``keepalive``: the held command to re-send (no trigger event), or None.
    """

    send_zero: bool = False
    started: Optional[float] = None
    t: float = math.nan
    ref: Optional[Reference] = None
    step: Optional[ControlStep] = None
    u: Optional[np.ndarray] = None
    fired: Optional[np.ndarray] = None
    publish: bool = False
    keepalive: Optional[np.ndarray] = None


class RemoteLoop:
    """The remote's pipeline and bookkeeping for a :class:`RemoteConfig` (module docstring)."""

    def __init__(self, config: RemoteConfig):
        """Build the pipeline for the typed ``config`` (ppts_teleop/core/params/remote.py)."""
        self.config = p = config
        self.dt = p.dt
        self.feedback_max_age = p.feedback.max_age   # s
        self.feedback_prediction = p.feedback.prediction
        self.model = RobotModel.from_urdf(urdf_path(p.urdf))
        w = p.workspace
        self.scara = Scara(urdf_path(p.urdf), margin=w.margin, elbow=w.elbow)
        self.wmap = WorkspaceMap(scale=w.scale, yaw=w.yaw, offset=tuple(w.offset))
        r = p.reference
        self.reference = ReferenceGenerator(ReferenceConfig(
            dt=self.dt, omega=r.omega, v_max=r.v_max, a_max=r.a_max, lead=r.lead), n=2)
        self.watchdog = Watchdog(WatchdogConfig(p.watchdog.command_timeout,
                                                p.watchdog.feedback_timeout))
        self.safety = safety_config(p)
        self.deadman = Deadman(self.safety)
        self.limits = CommandLimits(self.safety)
        self.controller_config = PracticalConfig.from_dict(controller_dict(p))
        self.controller = PracticalController(self.controller_config, model=self.model)
        self.trigger = self._make_trigger(p)
        self.predictor = FeedbackPredictor(self.model, max_step=self.dt,
                                           max_age=p.feedback.max_age,
                                           command_delay=p.feedback.command_delay)
        self.stats = RunStats(p.controller.T)
        self.t_start: Optional[float] = None   # PPTS t0 on this loop's time scale (s)
        self.x1: Any = None                    # newest joint state (rad, rad/s), or None
        self.x2: Any = None
        self.feedback_stamp = math.nan
        self.feedback_effort: Any = np.zeros(2)
        self.sent: Deque[Tuple[float, np.ndarray]] = deque(maxlen=64)   # (send s, torque N m)
        self.ref_history: Deque[Tuple[Any, Any, Any]] = deque(maxlen=256)  # (s, x1d, dx1d)
        self.last_tick: Optional[float] = None
        self.last_event = [math.nan, math.nan]
        self.trigger_totals = np.zeros(2, dtype=int)
        self.keepalive = KeepAlive(p.command_keepalive)
        self.clock = ClockJump(back_tolerance=JUMP_BACK_TOLERANCE)

    def observe(self, now: float) -> float:
        """
        Check ``now`` (s) for a jump of this loop's clock; on one, re-base; return the jump (s).

        Called at every entry. Times held move by the jump less one period (t, the reference,
        the feedback age go on by one period); the watchdog and the deadman forget arrivals.
        """
        jump = self.clock.check(now)
        if jump:
            shift = jump - self.dt
            if self.t_start is not None:
                self.t_start += shift
            self.watchdog.forget()
            self.deadman.last = math.nan
            self.reference.shift(shift)
            self.feedback_stamp += shift
            self.sent = shifted(self.sent, shift, self.sent.maxlen)
            self.ref_history = shifted(self.ref_history, shift, self.ref_history.maxlen)
            if self.last_tick is not None:
                self.last_tick += shift
            self.keepalive.last_sent += shift   # NaN (nothing sent yet) stays NaN
        return jump

    def _make_trigger(self, p: RemoteConfig) -> Any:
        t = p.trigger
        return make_trigger(t.kind, list(t.beta), list(t.gamma), t.dynamic.lam,
                            t.dynamic.theta, t.dynamic.eta_max, n=2, dt=self.dt)

    def reconfigure(self, config: RemoteConfig) -> List[str]:
        """
        Apply the runtime parameters (:data:`RUNTIME`) of ``config`` from the next period on.

        The trigger is rebuilt when its parameters changed (its held command is kept, so the
        plant sees no jump); the watchdog timeouts, the workspace map and the feedback ages are
        replaced. Returns the sections changed. Structural fields are read-only (not applied).
        """
        old, self.config = self.config, config
        changed = []
        if config.trigger != old.trigger:
            u = self.trigger.u.copy()
            self.trigger = self._make_trigger(config)
            self.trigger.u[:] = u
            changed.append('trigger')
        if config.watchdog != old.watchdog:
            self.watchdog.config = WatchdogConfig(config.watchdog.command_timeout,
                                                  config.watchdog.feedback_timeout)
            changed.append('watchdog')
        w = config.workspace
        if w != old.workspace:
            self.wmap = WorkspaceMap(scale=w.scale, yaw=w.yaw, offset=tuple(w.offset))
            changed.append('workspace')
        if config.feedback != old.feedback:
            self.feedback_max_age = config.feedback.max_age
            self.predictor.max_age = config.feedback.max_age
            self.predictor.command_delay = config.feedback.command_delay
            changed.append('feedback')
        if config.command_keepalive != old.command_keepalive:
            self.keepalive.period = config.command_keepalive
            changed.append('command_keepalive')
        return changed

    def on_pose(self, now: float, stamp: float, position: Sequence[float]) -> PoseResult:
        """Map a command position (master frame, m) stamped ``stamp`` to a reference sample."""
        self.observe(now)
        if not self.deadman.admit(now):
            return PoseResult(False, reason='not enabled: the deadman input is not held')
        try:
            p_base = self.wmap.position(position)
        except DomainError as exc:
            self.stats.nan_drops += 1
            return PoseResult(False, reason=str(exc))
        p_base = self.limits.limit(stamp, p_base)     # workspace box, speed limit (safety.py)
        result = self.scara.ik(p_base)
        reason = ''
        if result.clamped:
            self.stats.ik_clamps += 1
            reason = (f'{np.round(p_base, 4).tolist()} m outside the workspace ({result.reason}), '
                      f'clamped to {np.round(result.reached, 4).tolist()} m')
        try:
            self.reference.add_sample(stamp, now, result.q)
        except DuplicateStamp as exc:
            self.stats.duplicates += 1
            return PoseResult(False, result.clamped, str(exc))
        except FutureStamp as exc:
            self.stats.future_stamps += 1
            return PoseResult(False, result.clamped, str(exc))
        except DomainError as exc:
            self.stats.out_of_order += 1
            return PoseResult(False, result.clamped, str(exc))
        self.watchdog.command(now)
        return PoseResult(True, result.clamped, reason)

    def on_feedback(self, now: float, stamp: float, x1: Any, x2: Any,
                    effort: Any = None) -> bool:
        """
        Keep the newest joint state: position (rad), velocity (rad/s), applied effort (N m).

        Returns False (and counts it) for a state that is not two finite values each.
        """
        self.observe(now)
        x1, x2 = _flat(x1), _flat(x2)
        if not _two_finite(x1) or not _two_finite(x2):
            self.stats.feedback_rejected += 1
            return False
        self.x1, self.x2 = x1, x2
        self.feedback_stamp = stamp
        effort = None if effort is None else _flat(effort)
        self.feedback_effort = (effort if effort is not None and _two_finite(effort)
                                else self.trigger.u.copy())
        self.watchdog.feedback(now)
        return True

    def control(self, now: float) -> Tick:
        """One control period at ``now``: watchdog, reference, controller, trigger."""
        tick = Tick()
        self.observe(now)
        if self.last_tick is not None:
            self.stats.periods.append(now - self.last_tick)
        self.last_tick = now
        decision = self.watchdog.evaluate(now)
        if decision.send_zero:
            tick.send_zero = True
            self.stats.zero_commands += 1
            self.keepalive.sent(now)
        if not self.reference.ready:
            return tick
        ref = self.reference.step(now)
        tick.ref = ref
        if not decision.control:
            return tick
        if decision.resumed:
            self.trigger.reset()  # the plant holds zero, not the trigger's last command
        if self.t_start is None:
            self.t_start = now
            self.keepalive.sent(now)   # silence counts from the start of control
            self.controller.reset(0.0)
            tick.started = float(np.linalg.norm(
                self.x1 - ref.x1d + self.controller.bt.delta_kc(0.0)))
        t = now - self.t_start
        tick.t = t
        age = now - self.feedback_stamp
        self.stats.feedback_age.append(age)
        if age > self.feedback_max_age:
            # Old state (the plant or this process was descheduled): hold the output.
            self.stats.skipped_periods += 1
            return self._keep_alive(now, tick)
        self._check_measured()
        x1, x2 = self.x1, self.x2
        if self.feedback_prediction:
            # To the time the reference belongs to (the generator's step grid, <= now).
            t_ref = self.reference.t
            assert t_ref is not None  # the generator has stepped (ready) before this period
            x1, x2 = self.predictor.predict(x1, x2, self.feedback_effort, self.feedback_stamp,
                                            t_ref, self.sent)
        step = self.controller.step(t, x1, x2, ref)
        self.stats.control_periods += 1
        self.ref_history.append((self.reference.t, ref.x1d.tolist(), ref.dx1d.tolist()))
        u, fired_l = self.trigger.offer(t, step.tau)   # (update with fired a list)
        self.controller.applied(u)
        tick.step, tick.u, tick.fired = step, u, np.array(fired_l)
        tick.publish = publish = True in fired_l
        if publish:
            self.sent.append((now, u.copy()))
            self.stats.commands_sent += 1
            totals = self.trigger_totals
            for j, f in enumerate(fired_l):   # (an in-place += of the bools cost 1 us)
                if f:
                    totals[j] += 1
            self.keepalive.sent(now)
            self._record_latency(now, decision)
        return self._keep_alive(now, tick)

    def _keep_alive(self, now: float, tick: Tick) -> Tick:
        """Set ``tick.keepalive`` to the held u after ``command_keepalive`` s with no send."""
        if not tick.publish and self.keepalive.due(now):
            tick.keepalive = self.trigger.u.copy()
        return tick

    def _record_latency(self, now: float, decision: Any) -> None:
        """
        Keep device sample -> effort command (s) of a command sent on a fresh command.

        Periods with a stale command (none newer than ``command_timeout``) are left out: their
        figure is the age of the held pose, not a latency. A figure beyond ``OTHER_CLOCK`` s
        means the stamps are on another clock (a bag's time, this node on the wall clock): it is
        counted, not kept, and the percentiles are then NaN (see :meth:`summary`).
        """
        if decision.hold_reference or \
                now - self.watchdog.last_command > self.watchdog.config.command_timeout:
            return
        latency = now - self.reference.stamp_in_use
        if abs(latency) >= OTHER_CLOCK:
            self.stats.latency_other_clock += 1
        else:
            self.stats.latency.append(latency)

    def _check_measured(self) -> None:
        """
        Constraint and error figures of the measured state against the reference of its stamp.

        The joint state describes the plant at its stamp s, so it is compared with x1d(s) (the
        reference of the control period at or before s) and the bounds at s: what the plant
        really did, free of the transport delay.
        """
        s = self.feedback_stamp
        hist = self.ref_history
        if not hist or s < hist[0][0] or s > hist[-1][0] + self.watchdog.config.feedback_timeout:
            return   # (a stamp past the newest reference: one of the old time line of a jump)
        k = len(hist) - 1
        while k > 0 and hist[k][0] > s:
            k -= 1
        tk, x1d, dx1d = hist[k]
        x1, x2, t_start = self.x1, self.x2, self.t_start
        if x1 is None or x2 is None or t_start is None:
            return
        ts = s - t_start
        if ts < 0.0:
            return
        h = s - tk
        (r1, r2), (dr1, dr2) = x1d, dx1d
        bt = self.controller.bt   # the kc / delta_kc form (PracticalConfig.constraint)
        kc = bt.kc(ts)
        d1, d2 = bt.delta_kc_values(ts)
        (q1, q2), (v1, v2) = x1.tolist(), x2.tolist()
        e1 = q1 - (r1 + dr1 * h)   # e1 against the reference at s, first order
        e2 = q2 - (r2 + dr2 * h)
        self.stats.record(ts, [e1, e2], [v1 - dr1, v2 - dr2],
                          [e1 + d1, e2 + d2], kc,                        # z1 = e1 + delta_kc
                          [-kc - d1, -kc - d2], [kc - d1, kc - d2])      # bounds on e1

    def inter_event(self, t: float, fired: Sequence[bool]) -> List[float]:
        """Inter-event times (s) of the joints that fired at ``t`` (NaN for the others)."""
        inter = []
        for j in range(2):
            if fired[j]:
                last = self.last_event[j]
                inter.append(t - last if math.isfinite(last) else math.nan)
                self.last_event[j] = t
            else:
                inter.append(math.nan)
        return inter

    def summary(self) -> Dict[str, Any]:
        """Figures of the run so far (SI units) as a dict."""
        s = self.stats
        trig = self.trigger.stats()
        after = s.samples_after_T > 0
        return {
            'state': self.watchdog.state.name,
            'control_periods': s.control_periods,
            'skipped_periods': s.skipped_periods,
            'commands_sent': s.commands_sent,
            'zero_commands': s.zero_commands,
            'keepalive_commands': self.keepalive.count,
            'trigger': self.config.trigger.kind,
            'trigger_beta': list(self.config.trigger.beta),
            'trigger_gamma': list(self.config.trigger.gamma),
            'trigger_counts': self.trigger_totals.tolist(),
            'trigger_min_inter_event': trig['min_inter_event'],
            'trigger_median_inter_event': trig['median_inter_event'],
            'constraint_violations': s.constraint_violations,
            'barrier_violations': s.barrier_violations,
            'z1_max_after_T': s.z1_max_after_T if after else None,
            'e1_max_after_T': s.e1_max_after_T if after else None,
            'e2_max_after_T': s.e2_max_after_T if after else None,
            'samples_after_T': s.samples_after_T,
            'eps_bound': self.config.controller.eps,
            'T': self.config.controller.T,
            'ik_clamps': s.ik_clamps,
            'nan_drops': s.nan_drops,
            'out_of_order_drops': s.out_of_order,
            'duplicate_drops': s.duplicates,
            'future_stamp_drops': s.future_stamps,
            'stamp_clock_jumps': self.reference.rebases,
            **self.clock.counts(),
            'deadman_refused': self.deadman.refused,
            'deadman_releases': self.deadman.releases,
            'workspace_box_clamps': self.limits.box_clamps,
            'speed_limited_commands': self.limits.speed_limited,
            'e2e_latency_other_clock': s.latency_other_clock,
            'e2e_latency_note': ('not measurable: command stamps on another clock than this '
                                 'node' if s.latency_other_clock and not s.latency else ''),
            'feedback_rejected': s.feedback_rejected,
            'stale_command_entries': self.watchdog.entered[WatchdogState.STALE_COMMAND],
            'stale_feedback_entries': self.watchdog.entered[WatchdogState.STALE_FEEDBACK],
            **{f'{name}_{q}': value for name, values in (
                ('e2e_latency', s.latency), ('control_period', s.periods),
                ('feedback_age', s.feedback_age))
               for q, value in zip(('p50', 'p99'), values.p50_p99())},
        }
