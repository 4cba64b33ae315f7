"""
The one closed loop: read -> update -> write -> advance, on a fixed control grid.

As ros2_control's ``ros2_control_node`` runs ``read()``, ``update()``, ``write()`` every period,
:class:`ClosedLoop` runs, per control period at time ``now``:

1. ``reading = hardware.read()`` (a :class:`~ppts_teleop.core.sim_hardware.JointReading`),
   delivered ``feedback_delay`` periods late (None before the first one is due, or the initial
   reading repeated when ``prefill``);
2. ``command = update(now, reading)``: the controller side (None: keep the held command;
   :data:`STOP`: end the run before the plant moves);
3. ``hardware.write(command)``;
4. ``hardware.advance_steps(substeps, q_sub)``: the plant under the zero-order-held command for
   one control period (q after every plant step in :attr:`ClosedLoop.q_sub`).

:meth:`ClosedLoop.run_until` runs every period of the grid that is due by a clock time, as a
simulated robot under ros2_control can (lockstep of an in-process plant); a backlog over
``max_backlog`` is dropped and the hardware re-aligned. Used by ``simulate`` (paper results),
the deterministic replay and the composed remote.
"""
from collections import deque
import math
from typing import Any, Callable, Deque, List, Optional

import numpy as np

from ppts_teleop.core.clock_jump import ClockJump
from ppts_teleop.core.sim_hardware import check_substeps, JointReading, SimHardware

__all__ = ['ClosedLoop', 'STOP']

STOP = object()
"""Returned by an ``update`` to end the run before the plant moves (e.g. divergence)."""


class ClosedLoop:
    """
    read -> update -> write -> advance over ``hardware`` every ``period`` s (module doc).

    update(now, reading) -> command (N m), None (hold) or STOP. feedback_delay: periods between
    a reading and its delivery to update. prefill: deliver the first reading until the delayed
    ones are due (else None).
    """

    def __init__(self, hardware: SimHardware,
                 update: Callable[[float, Optional[JointReading]], Any], period: float,
                 feedback_delay: int = 0, prefill: bool = False,
                 max_backlog: float = math.inf):
        """Set up the loop (see the class docstring)."""
        if feedback_delay < 0:
            raise ValueError('feedback_delay must be >= 0')
        self.hardware = hardware
        self.update = update
        self.period = float(period)
        self.substeps = check_substeps(self.period, hardware.dt)
        self.q_sub = np.empty((self.substeps, hardware.nq))
        self.feedback_delay = int(feedback_delay)
        self.prefill = prefill
        self.max_backlog = float(max_backlog)
        self.clock_offset = 0.0          # hardware clock minus loop clock (s), run_until
        # observer(reading) after each run_until that ran
        self.observers: List[Callable[[Optional[JointReading]], Any]] = []
        self.current: Optional[JointReading] = None              # the newest reading (undelayed)
        self._fed: Deque[JointReading] = deque()
        self.next_slot: Optional[float] = None   # time (s) of the next period of run_until
        self.late_periods = 0            # periods run a period or more behind the clock
        self.dropped_periods = 0         # periods dropped beyond max_backlog
        self.clock = ClockJump()         # run_until's clock (core/clock_jump.py)

    def step(self, now: float, q_out: Optional[np.ndarray] = None) -> bool:
        """
        Run one control period at ``now`` (s); False when update returned STOP.

        q after every plant step goes to ``q_out`` (substeps, nq) when given, else to q_sub.
        """
        hw = self.hardware
        current = self.current = hw.read()
        reading: Optional[JointReading] = current
        if self.feedback_delay:
            fed = self._fed
            if self.prefill and not fed:
                fed.extend([current] * self.feedback_delay)
            fed.append(current)
            reading = fed.popleft() if len(fed) > self.feedback_delay else None
        command = self.update(now, reading)
        if command is STOP:
            return False
        if command is not None:
            hw.write(command)
        hw.advance_steps(self.substeps, self.q_sub if q_out is None else q_out)
        return True

    def run_until(self, now: float) -> int:
        """
        Run every period due by clock time ``now`` (s); return how many ran.

        The first call starts the grid at ``now`` with the hardware aligned to it (hardware
        time = loop time + ``clock_offset``); then each of ``observers`` is called with the
        reading of the last period run (e.g. a joint state publisher).
        """
        period = self.period
        back = self.clock.check(now) < 0.0   # the clock jumped back: the grid starts again
        if self.next_slot is None or back or now - self.next_slot > self.max_backlog:
            if self.next_slot is not None and not back:
                self.dropped_periods += int((now - self.next_slot) / period)
            self.next_slot = now
            self.hardware.align(now + self.clock_offset)
        ran = 0
        while self.next_slot <= now + 1e-9:
            slot = self.next_slot
            if now - slot >= period:
                self.late_periods += 1
            self.step(slot)
            ran += 1
            self.next_slot = slot + period
        if ran:
            for observer in self.observers:
                observer(self.current)
        return ran
