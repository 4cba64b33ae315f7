"""
The drive's command watchdog: no valid effort command for ``command_timeout`` -> brake.

The plant holds the last effort command (zero-order hold, which event triggering needs: between
events nothing is sent). When the remote dies that hold would last forever and the robot would
be uncontrolled. The remote therefore re-sends its held command after ``command_keepalive`` s of
silence (``core/remote_loop.py``), and the drive side watches the commands: with none valid for
``command_timeout`` s it applies the brake effort

    u_b = clip(-D v, -effort_limit, effort_limit)        (D = brake_damping, N m s/rad)

instead of the held command, a safe stop as a drive's SS1 (controlled stop), until the next
valid command. Before the first command ever it brakes too (the robot is at rest: u_b = 0).
u_b is evaluated from v at every plant step, as a drive's velocity loop at 1/integration_step
Hz. Without clipping the kinetic energy E = v'M(q)v/2 then decays as dE/dt = -v'Dv <= -2 mu E,
mu = min over q of the smallest eigenvalue of D x = lambda M(q) x (the Coriolis terms do no
work; the SCARA's axes are vertical, gravity does none either); clipped, E still never grows.
:func:`brake_decay` gives mu, and m_min for the speed bound |v| <= sqrt(2 E / m_min). The
defaults D = (5, 2) N m s/rad give mu = 14.3 1/s on the SCARA and are never clipped below its
velocity limits (6, 8 rad/s: |D v| <= 30, 16 N m < 40, 20 N m).

Times are plant seconds (``Plant.t``): they follow the caller's clock (the node clock, so
``use_sim_time`` works) and are monotonic across clock jumps and dropped backlog.
"""
from dataclasses import dataclass
import math
from typing import Optional, Tuple, TYPE_CHECKING

import numpy as np

from ppts_teleop.core.errors import ConfigError

if TYPE_CHECKING:
    from ppts_teleop.core.params.scara_sim import SimConfig
    from ppts_teleop.core.robot_model import RobotModel

__all__ = ['BrakeConfig', 'CommandWatchdog', 'brake_config', 'brake_decay']


@dataclass(frozen=True)
class BrakeConfig:
    """``command_timeout`` (s, 0 = off) and ``brake_damping`` D per joint (N m s/rad)."""

    command_timeout: float = 0.0
    brake_damping: Tuple[float, ...] = (5.0, 2.0)

    def __post_init__(self) -> None:
        timeout = self.command_timeout
        if not (math.isfinite(timeout) and timeout >= 0.0):
            raise ConfigError(f'command_timeout must be finite and >= 0 s, got {timeout}')
        if not all(math.isfinite(d) and d > 0.0 for d in self.brake_damping):
            raise ConfigError(f'brake_damping must be finite and > 0, got '
                              f'{list(self.brake_damping)}')


def brake_config(p: 'SimConfig') -> BrakeConfig:
    """Return the BrakeConfig of the ``scara_sim`` config ``p``."""
    return BrakeConfig(p.command_timeout, tuple(p.brake_damping))


def brake_decay(model: 'RobotModel', damping: Tuple[float, ...],
                samples: int = 721) -> Tuple[float, float]:
    """
    Return (mu 1/s, m_min kg m^2) of the brake D = ``damping`` on a 2-joint planar ``model``.

    Its M(q) depends on q2 alone (sampled over the joint's range): mu is the smallest
    eigenvalue of M^-1 D, m_min the smallest of M (module docstring for the bounds they give).
    """
    lo = max(-math.pi, float(model.lower_limit[1]))
    hi = min(math.pi, float(model.upper_limit[1]))
    d = np.diag(np.asarray(damping, dtype=float))
    mu, m_min = math.inf, math.inf
    for q2 in np.linspace(lo, hi, samples):
        m = model.mass(np.array([0.0, q2]))
        mu = min(mu, float(np.min(np.linalg.eigvals(np.linalg.solve(m, d)).real)))
        m_min = min(m_min, float(np.linalg.eigvalsh(m)[0]))
    return mu, m_min


class CommandWatchdog:
    """
    When the held command is no longer valid, and the brake effort then (module docstring).

    config: a BrakeConfig (replace it to reconfigure). effort_limit: per joint (N m) or None.
    """

    def __init__(self, config: BrakeConfig, nq: int,
                 effort_limit: Optional[np.ndarray] = None):
        """Watch the commands of an ``nq``-joint plant (module docstring)."""
        self.config = config
        self.nq = nq
        self._limit = None if effort_limit is None else np.broadcast_to(
            np.asarray(effort_limit, dtype=float), (nq,))
        self.last: Optional[float] = None   # plant time (s) of the newest valid command
        self.braking = False
        self.timeouts = 0                   # times braking began after a valid command
        self.effort = np.zeros(nq)          # the brake effort of the last braking step (N m)
        self._args_of: Optional[BrakeConfig] = None   # kernel_args() is for this config
        self._args = np.empty(0)

    @property
    def on(self) -> bool:
        """Tell whether the watchdog is enabled (command_timeout > 0)."""
        return self.config.command_timeout > 0.0

    def command(self, t: float) -> None:
        """Note a valid command held from plant time ``t`` (s) on: braking ends."""
        self.last = t
        self.braking = False

    def age(self, t: float) -> float:
        """Return the time (s) since the newest valid command at plant time t (inf: none)."""
        return math.inf if self.last is None else t - self.last

    def steps_left(self, t: float, dt: float) -> int:
        """Return how many plant steps of ``dt`` s from ``t`` the held command may still run."""
        if self.last is None:
            return 0
        return max(0, int(math.ceil((self.last + self.config.command_timeout - t) / dt - 1e-6)))

    def brake(self, v: np.ndarray) -> np.ndarray:
        """Return u_b = clip(-D v) (N m) for the joint velocities ``v`` (rad/s); counts entries."""
        u = -np.asarray(self.config.brake_damping, dtype=float) * v
        if self._limit is not None:
            u = np.clip(u, -self._limit, self._limit)
        return self.braked(u)

    def braked(self, u: np.ndarray) -> np.ndarray:
        """Note the brake effort ``u`` (N m) of a braking step (what :meth:`brake` returns)."""
        if not self.braking:
            self.braking = True
            if self.last is not None:
                self.timeouts += 1
        self.effort = u
        return u

    def kernel_args(self) -> np.ndarray:
        """Return (D, effort limit) as the compiled plant's ``Plant.run_braking`` takes them."""
        config = self.config
        if self._args_of is not config:      # the config is replaced to reconfigure
            lim = np.full(self.nq, np.inf) if self._limit is None else self._limit
            self._args = np.concatenate((np.asarray(config.brake_damping, dtype=float), lim))
            self._args_of = config
        return self._args
