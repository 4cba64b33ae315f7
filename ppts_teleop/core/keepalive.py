"""
The remote's keep-alive: the held effort command re-sent after ``command_keepalive`` s of silence.

Event triggering (eqs. 9-10) sends an effort command only when the trigger fires; in between the
plant holds the last one. When the robot holds a pose, nothing may be sent for a long time, so
silence does not tell a quiet remote from a dead one. While the remote controls (TRACKING,
STALE_COMMAND, a pose held because the deadman is released included), a period in which nothing
was sent for ``command_keepalive`` s re-sends the held command u unchanged. It is not a trigger
event: the trigger's state, u and all the controller does are the same with and without it; what
changes is only that the plant's command watchdog (core/command_watchdog.py) sees a valid command
at least every ``command_keepalive`` s, so it brakes only when the remote is gone (or cut off).

In STALE_FEEDBACK the remote sends its one zero and then nothing: the plant's watchdog brakes
after its ``command_timeout``. That is the safe choice: a zero effort held by keep-alives would
let the arm coast on at the speed it had, and without feedback the remote cannot tell.
"""
import math

from ppts_teleop.core.errors import ConfigError

__all__ = ['KEEPALIVE_LABEL', 'KeepAlive']

KEEPALIVE_LABEL = 'keepalive'
"""``layout.dim[0].label`` of a keep-alive effort command: recordings tell it from an event."""


class KeepAlive:
    """Tell when the held command is due again: ``period`` s (0: never) after the last send."""

    def __init__(self, period: float):
        """Keep-alive every ``period`` s of silence (0: off)."""
        self.period = period
        self.last_sent = math.nan   # time (s) of the newest command sent, NaN: none yet
        self.count = 0              # keep-alives sent

    @property
    def period(self) -> float:
        """Seconds of silence before a keep-alive (0: off)."""
        return self._period

    @period.setter
    def period(self, value: float) -> None:
        if not (math.isfinite(value) and value >= 0.0):
            raise ConfigError(f'command_keepalive must be finite and >= 0 s, got {value}')
        self._period = float(value)

    def sent(self, now: float) -> None:
        """Note that a command (an event, a zero, the start of control) went out at ``now``."""
        self.last_sent = now

    def due(self, now: float) -> bool:
        """Tell (and count) whether a keep-alive is to be sent at ``now`` (s); notes it sent."""
        if self._period > 0.0 and now - self.last_sent >= self._period - 1e-9:
            self.count += 1
            self.last_sent = now
            return True
        return False
