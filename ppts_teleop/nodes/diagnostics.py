"""
One ``/diagnostics`` helper for every node, in the manner of diagnostic_updater's ``Updater``.

``Updater(node, period)`` publishes, every ``period`` seconds, one DiagnosticStatus per task
added to it (``add(name, fn)``: ``fn(status)`` fills a :class:`Status`), named ``<node>:
<task>``. :class:`FrequencyStatus` is a task that checks the rate of an input (or output) over
a window of updates against the expected [min, max] Hz, from a running count that the caller
keeps (an integer the callback increments, or a counter the core already has): nothing runs
per message beyond that increment. Rate checks carry the hardware_id ``<id>/rates``, so that a
reader of a node's own status (found by its hardware_id) sees it alone.
``Updater(node, period, timer=False)`` has no timer: its owner calls ``update()`` about every
``period`` s (the remote does, at the end of a control period: nodes/remote.py).
"""
from collections import deque
from typing import Any, Callable, Deque, List, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

__all__ = ['FrequencyStatus', 'Status', 'Updater', 'OK', 'WARN', 'ERROR', 'STALE']

OK, WARN, ERROR, STALE = (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR,
                          DiagnosticStatus.STALE)


def _level(level: Any) -> int:
    return level[0] if isinstance(level, bytes) else int(level)


class Status:
    """What one task reports: level, message and key/values (DiagnosticStatusWrapper)."""

    def __init__(self, name: str, hardware_id: str):
        """Start OK with an empty message."""
        self.name = name
        self.hardware_id = hardware_id
        self.level = _level(OK)
        self.message = ''
        self.values: List[Tuple[str, str]] = []

    def summary(self, level: Any, message: str) -> None:
        """Set the level and the message."""
        self.level, self.message = _level(level), message

    def merge_summary(self, level: Any, message: str) -> None:
        """Keep the worse level; join a message of that level to the one held."""
        level = _level(level)
        if level > self.level:
            self.level, self.message = level, message
        elif level == self.level and level != _level(OK) and message:
            self.message = f'{self.message}; {message}' if self.message else message

    def add(self, key: str, value: Any) -> None:
        """Add one key/value (as str)."""
        self.values.append((key, str(value)))

    def message_of(self) -> DiagnosticStatus:
        """Return the DiagnosticStatus message."""
        return DiagnosticStatus(level=bytes([self.level]), name=self.name, message=self.message,
                                hardware_id=self.hardware_id,
                                values=[KeyValue(key=k, value=v) for k, v in self.values])


class FrequencyStatus:
    """
    Rate of a stream over the last ``window`` updates against [min_hz, max_hz] (+- tolerance).

    ``count()`` returns the running count of events; without it, call :meth:`tick` per event.
    No event in the window is an ERROR when min_hz > 0; too low or too high a rate a WARN.
    Until the first event the window is the last update period only, so a stream that starts
    late (a publisher discovered seconds after start-up) is judged on the time it streamed.
    """

    def __init__(self, name: str, min_hz: float, max_hz: float,
                 count: Optional[Callable[[], int]] = None, tolerance: float = 0.1,
                 window: int = 5):
        """Expect ``min_hz`` .. ``max_hz`` (Hz) of the events ``count`` counts."""
        self.name = name
        self.min_hz, self.max_hz = float(min_hz), float(max_hz)
        self.tolerance = float(tolerance)
        self.events = 0
        self._count = count if count is not None else (lambda: self.events)
        self._history: Deque[Tuple[float, int]] = deque(maxlen=int(window) + 1)

    def tick(self) -> None:
        """Count one event (when no ``count`` was given)."""
        self.events += 1

    def rate(self, now: float) -> Tuple[float, int, float]:
        """Record the count at ``now`` (s); return (Hz, events, seconds) over the window."""
        count = int(self._count())
        history = self._history
        history.append((now, count))
        while len(history) > 2 and history[1][1] == 0:
            history.popleft()   # before the first event, the window starts at the last update
        t0, c0 = history[0]     # that saw none (a stream that starts late is not "too low")
        span = now - t0
        events = count - c0
        return (events / span if span > 0.0 else float('nan')), events, span

    def __call__(self, stat: Status, now: float) -> None:
        """Fill ``stat`` with the rate and its verdict (``now`` in s)."""
        hz, events, span = self.rate(now)
        if span <= 0.0:
            stat.summary(OK, 'collecting')
        elif events == 0 and self.min_hz > 0.0:
            stat.summary(ERROR, 'no events recorded')
        elif hz < self.min_hz * (1.0 - self.tolerance):
            stat.summary(WARN, 'frequency too low')
        elif hz > self.max_hz * (1.0 + self.tolerance):
            stat.summary(WARN, 'frequency too high')
        else:
            stat.summary(OK, 'desired frequency met')
        stat.add('events in window', events)
        stat.add('events since startup', int(self._count()))
        stat.add('duration of window (s)', span)
        stat.add('actual frequency (Hz)', hz)
        stat.add('minimum acceptable frequency (Hz)', self.min_hz)
        stat.add('maximum acceptable frequency (Hz)', self.max_hz)


class Updater:
    """Publish every task's status on ``/diagnostics`` each ``period`` s (module docstring)."""

    def __init__(self, node, period: float = 1.0, hardware_id: Optional[str] = None,
                 timer: bool = True):
        """Make the publisher and (``timer``) the timer of ``node``."""
        self.node = node
        self.hardware_id = hardware_id or node.get_name()
        self.tasks: List[Tuple[str, Callable[..., None], str]] = []
        self.publisher = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.timer = node.create_timer(period, self.update) if timer else None

    def add(self, name: str, task: Callable[..., None],
            hardware_id: Optional[str] = None) -> None:
        """Add a task: ``task(status)``, or ``task(status, now)`` for a FrequencyStatus."""
        self.tasks.append((name, task, hardware_id or self.hardware_id))

    def add_frequency(self, frequency: FrequencyStatus) -> FrequencyStatus:
        """Add a :class:`FrequencyStatus` task under its name; return it."""
        self.add(frequency.name, frequency, f'{self.hardware_id}/rates')
        return frequency

    def statuses(self) -> List[Status]:
        """Run every task; return their statuses."""
        now = self.node.get_clock().now().nanoseconds * 1e-9
        out = []
        for name, task, hardware_id in self.tasks:
            stat = Status(f'{self.node.get_name()}: {name}', hardware_id)
            if isinstance(task, FrequencyStatus):
                task(stat, now)
            else:
                task(stat)
            out.append(stat)
        return out

    def update(self) -> None:
        """Publish one DiagnosticArray of all tasks."""
        array = DiagnosticArray(status=[s.message_of() for s in self.statuses()])
        array.header.stamp = self.node.get_clock().now().to_msg()
        self.publisher.publish(array)
