"""
Deterministic replay: operator samples through fusion, delay, IK, controller and plant, no DDS.

:class:`TeleopPipeline` advances the whole teleoperation chain in fixed control steps on bag time,
with the nodes' own core classes: hand samples enter the master's :class:`~ppts_teleop.core.
master_loop.MasterLoop` when they arrived (bag receive time) at their header stamps; every master
period its command goes into the relay's :class:`~ppts_teleop.core.relay_loop.RelayLoop`;
released commands reach the remote's :class:`~ppts_teleop.core.remote_loop.RemoteLoop`; the
plant is a :class:`~ppts_teleop.core.sim_hardware.SimHardware` built from the ``scara_sim``
parameters (disturbance included), integrated under the zero-order-held effort command and fed
back ``feedback_delay`` control periods late (default one: the DDS hop between plant and remote,
which the live remote predicts over), all in one :class:`~ppts_teleop.core.closed_loop.
ClosedLoop`. The same inputs give the same outputs, bit for bit, on one machine.
"""
from dataclasses import dataclass, field
import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ppts_teleop.core.closed_loop import ClosedLoop
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.master_loop import MasterLoop
from ppts_teleop.core.params.master import MasterConfig
from ppts_teleop.core.params.relay import RelayConfig
from ppts_teleop.core.params.remote import RemoteConfig
from ppts_teleop.core.params.scara_sim import SimConfig
from ppts_teleop.core.relay_loop import RelayLoop
from ppts_teleop.core.remote_loop import RemoteLoop
from ppts_teleop.core.sim_hardware import JointReading, SimHardware

__all__ = ['HandSample', 'TeleopPipeline', 'ReplayResult']


@dataclass(frozen=True)
class HandSample:
    """A device sample: ``arrival`` receive time (s), ``side``, ``stamp`` (s), position (m)."""

    arrival: float
    side: str
    stamp: float
    position: tuple


@dataclass
class ReplayResult:
    """Per control period traces (arrays, one row per period) and the remote's summary."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    x1d: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    z1: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    u: np.ndarray
    event_t: np.ndarray
    event_u: np.ndarray
    tool: np.ndarray
    tool_desired: np.ndarray
    summary: dict = field(default_factory=dict)

    def arrays(self) -> Dict[str, np.ndarray]:
        """Return the traces as a dict name -> array (what :func:`numpy.savez` stores)."""
        return {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}


_ROWS = ('q', 'v', 'x1d', 'e1', 'e2', 'z1', 'lower', 'upper', 'u')   # per period, 2 joints


class TeleopPipeline:
    """
    Master, relay, remote and plant typed configs (as the nodes' params files give them).

    The master, relay and remote run as :class:`MasterLoop`, :class:`RelayLoop` and
    :class:`RemoteLoop` (the nodes' own core), the plant as :class:`SimHardware` (disturbance
    included), all in the one :class:`ClosedLoop`.
    """

    def __init__(self, master: MasterConfig, relay: RelayConfig, remote: RemoteConfig,
                 sim: SimConfig, feedback_delay: int = 1):
        self.master = MasterLoop(master)
        self.relay = RelayLoop(relay)
        self.remote = RemoteLoop(remote)
        self.dt = self.remote.dt
        self.hardware = SimHardware.from_params(self.remote.model, sim, origin=0.0)
        self.loop = ClosedLoop(self.hardware, self._update, self.dt,
                               feedback_delay=int(feedback_delay))
        self._samples: List[HandSample] = []
        self._k_sample = 0
        self._base = 0.0
        self._next_master = self.master.period
        self._t_rows: List[float] = []                   # per period traces (run)
        self._rows: List[float] = []                     # _ROWS' two values each, flat
        self._events: Tuple[List[float], List[np.ndarray]] = ([], [])

    def _update(self, now: float, reading: Optional[JointReading]) -> Optional[np.ndarray]:
        """One control period at ``now``: operator samples, master, link, remote (the update)."""
        samples, base = self._samples, self._base
        master, remote = self.master, self.remote
        while self._k_sample < len(samples) and samples[self._k_sample].arrival - base <= now:
            s = samples[self._k_sample]
            master.on_sample(s.side, s.stamp - base, s.position)
            self._k_sample += 1
        if now >= self._next_master - 1e-12:
            self._next_master += master.period
            fused = master.tick(now)
            if fused is not None:
                self.relay.push(now, fused)
        for _, (stamp, position, _) in self.relay.pop_due(now):
            remote.on_pose(now, stamp, position)
        if reading is not None:
            remote.on_feedback(now, reading.t, reading.q, reading.dq, reading.effort)
        tick = remote.control(now)
        command: Optional[np.ndarray] = None
        if tick.send_zero:
            command = np.zeros(2)
        if tick.keepalive is not None:   # the held command again: the plant's is unchanged
            command = tick.keepalive
        if tick.publish:
            command = np.array(tick.u, dtype=float)
            self._events[0].append(tick.t)
            self._events[1].append(command)   # a new array: kept as sent
        if tick.step is not None and tick.ref is not None:
            step = tick.step
            u = command if command is not None else self.hardware.command
            self._t_rows.append(tick.t)
            self._rows.extend((*remote.x1.tolist(), *remote.x2.tolist(),
                               *tick.ref.x1d.tolist(), *step.e1.tolist(), *step.e2.tolist(),
                               *step.z1.tolist(), *step.lower.tolist(), *step.upper.tolist(),
                               *u.tolist()))   # the order of _ROWS
        return command

    def run(self, samples: Sequence[HandSample], t_end: Optional[float] = None) -> ReplayResult:
        """
        Drive ``samples`` (HandSample, any order) through the chain; return a ReplayResult.

        Time 0 is the first sample's arrival; the run ends ``t_end`` s later (default: the last
        arrival plus the link delay plus one second).
        """
        samples = sorted(samples, key=lambda s: s.arrival)
        if not samples:
            raise ConfigError('no hand samples to replay')
        self._samples, self._k_sample, self._base = samples, 0, samples[0].arrival
        if t_end is None:
            t_end = samples[-1].arrival - self._base + self.relay.delay + 1.0
        n_steps = int(math.floor(t_end / self.dt + 1e-9))
        self._t_rows, self._rows = [], []
        self._events = ([], [])
        step = self.loop.step
        dt = self.dt
        for k in range(1, n_steps + 1):
            step(k * dt)
        rows = np.array(self._rows, dtype=float).reshape(-1, len(_ROWS), 2)
        arrays = {'t': np.array(self._t_rows, dtype=float)}
        arrays.update((name, np.ascontiguousarray(rows[:, j])) for j, name in enumerate(_ROWS))
        tool = self.remote.scara.fk_many(arrays['q'])
        tool_d = self.remote.scara.fk_many(arrays['x1d'])
        event_t, event_u = self._events
        return ReplayResult(event_t=np.array(event_t), event_u=np.array(event_u).reshape(-1, 2),
                            tool=tool, tool_desired=tool_d, summary=self.remote.summary(),
                            **arrays)
