"""
The link's logic, without ROS: items in, the same items out ``delay`` seconds later.

One :class:`RelayLoop` holds the :class:`~ppts_teleop.core.delay_line.DelayLine` shared by all
relayed topics (order kept within and across them), the reset on a jump of the clock (a bag
loop, simulated time set forward: what is held belongs to a time line that is gone), live
link changes (delay, jitter, loss) and the wake-up time of the release timer. The ``relay``
node wires it to serialized topics; the deterministic replay drives it on bag time, so both
run the same code. Times are seconds on one clock.
"""
import dataclasses
from typing import Any, Dict, List, Mapping, Tuple

from ppts_teleop.core.clock_jump import ClockJump
from ppts_teleop.core.delay_line import DelayConfig, DelayLine
from ppts_teleop.core.params.relay import LINK_FIELDS, RelayConfig

__all__ = ['RelayLoop', 'delay_config', 'IDLE_PERIOD']

IDLE_PERIOD = 1.0
"""Release timer period (s) while the line is empty."""


def delay_config(r: RelayConfig) -> DelayConfig:
    """Build the DelayConfig from the relay's config ``r``."""
    return DelayConfig(delay=r.delay, max_items=r.max_queue, jitter=r.jitter, loss=r.loss,
                       seed=r.seed)


class RelayLoop:
    """Delay line of the relay for a :class:`RelayConfig` (module docstring)."""

    def __init__(self, r: RelayConfig):
        """Build the delay line from ``r``."""
        self.line = DelayLine(delay_config(r))
        self.clock = ClockJump()     # core/clock_jump.py
        self.clock_jump_drops = 0    # items held across a jump of the clock, dropped

    @property
    def delay(self) -> float:
        """Return the nominal link delay in seconds."""
        return self.line.config.delay

    def push(self, now: float, item: Any) -> bool:
        """Queue ``item`` arrived at ``now`` (s); True when it became the next to release."""
        line = self.line
        self._rebase(now)
        was_empty = len(line) == 0
        return line.push(now, (now, item)) and was_empty

    def pop_due(self, now: float) -> List[Tuple[float, Any]]:
        """
        Return the (arrival s, item) pairs due at ``now`` (s), in order.

        A jump of the clock (back or forward) empties the line first (:meth:`_rebase`).
        """
        self._rebase(now)
        return self.line.pop_due(now)

    def _rebase(self, now: float) -> None:
        """Drop what is held when the clock jumped (counted: ``clock_jump_drops``)."""
        if self.clock.check(now):
            self.clock_jump_drops += len(self.line)
            self.line.clear()

    @property
    def clock_resets(self) -> int:
        """Return how often the line was emptied by a jump of the clock (back or forward)."""
        return self.clock.back + self.clock.forward

    def wait(self, now: float, tick: float) -> float:
        """Seconds from ``now`` until the next release, at least ``tick`` (idle: IDLE_PERIOD)."""
        due = self.line.next_due()
        return IDLE_PERIOD if due is None else max(tick, due - now)

    def set_link(self, changes: Mapping[str, Any]) -> Dict[str, Any]:
        """Apply new delay, jitter and loss (dict) to the items that arrive from now on."""
        changes = {k: v for k, v in changes.items() if k in LINK_FIELDS}
        if changes:
            self.line.config = dataclasses.replace(self.line.config, **changes)
        return changes
