"""log_throttle: one warning per period from the nodes' per-message paths, decided before rclpy."""
from geometry_msgs.msg import PoseStamped
from ppts_teleop.nodes.log_throttle import LogThrottle
import pytest


class _Clock:
    """A steady clock the test sets."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_one_line_per_period_on_its_clock():
    """The first line is due, then none until a period has passed since it; counts the rest."""
    clock = _Clock()
    throttle = LogThrottle(1.0, clock=clock)
    seen = []
    for now in (100.0, 100.2, 100.999, 101.0, 101.5, 102.2, 102.2):
        clock.now = now
        seen.append(throttle.due())
    assert seen == [True, False, False, True, False, True, False]
    assert throttle.suppressed == 1


def test_period_must_be_positive():
    with pytest.raises(ValueError):
        LogThrottle(0.0)


class _Logger:
    """Counts the remote's warnings (the rclpy logger's own throttle is not asked)."""

    def __init__(self):
        self.lines = []

    def warn(self, message, **kwargs):
        assert not kwargs, kwargs
        self.lines.append(message)

    def info(self, message, **kwargs):
        pass


@pytest.mark.ros
def test_a_burst_of_repeated_poses_makes_one_warning(remote):
    """Thirty poses repeating one stamp: all dropped and counted, one line logged (same second)."""
    logger = _Logger()
    remote.get_logger = lambda: logger
    remote._log_dropped = LogThrottle(1.0, clock=_Clock())   # a burst: the clock stands
    msg = PoseStamped()
    msg.header.stamp = remote.get_clock().now().to_msg()
    for _ in range(31):
        remote.on_pose(msg, remote._now())
    assert remote.loop.stats.duplicates == 30
    assert len(logger.lines) == 1 and 'repeats the newest one' in logger.lines[0]
    assert remote._log_dropped.suppressed == 29
