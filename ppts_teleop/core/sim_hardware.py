"""
Simulated joint-effort hardware: the plant behind a read/write face, as ros2_control's.

:class:`SimHardware` is what a ros2_control ``SystemInterface`` is to a controller manager: the
loop :meth:`~SimHardware.write` s an effort command, lets the hardware :meth:`~SimHardware.advance`
and :meth:`~SimHardware.read` s the joint state. Inside: the RK4 :class:`~ppts_teleop.core.plant.
Plant` (eq. 42 form), the seeded disturbance f(t) (:class:`SeededDisturbance`), the actuator
effort limits (commands are clipped, saturations counted) and the zero-order hold (a command is
held from its time on, also inside a long advance). Used alike by the ``scara_sim`` node, the
composed runner, the deterministic replay and the paper's simulation. Optionally (``brake``, the
``scara_sim`` node over DDS; off in the in-process loops) a :class:`~ppts_teleop.core.
command_watchdog.CommandWatchdog` brakes the plant when no valid command came for
``command_timeout`` s.

Times are seconds on the caller's clock: ``origin`` is the caller time of plant time 0 (set by
the first :meth:`~SimHardware.advance` when not given).
"""
from collections import deque
from dataclasses import dataclass
import math
from typing import Deque, List, Optional, Tuple, TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ppts_teleop.core.clock_jump import ClockJump, shifted
from ppts_teleop.core.command_watchdog import brake_config, BrakeConfig, CommandWatchdog
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.plant import Plant

if TYPE_CHECKING:
    from ppts_teleop.core.params.scara_sim import SimConfig
    from ppts_teleop.core.robot_model import RobotModel

__all__ = ['JointReading', 'SeededDisturbance', 'SimHardware']


class SeededDisturbance:
    """
    f(t) = A sin(w t) + n_k (N m): n_k Gaussian, seeded, held over 1 ms intervals.

    n_k is the k-th draw of the seeded generator for the hold interval k = floor(t / hold), a
    function of the seed and k alone (drawn in blocks, in order), whatever order f is queried in.
    """

    _BLOCK = 4096   # hold intervals drawn at a time

    def __init__(self, amplitude: npt.ArrayLike, frequency: npt.ArrayLike, noise_std: float,
                 seed: int, hold: float = 1e-3):
        """Amplitude A (N m), frequency w (rad/s), noise std (N m), seed, hold (s)."""
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.frequency = np.asarray(frequency, dtype=float)
        self.noise_std = float(noise_std)
        self.hold = hold
        self._rng = np.random.default_rng(seed)
        self._table = np.zeros((0, self.amplitude.size))
        if self.amplitude.shape == (2,) and self.frequency.shape == (2,):
            self.sinusoid_noise = self._sinusoid_noise   # the plant kernel's form (2 joints)

    def active(self) -> bool:
        """Return True when the disturbance is not identically zero."""
        return bool(np.any(self.amplitude != 0.0) or self.noise_std > 0.0)

    def _noise(self, k: int) -> np.ndarray:
        """Return the table of n_k with at least k + 1 rows."""
        table = self._table
        if k >= len(table):
            rows = max(self._BLOCK, k + 1 - len(table))
            more = (self._rng.normal(0.0, self.noise_std, (rows, self.amplitude.size))
                    if self.noise_std > 0.0 else np.zeros((rows, self.amplitude.size)))
            table = self._table = np.vstack([table, more])
        return table

    def __call__(self, t: float) -> np.ndarray:
        """Disturbance torque (N m) at plant time t (s)."""
        k = max(0, int(math.floor(t / self.hold)))
        return self.amplitude * np.sin(self.frequency * t) + self._noise(k)[k]

    def _sinusoid_noise(self, t_end: float) -> Tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        """
        Return (amplitude, frequency, hold, noise table) of f up to t_end (s), for the kernel.

        f_j(t) = amplitude_j sin(frequency_j t) + table[k, j] with k = int(t / hold + 1e-9)
        (the plant evaluates f at step midpoints, never within 1e-9 of a hold boundary).
        """
        k = int(t_end / self.hold + 1e-9) + 1
        return self.amplitude, self.frequency, self.hold, self._noise(k)


@dataclass(frozen=True, slots=True)
class JointReading:
    """
    One joint state: ``t`` (s, caller clock), ``q`` (rad), ``dq`` (rad/s), ``effort`` (N m).

    ``effort`` is the applied actuator torque (the held command clipped to the limits, or the
    brake effort of the last step while the command watchdog brakes).
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    effort: np.ndarray


# JointReading built without its dataclass __init__ (read() runs once per control period):
# object.__new__ and the slot setters, in field order.
_set_t, _set_q, _set_dq, _set_effort = (JointReading.__dict__[name].__set__
                                        for name in JointReading.__slots__)


def _reading(t: float, q: np.ndarray, dq: np.ndarray, effort: np.ndarray) -> JointReading:
    """Return JointReading(t, q, dq, effort), the same frozen object its __init__ makes."""
    reading = object.__new__(JointReading)
    _set_t(reading, t)
    _set_q(reading, q)
    _set_dq(reading, dq)
    _set_effort(reading, effort)
    return reading


class SimHardware:
    """
    A :class:`Plant` driven by held effort commands (module docstring).

    plant: the Plant (its ``effort_limit`` clips commands, its ``disturbance`` adds f(t)).
    origin: caller time (s) of plant time 0, or None (set by the first advance).
    max_catch_up: largest time (s) one advance integrates; older backlog is dropped (counted).
    brake: the command watchdog's BrakeConfig (None: off, the plain zero-order hold).
    """

    def __init__(self, plant: Plant, origin: Optional[float] = None,
                 max_catch_up: float = math.inf, brake: Optional[BrakeConfig] = None):
        """Wrap ``plant`` (see the class docstring)."""
        self.plant = plant
        self.nq = plant.nq
        self._shape = (self.nq,)
        self.dt = plant.dt
        self.origin = None if origin is None else float(origin)
        self.max_catch_up = float(max_catch_up)
        self.command = np.zeros(self.nq)   # held command (N m), as written
        # (caller time s, command) not yet applied
        self.pending: Deque[Tuple[float, np.ndarray]] = deque()
        limit = plant.effort_limit
        self._limit = None if limit is None else np.asarray(limit, dtype=float)
        self._limit_min = math.inf if limit is None else float(np.min(limit))
        self._limit_l = (None if self._limit is None
                         else np.broadcast_to(self._limit, (self.nq,)).tolist())
        self._effort_of: Optional[np.ndarray] = None   # the command _effort was clipped from
        self._effort = self.command
        self.watchdog = CommandWatchdog(brake or BrakeConfig(), self.nq, self._limit)
        self.stats = {'commands_received': 0, 'commands_rejected': 0, 'saturated_commands': 0,
                      'plant_steps': 0, 'late_ticks': 0, 'dropped_time': 0.0}
        self.clock = ClockJump()   # jumps of the caller's clock (core/clock_jump.py)

    @classmethod
    def from_params(cls, model: 'RobotModel', p: 'SimConfig', origin: Optional[float] = None,
                    brake: bool = False) -> 'SimHardware':
        """
        Build from the ``scara_sim`` config ``p`` (a SimConfig) for RobotModel ``model``.

        ``p`` is a :class:`~ppts_teleop.core.params.scara_sim.SimConfig`. Uses integration_step,
        effort_limit, initial_position/velocity, max_catch_up and the disturbance_* values; with
        ``brake`` (commands over a network) also command_timeout and brake_damping.
        """
        disturbance = SeededDisturbance(p.disturbance_amplitude, p.disturbance_frequency,
                                        p.disturbance_noise_std, p.disturbance_seed)
        plant = Plant(model, p.integration_step, effort_limit=p.effort_limit,
                      disturbance=disturbance if disturbance.active() else None)
        plant.reset(p.initial_position, p.initial_velocity, 0.0)
        return cls(plant, origin=origin, max_catch_up=p.max_catch_up,
                   brake=brake_config(p) if brake else None)

    @property
    def t(self) -> float:
        """Plant time (s) on the caller's clock (NaN before the origin is known)."""
        return math.nan if self.origin is None else self.origin + self.plant.t

    # ------------------------------------------------------------------------- write
    def write(self, effort: npt.ArrayLike, at: Optional[float] = None) -> bool:
        """
        Hold the torque ``effort`` (N m) from caller time ``at`` on (None: at once).

        Returns False (and counts it) for a command of the wrong length or with non-finite
        values; the previous command is then kept.
        """
        data = np.array(effort, dtype=float)
        values = data.tolist() if data.shape == self._shape else None
        stats = self.stats
        if values is None or not all(map(_isfinite, values)):
            stats['commands_rejected'] += 1
            return False
        stats['commands_received'] += 1
        saturated = self._saturated(values)
        if saturated:
            stats['saturated_commands'] += 1
        if at is None:
            if self.pending:
                self.pending.clear()
            self._hold(data)
            if not saturated:   # within the limits: the applied effort is the command itself
                self._effort_of = self._effort = data
        else:
            self._rebase(at)
            self.pending.append((at, data))
        return True

    # ------------------------------------------------------------------------- advance
    def align(self, now: float) -> None:
        """Make plant time now correspond to caller time ``now`` (s): the first tick or a jump."""
        self.origin = now - self.plant.t

    def _rebase(self, now: float) -> None:
        """
        Move the caller times held (origin, pending commands) by a jump of the caller's clock.

        The plant keeps its state and its time: it neither waits for the clock to pass its old
        time (a jump back) nor integrates the jump (forward); counted in ``self.clock``.
        """
        jump = self.clock.check(now)
        if jump and self.origin is not None:
            self.origin += jump
            self.pending = shifted(self.pending, jump)

    def advance(self, now: float, q_out: Optional[np.ndarray] = None) -> int:
        """
        Integrate up to caller time ``now`` (s) in plant steps; return the number of steps.

        Pending commands switch in at the plant step of their time. A backlog beyond
        ``max_catch_up`` is dropped (``late_ticks``, ``dropped_time``); a jump of the clock
        re-bases (:meth:`_rebase`). q after each step goes to ``q_out`` when given.
        """
        plant = self.plant
        self._rebase(now)
        if self.origin is None:
            self.align(now)
        assert self.origin is not None
        behind = now - (self.origin + plant.t)
        if behind > self.max_catch_up:
            self.stats['late_ticks'] += 1
            self.stats['dropped_time'] += behind - self.max_catch_up
            self.origin += behind - self.max_catch_up
            behind = self.max_catch_up
        steps = int(math.floor(behind / self.dt + 1e-6))
        if steps > 0:
            self._integrate(steps, q_out)
        pending = self.pending
        while pending and pending[0][0] <= now + 1e-9:
            self._hold(pending.popleft()[1])
        return steps

    def advance_steps(self, steps: int, q_out: Optional[np.ndarray] = None) -> None:
        """Integrate ``steps`` plant steps holding the command; q after each into ``q_out``."""
        if self.pending or self.watchdog.on:
            if self.origin is None:
                self.align(0.0)
            self._integrate(steps, q_out)
        else:
            self.plant.run(self.command, steps, q_out)
            self.stats['plant_steps'] += steps

    def _hold(self, command: np.ndarray) -> None:
        """Hold the valid ``command`` from the plant's now on (the watchdog notes it)."""
        self.command = command
        self.watchdog.command(self.plant.t)

    def _integrate(self, steps, q_out):
        """
        Run ``steps`` steps, switching to each pending command at the step of its time.

        With the watchdog on, a held command runs until ``command_timeout`` after it switched
        in; then every step brakes (the brake effort from that step's v) until the next one.
        """
        plant, pending, watchdog = self.plant, self.pending, self.watchdog
        assert self.origin is not None, 'integrated before the origin is known'
        done = 0
        while done < steps:
            t_step = self.origin + plant.t
            while pending and pending[0][0] <= t_step + 1e-9:
                self._hold(pending.popleft()[1])
            if pending:   # steps until the next command's time, at least one
                ahead = int(math.ceil((pending[0][0] - 1e-9 - t_step) / self.dt - 1e-12))
                n = min(steps - done, max(1, ahead))
            else:
                n = steps - done
            if watchdog.on:
                left = watchdog.steps_left(plant.t, self.dt)
                if left == 0:   # no valid command for command_timeout: brake up to the next
                    if plant.compiled:
                        watchdog.braked(plant.run_braking(
                            watchdog.kernel_args(), n,
                            None if q_out is None else q_out[done:done + n]))
                        done += n
                    else:       # the reference: the brake effort from each step's v
                        plant.run(watchdog.brake(plant.v), 1,
                                  None if q_out is None else q_out[done:done + 1])
                        done += 1
                    continue
                n = min(n, left)
            plant.run(self.command, n, None if q_out is None else q_out[done:done + n])
            done += n
        self.stats['plant_steps'] += steps

    # ------------------------------------------------------------------------- read
    def read(self) -> 'JointReading':
        """Return the joint state as a :class:`JointReading` (arrays are not modified later)."""
        plant = self.plant
        if self.watchdog.braking:
            return _reading(self.t, plant.q, plant.v, self.watchdog.effort)
        command = self.command
        if command is not self._effort_of:   # clip once per command, not once per read
            self._effort = self._clipped(command)
            self._effort_of = command
        return _reading(self.t, plant.q, plant.v, self._effort)

    def _saturated(self, values: List[float]) -> bool:
        """Tell whether a command (floats, N m) exceeds an effort limit."""
        return max(map(abs, values)) > self._limit_min and any(
            abs(v) > lim for v, lim in zip(values, self._limit_l or ()))

    def _clipped(self, command: np.ndarray) -> np.ndarray:
        """Return ``command`` clipped to the effort limits (itself when it is within them)."""
        if self._limit is None or not self._saturated(command.tolist()):
            return command
        return np.clip(command, -self._limit, self._limit)


_isfinite = math.isfinite   # write() runs once per control period


def check_substeps(period: float, dt: float) -> int:
    """Return period / dt (an integer >= 1), or raise ConfigError when it is not one."""
    n = int(round(period / dt))
    if n < 1 or abs(n * dt - period) > 1e-9 * period:
        raise ConfigError(f'the control period {period} s must be a multiple of the plant step '
                          f'{dt} s')
    return n
