"""Playback timing and topic selection (ppts_teleop.core.bags.playback), no ROS."""
from ppts_teleop.core.bags.playback import (playback_end_ns, PlaybackClock, progress_line,
                                            select_topics)

import pytest

S = 1_000_000_000


def test_clock_maps_bag_time_at_rate_and_stays_continuous_on_rate_change():
    clock = PlaybackClock(10 * S, wall=100.0, rate=2.0)
    assert clock.now(101.0) == 12 * S
    assert clock.wall_time(14 * S) == pytest.approx(102.0)
    assert clock.set_rate(0.5, wall=101.0)
    assert clock.now(101.0) == 12 * S            # no jump at the change
    assert clock.now(103.0) == 13 * S
    assert not clock.set_rate(0.0, wall=103.0) and clock.rate == 0.5


def test_pause_freezes_bag_time_and_resume_goes_on_from_there():
    clock = PlaybackClock(0, wall=0.0, paused=True)
    assert clock.now(5.0) == 0 and clock.wall_time(S) == float('inf')
    clock.resume(wall=5.0)
    assert clock.now(6.0) == S
    clock.pause(wall=6.5)
    assert clock.now(60.0) == 1.5 * S
    clock.jump(2 * S, wall=61.0)                 # "play next" while paused
    clock.resume(wall=62.0)
    assert clock.now(62.5) == 2.5 * S
    clock.jump(S, wall=63.0)                     # never backwards
    assert clock.now(63.0) >= 2.5 * S


def test_topic_selection_as_ros2_bag_play():
    topics = ['/a', '/b/x', '/b/y', '/clock']
    assert select_topics(topics) == sorted(topics)
    assert select_topics(topics, only=['/a', '/zzz']) == ['/a']
    assert select_topics(topics, regex='^/b/') == ['/b/x', '/b/y']
    assert select_topics(topics, only=['/a'], regex='y$') == ['/a', '/b/y']
    assert select_topics(topics, exclude=['/a'], exclude_regex='x$') == ['/b/y', '/clock']
    # With --clock the player publishes /clock itself: a recorded one is not played.
    assert select_topics(topics, clock_published=True) == ['/a', '/b/x', '/b/y']


def test_playback_end_is_the_later_of_duration_and_until():
    assert playback_end_ns(10 * S) is None
    assert playback_end_ns(10 * S, duration_s=2.5) == 12.5 * S
    assert playback_end_ns(10 * S, until_ns=11 * S) == 11 * S
    assert playback_end_ns(10 * S, duration_s=2.0, until_ns=11 * S) == 12 * S
    assert playback_end_ns(10 * S, duration_s=-1.0, until_ns=-1) is None


def test_progress_line():
    line = progress_line(12 * S, 10 * S, 20 * S, 1.5, paused=True)
    assert line == '[PAUSED]  Bag Time 12.000000  Duration 2.000000/10.000000  Rate 1.50'
    assert progress_line(10 * S, 10 * S, 20 * S, 1.0, False).startswith('[RUNNING]')
