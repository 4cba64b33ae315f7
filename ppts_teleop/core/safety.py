"""
Operator safety on the remote side, without ROS: the enable (deadman) input and command limits.

- :class:`Deadman`: the robot follows commands only while the operator holds an enable input
  (a ``std_msgs/Bool``, or a button of the device's ``sensor_msgs/Joy``). The input must be fresh:
  a press older than ``enable_timeout`` counts as released, so a dead operator station stops the
  robot as a released button does. Without an enable input configured (``require_enable`` off,
  as for the shipped bags, which have no buttons) every command passes.
- :class:`CommandLimits`: a commanded tool position (robot base frame, m) is kept inside a
  rectangular workspace box and moves no faster than ``speed_limit`` (m/s) from the previous
  accepted one (in stamp time). Each limit counts the commands it changed, for diagnostics.

A command refused by the deadman is dropped (the reference holds the last pose, the watchdog's
stale-command policy then brings the robot to rest there): the robot does not move.
"""
from dataclasses import dataclass
import math
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from ppts_teleop.core.errors import ConfigError

__all__ = ['SafetyConfig', 'Deadman', 'CommandLimits']


@dataclass(frozen=True)
class SafetyConfig:
    """
    Defaults of the remote's safety parameters (one place for them).

    ``require_enable``: commands need a fresh enable press; ``enable_timeout`` (s);
    ``workspace_box`` [x_min, x_max, y_min, y_max] (m, robot base; all zero: no box);
    ``speed_limit`` (m/s, 0: none).
    """

    require_enable: bool = False
    enable_timeout: float = 0.25
    workspace_box: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    speed_limit: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.enable_timeout) and self.enable_timeout > 0.0):
            raise ConfigError(f'enable_timeout must be finite and > 0 s, got '
                              f'{self.enable_timeout}')
        box = tuple(float(v) for v in self.workspace_box)
        if len(box) != 4 or not all(math.isfinite(v) for v in box):
            raise ConfigError(f'workspace_box needs 4 finite values, got {list(box)}')
        if any(box) and not (box[0] < box[1] and box[2] < box[3]):
            raise ConfigError(f'workspace_box needs x_min < x_max and y_min < y_max, got '
                              f'{list(box)}')
        object.__setattr__(self, 'workspace_box', box)
        if not (math.isfinite(self.speed_limit) and self.speed_limit >= 0.0):
            raise ConfigError(f'speed_limit must be finite and >= 0 m/s, got {self.speed_limit}')


class Deadman:
    """The enable input's state: ``press(now, held)`` on each message, ``enabled(now)``."""

    def __init__(self, config: SafetyConfig):
        self.config = config
        self.held = False
        self.last = math.nan            # local time (s) of the newest enable message
        self.refused = 0                # commands dropped while not enabled
        self.releases = 0               # enabled -> not enabled transitions seen

    def press(self, now: float, held: bool) -> None:
        """Record the enable input ``held`` (True: pressed) received at local time ``now`` (s)."""
        if self.held and not held:
            self.releases += 1
        self.held = bool(held)
        self.last = float(now)

    def enabled(self, now: float) -> bool:
        """Tell whether commands may move the robot at ``now`` (s): fresh press, or no deadman."""
        if not self.config.require_enable:
            return True
        return self.held and now - self.last <= self.config.enable_timeout

    def admit(self, now: float) -> bool:
        """Return ``enabled(now)``; count the command as refused when it is not."""
        ok = self.enabled(now)
        if not ok:
            self.refused += 1
        return ok


class CommandLimits:
    """Workspace box and speed limit on commanded tool positions (module docstring)."""

    def __init__(self, config: SafetyConfig):
        self.config = config
        self.box_clamps = 0
        self.speed_limited = 0
        self._last: Optional[Tuple[float, np.ndarray]] = None   # (stamp s, position m)

    def limit(self, stamp: float, position: Union[Sequence[float], np.ndarray]) -> np.ndarray:
        """Return ``position`` (m, x y [z]) inside the box and within the speed limit."""
        p = np.array(position, dtype=float)
        box = self.config.workspace_box
        if any(box):
            clamped = np.array([min(max(p[0], box[0]), box[1]), min(max(p[1], box[2]), box[3])])
            if not np.array_equal(clamped, p[:2]):
                self.box_clamps += 1
                p[:2] = clamped
        if self.config.speed_limit > 0.0 and self._last is not None:
            last_stamp, last_p = self._last
            reach = self.config.speed_limit * max(stamp - last_stamp, 0.0)
            step = p[:2] - last_p[:2]
            distance = float(np.linalg.norm(step))
            if distance > reach:
                self.speed_limited += 1
                p[:2] = last_p[:2] + step * (reach / distance)
        self._last = (float(stamp), p.copy())
        return p
