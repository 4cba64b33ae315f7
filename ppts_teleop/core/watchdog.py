"""
Stale-data policy of the remote controller: what to do when commands or feedback stop.

States (evaluated at every control step, local clock, seconds):

- ``WAITING``: no command sample or no joint feedback has ever arrived. Nothing is published;
  tracking (and the PPTS clock t0) has not started.
- ``TRACKING``: both are fresh. The controller runs and the event trigger decides what is sent
  (plus the keep-alive of the held command, core/keepalive.py, here and in STALE_COMMAND).
- ``STALE_COMMAND``: no new command pose for more than ``command_timeout`` while feedback is
  fresh. The reference holds the last commanded pose and its velocity decays to zero (the
  reference filter's input is held), the controller keeps running, so the robot comes to rest at
  the last commanded pose and holds it. Fresh commands resume tracking without a reset.
- ``STALE_FEEDBACK``: no joint state for more than ``feedback_timeout``. Without feedback the
  controller cannot act safely: no new effort is computed from old data. Exactly one zero-effort
  command is published on entering the state (the plant's zero-order hold then holds zero, and
  scara_sim's command watchdog brakes after its own timeout: no keep-alives here), and nothing else
  until feedback is fresh again. On recovery ``resumed`` is set once so that the
  caller restarts the event trigger (its held command is no longer what the plant applies).
  Stale feedback takes precedence over a stale command.

Staleness is confirmed on two consecutive evaluations with no arrival in between: when the
consumer itself was descheduled, its first (late) evaluation may run before the executor has
delivered the messages that queued meanwhile; only the next evaluation can tell.
"""
from dataclasses import dataclass
import enum
import math
from typing import Dict

from ppts_teleop.core.errors import ConfigError

__all__ = ['WatchdogState', 'WatchdogConfig', 'WatchdogDecision', 'Watchdog']


class WatchdogState(enum.Enum):
    """Operating state of the remote controller."""

    WAITING = 0
    TRACKING = 1
    STALE_COMMAND = 2
    STALE_FEEDBACK = 3


@dataclass(frozen=True)
class WatchdogConfig:
    """Timeouts (s) after which commands and feedback count as stale."""

    command_timeout: float = 0.25
    feedback_timeout: float = 0.02

    def __post_init__(self) -> None:
        for name in ('command_timeout', 'feedback_timeout'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f'{name} must be finite and > 0 s, got {value}')


@dataclass(frozen=True)
class WatchdogDecision:
    """
    What the control step may do.

    ``control``: run the controller and let the trigger publish; ``hold_reference``: the command
    is stale (the reference is held); ``send_zero``: publish one zero-effort command now;
    ``resumed``: feedback came back after being stale (restart the trigger).
    """

    state: WatchdogState
    control: bool
    hold_reference: bool
    send_zero: bool
    resumed: bool


class Watchdog:
    """Pure state machine of the stale-data policy (module doc); feed it arrival times."""

    def __init__(self, config: WatchdogConfig):
        self.config = config
        self.last_command = math.nan
        self.last_feedback = math.nan
        self.state = WatchdogState.WAITING
        self.entered: Dict[WatchdogState, int] = dict.fromkeys(WatchdogState, 0)
        self.zero_commands = 0
        self._suspect: Dict[str, bool] = {'command': False, 'feedback': False}

    def command(self, t: float) -> None:
        """Record the arrival of a valid command sample at local time t (s)."""
        self.last_command = float(t)
        self._suspect['command'] = False

    def feedback(self, t: float) -> None:
        """Record the arrival of a valid joint state at local time t (s)."""
        self.last_feedback = float(t)
        self._suspect['feedback'] = False

    def forget(self) -> None:
        """
        Count every arrival so far as long ago: the clock jumped, their times are on its old line.

        Data that arrive again are fresh at once; if none do, the state goes stale as usual.
        """
        self.last_command = self.last_feedback = -math.inf

    def evaluate(self, t: float) -> WatchdogDecision:
        """Decide what the control step at local time t (s) may do; updates the state."""
        cfg, suspect = self.config, self._suspect
        last_command, last_feedback = self.last_command, self.last_feedback
        previous = self.state
        waiting = previous == WatchdogState.WAITING
        # late: older than its timeout (never arrived: infinitely old); stale: late at the
        # previous evaluation too, or while waiting (module doc)
        fb_late = (math.inf if math.isnan(last_feedback)
                   else t - last_feedback) > cfg.feedback_timeout
        fb_stale = fb_late and (suspect['feedback'] or waiting)
        suspect['feedback'] = fb_late
        cmd_late = (math.inf if math.isnan(last_command)
                    else t - last_command) > cfg.command_timeout
        cmd_stale = cmd_late and (suspect['command'] or waiting)
        suspect['command'] = cmd_late
        if waiting:
            # Tracking starts when both a command and feedback are present and fresh.
            state = WatchdogState.WAITING if fb_stale or cmd_stale else WatchdogState.TRACKING
        elif fb_stale:
            state = WatchdogState.STALE_FEEDBACK
        elif cmd_stale:
            state = WatchdogState.STALE_COMMAND
        else:
            state = WatchdogState.TRACKING
        send_zero = (state == WatchdogState.STALE_FEEDBACK
                     and previous != WatchdogState.STALE_FEEDBACK)
        resumed = (previous == WatchdogState.STALE_FEEDBACK
                   and state in (WatchdogState.TRACKING, WatchdogState.STALE_COMMAND))
        if state != previous:
            self.entered[state] += 1
        if send_zero:
            self.zero_commands += 1
        self.state = state
        return _DECISIONS[state, send_zero, resumed]


def _decision(state: WatchdogState, send_zero: bool, resumed: bool) -> WatchdogDecision:
    control = state in (WatchdogState.TRACKING, WatchdogState.STALE_COMMAND)
    return WatchdogDecision(state=state, control=control,
                            hold_reference=state == WatchdogState.STALE_COMMAND,
                            send_zero=send_zero, resumed=resumed)


_DECISIONS = {(state, send_zero, resumed): _decision(state, send_zero, resumed)
              for state in WatchdogState for send_zero in (False, True)
              for resumed in (False, True)}
"""Every decision, built once (they are frozen): ``evaluate`` returns one of them."""
