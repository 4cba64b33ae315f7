"""bag_player on a terminal (a pty): progress line and keyboard controls; neither off one."""
import os
from pathlib import Path
import select
import subprocess
import sys
import time

import harness
from harness import wait_for

from ppts_teleop.core.bags import BagWriter

import pytest
from rclpy.qos import QoSProfile
from ros_probe import Probe
from std_msgs.msg import String

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'core'))
from test_bag_io import string_bytes  # noqa: E402,I100,I202

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RIGHT = b'\x1b[C'


class Terminal:
    """bag_player with stdin and stdout on a pseudo-terminal; collects what it prints."""

    def __init__(self, args):
        self.master, slave = os.openpty()
        env = dict(os.environ, PYTHONUNBUFFERED='1')
        self.proc = subprocess.Popen([str(harness.lib_dir() / 'bag_player'), *map(str, args)],
                                     stdin=slave, stdout=slave, stderr=slave, env=env)
        os.close(slave)
        self.text = ''

    def read(self):
        """Return everything printed so far."""
        while select.select([self.master], [], [], 0.05)[0]:
            try:
                chunk = os.read(self.master, 65536)
            except OSError:
                break
            if not chunk:
                break
            self.text += chunk.decode(errors='replace')
        return self.text

    def press(self, keys):
        """Type ``keys`` on the terminal."""
        os.write(self.master, keys)

    def close(self):
        """Stop the player if it still runs; return its exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(2)
        status = self.proc.wait(20)
        self.read()
        os.close(self.master)
        return status


def chat_bag(path, n=10, period_ns=100_000_000):
    """/k/chat at 10 Hz, texts m0..m{n-1}."""
    with BagWriter(path) as writer:
        writer.add_topic('/k/chat', 'std_msgs/msg/String')
        for k in range(n):
            writer.write('/k/chat', 10**9 + k * period_ns, string_bytes(f'm{k}'))


def test_keyboard_pause_play_next_and_resume_with_progress_line(tmp_path):
    chat_bag(tmp_path / 'b')
    with Probe('terminal_probe') as probe:
        got = probe.subscribe('/k/chat', String, qos=QoSProfile(depth=100))
        term = Terminal([tmp_path / 'b', '--start-paused', '--wait-for-subscribers', '15'])
        try:
            assert wait_for(lambda: '[PAUSED]' in term.read(), 30.0), term.read()
            time.sleep(1.0)
            assert got == []                       # paused: nothing published
            term.press(RIGHT)
            assert wait_for(lambda: len(got) == 1, 10.0)
            term.press(RIGHT)
            assert wait_for(lambda: len(got) == 2, 10.0)
            time.sleep(0.5)
            assert len(got) == 2
            term.press(b' ')                        # resume: the rest plays
            assert wait_for(lambda: term.proc.poll() is not None, 30.0), term.read()
        finally:
            status = term.close()
        assert wait_for(lambda: len(got) == 10, 5.0)
    assert status == 0, term.text
    assert [m.data for _, m in got] == [f'm{k}' for k in range(10)]
    assert '[RUNNING]' in term.text and '\r' in term.text
    assert 'Playback finished: 10 messages' in term.text


def test_no_progress_line_off_a_terminal(start, tmp_path):
    chat_bag(tmp_path / 'b', n=3)
    player = start('bag_player', [tmp_path / 'b'])
    assert player.wait(30) == 0, player.output()
    assert '[RUNNING]' not in player.output() and '[PAUSED]' not in player.output()
