"""
Playback timing and selection for a bag player (no ROS): what rosbag2's player decides.

:class:`PlaybackClock` maps bag time (ns) to a monotonic wall clock (s) at a rate that can
change, with pause / resume and "play next" (the jump of rosbag2's keyboard controls). It is
re-anchored at every change so that bag time stays continuous.
"""
import re
from typing import Iterable, List, Optional

__all__ = ['PlaybackClock', 'select_topics', 'playback_end_ns', 'progress_line',
           'RATE_STEP', 'MIN_RATE']

#: Rate change of one up/down key press (rosbag2: +/- 0.1).
RATE_STEP = 0.1
#: Smallest rate the keys set.
MIN_RATE = 0.1


class PlaybackClock:
    """
    Bag time ``bag(wall) = bag_a + (wall - wall_a) * rate`` while running, frozen while paused.

    ``wall`` is a monotonic time (s); bag times are ns.
    """

    def __init__(self, start_ns: int, wall: float, rate: float = 1.0, paused: bool = False):
        if not rate > 0.0:
            raise ValueError(f'rate must be > 0, got {rate}')
        self.rate = float(rate)
        self.paused = bool(paused)
        self._bag_a = int(start_ns)
        self._wall_a = float(wall)

    def now(self, wall: float) -> int:
        """Bag time (ns) at monotonic time ``wall`` (s)."""
        if self.paused:
            return self._bag_a
        return self._bag_a + int((wall - self._wall_a) * self.rate * 1e9)

    def wall_time(self, bag_ns: int) -> float:
        """Monotonic time (s) at which ``bag_ns`` is due; +inf while paused."""
        if self.paused:
            return float('inf')
        return self._wall_a + (bag_ns - self._bag_a) / 1e9 / self.rate

    def _anchor(self, wall: float) -> None:
        self._bag_a, self._wall_a = self.now(wall), float(wall)

    def set_rate(self, rate: float, wall: float) -> bool:
        """Change the rate from ``wall`` on (bag time stays continuous); False if invalid."""
        if not rate > 0.0:
            return False
        self._anchor(wall)
        self.rate = float(rate)
        return True

    def pause(self, wall: float) -> None:
        """Freeze bag time at ``wall``."""
        if not self.paused:
            self._anchor(wall)
            self.paused = True

    def resume(self, wall: float) -> None:
        """Let bag time run again from where it was frozen."""
        if self.paused:
            self._wall_a = float(wall)
            self.paused = False

    def jump(self, bag_ns: int, wall: float) -> None:
        """Set bag time to ``bag_ns`` at ``wall`` (after "play next" while paused)."""
        self._bag_a, self._wall_a = max(self.now(wall), int(bag_ns)), float(wall)


def select_topics(topics: Iterable[str], only: Optional[Iterable[str]] = None,
                  exclude: Iterable[str] = (), exclude_regex: str = '', regex: str = '',
                  clock_published: bool = False) -> List[str]:
    """
    Topics of a bag to play, as ``ros2 bag play`` selects them (sorted).

    ``only`` (``--topics``, None: all), ``regex`` (``-e``, also selects), ``exclude``
    (``--exclude-topics``) and ``exclude_regex`` (``-x``). With ``clock_published``
    (``--clock``) a recorded ``/clock`` is not played: the player publishes its own.
    """
    chosen = set(topics) if only is None and not regex else set()
    if only is not None:
        chosen |= set(topics) & set(only)
    if regex:
        pattern = re.compile(regex)
        chosen |= {t for t in topics if pattern.search(t)}
    chosen -= set(exclude)
    if exclude_regex:
        pattern = re.compile(exclude_regex)
        chosen = {t for t in chosen if not pattern.search(t)}
    if clock_published:
        chosen.discard('/clock')
    return sorted(chosen)


def playback_end_ns(start_ns: int, duration_s: Optional[float] = -1.0,
                    until_ns: Optional[int] = -1) -> Optional[int]:
    """
    Bag time (ns) where playback stops, or None: the later of both limits when given.

    ``duration_s`` (``--playback-duration``) counts from ``start_ns``; ``until_ns``
    (``--playback-until-*``) is absolute. Negative values disable a limit.
    """
    ends = []
    if duration_s is not None and duration_s >= 0:
        ends.append(int(start_ns) + int(round(duration_s * 1e9)))
    if until_ns is not None and until_ns >= 0:
        ends.append(int(until_ns))
    return max(ends) if ends else None


def progress_line(bag_ns: int, start_ns: int, end_ns: int, rate: float, paused: bool) -> str:
    """One status line as rosbag2's player prints it on a terminal."""
    state = 'PAUSED' if paused else 'RUNNING'
    elapsed = max(0, bag_ns - start_ns) / 1e9
    total = max(0, end_ns - start_ns) / 1e9
    return (f'[{state}]  Bag Time {bag_ns / 1e9:.6f}  Duration {elapsed:.6f}/{total:.6f}'
            f'  Rate {rate:.2f}')
