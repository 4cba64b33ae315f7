"""bag_player as ros2 run starts it: timing, /clock, --topics, --remap, --start-offset, --loop."""
from pathlib import Path
import sys
import time

from geometry_msgs.msg import PoseStamped
from harness import wait_for
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_probe import Probe
from rosgraph_msgs.msg import Clock
from ruamel.yaml import YAML
from std_msgs.msg import String

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'core'))
from ppts_teleop.core import bag_io  # noqa: E402, I100

from test_bag_io import pose_bytes, string_bytes  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

T0 = 5_000_000_000          # bag start (ns)
RELIABLE = QoSProfile(depth=1000)
CLOCK_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
PLAY = ['--wait-for-subscribers', '15', '--delay', '0.5']


def make_bag(path, storage='mcap', seconds=2.0, **split):
    """/p/pose at 50 Hz (header stamp = bag time) and /p/chat at 10 Hz; return the messages."""
    written = []
    with bag_io.BagWriter(path, storage, **split) as writer:
        writer.add_topic('/p/pose', 'geometry_msgs/msg/PoseStamped', [bag_io.make_qos(depth=10)])
        writer.add_topic('/p/chat', 'std_msgs/msg/String', [bag_io.make_qos(depth=10)])
        for k in range(int(seconds * 50)):
            t = T0 + k * 20_000_000
            writer.write('/p/pose', t, pose_bytes(t, float(k)))
            written.append(('/p/pose', t))
            if k % 5 == 0:
                writer.write('/p/chat', t + 1_000_000, string_bytes(f'c{k}'))
                written.append(('/p/chat', t + 1_000_000))
    return written


def raw_subscribe(probe, topic, msg_type):
    """Collect ``(arrival monotonic s, bytes as received)`` on ``topic`` (reliable, deep)."""
    bucket = []
    probe.node.create_subscription(msg_type, topic,
                                   lambda data: bucket.append((time.monotonic(), data)),
                                   RELIABLE, raw=True)
    return bucket


def sent_times(probe, topic, msg_type, qos):
    """Collect ``(source timestamp s, message)``: when the publisher wrote each (its clock)."""
    bucket = []
    probe.node.create_subscription(
        msg_type, topic, lambda msg, info: bucket.append((info['source_timestamp'] * 1e-9, msg)),
        qos)
    return bucket


def same_payload(received, original):
    """Whether ``received`` is ``original`` byte for byte, up to DDS trailing alignment padding."""
    pad = received[len(original):]
    return received[:len(original)] == original and len(pad) < 4 and not pad.strip(b'\0')


def stamp_ns(msg):
    """Header stamp of a received PoseStamped (ns)."""
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_plays_everything_identically_with_clock_at_rate(start, tmp_path):
    bag = tmp_path / 'b'
    make_bag(bag, 'sqlite3', max_bag_duration=700_000_000)
    with bag_io.BagReader(bag) as reader:
        assert len(reader.files) == 3
        originals = {topic: [m.data for m in reader.messages([topic])]
                     for topic in ('/p/pose', '/p/chat')}
    with Probe('player_probe') as probe:
        raw_poses = raw_subscribe(probe, '/p/pose', PoseStamped)
        chats = raw_subscribe(probe, '/p/chat', String)
        clock = sent_times(probe, '/clock', Clock, CLOCK_QOS)
        written = sent_times(probe, '/p/pose', PoseStamped, RELIABLE)
        launched = time.time()
        player = start('bag_player', [bag, '--rate', '2.0', '--clock', '50', *PLAY])
        assert player.wait(60) == 0, player.output()
        wait_for(lambda: len(raw_poses) >= 100 and len(chats) >= 20 and len(written) >= 100,
                 5.0)
        out = player.output()
    assert 'counts match the metadata' in out and 'Playback finished: 120 messages' in out
    assert '/p/pose: 100' in out and '/p/chat: 20' in out
    # Identical bytes, in order.
    for received, topic in ((raw_poses, '/p/pose'), (chats, '/p/chat')):
        assert len(received) == len(originals[topic])
        assert all(same_payload(data, original)
                   for (_, data), original in zip(received, originals[topic]))
    # Timing, as the mechanism guarantees it (how late a message comes depends on the load, a
    # benchmark figure): never faster than --rate. The player starts its playback clock after
    # --delay (0.5 s) from its launch, and writes a message of bag time t (or /clock value t)
    # no sooner than (t - T0) / rate after that; DDS source timestamps are the player's
    # system-clock write times (1 ms for the slew of that clock against its monotonic one).
    assert len(written) == 100
    for bucket, bag_s in ((written, [stamp_ns(m) * 1e-9 for _, m in written]),
                          (clock, [m.clock.sec + m.clock.nanosec * 1e-9 for _, m in clock])):
        early = launched + 0.5 + (np.array(bag_s) - T0 / 1e9) / 2.0 - \
            np.array([t for t, _ in bucket])
        assert early.size > 0 and early.max() <= 1e-3, early.max()
    values = np.array([m.clock.sec + m.clock.nanosec * 1e-9 for _, m in clock])
    # /clock: spans the bag, never goes back (best-effort: some ticks may be lost).
    assert values.min() == pytest.approx(T0 / 1e9, abs=0.05)
    assert values.max() == pytest.approx(T0 / 1e9 + 1.98, abs=0.03)
    assert np.all(np.diff(values) >= 0)


def test_topics_remap_and_start_offset(start, tmp_path):
    bag = tmp_path / 'b'
    written = make_bag(bag, 'mcap')
    expected = [t for topic, t in written if topic == '/p/pose' and t >= T0 + 1_000_000_000]
    with Probe('player_probe') as probe:
        remapped = probe.subscribe('/q/pose', PoseStamped, qos=RELIABLE)
        original = probe.subscribe('/p/pose', PoseStamped, qos=RELIABLE)
        chats = probe.subscribe('/p/chat', String, qos=RELIABLE)
        player = start('bag_player', [bag, '--topics', '/p/pose', '--remap',
                                      '/p/pose:=/q/pose', '--start-offset', '1.0',
                                      '--rate', '4', *PLAY])
        assert player.wait(60) == 0, player.output()
        wait_for(lambda: len(remapped) >= len(expected), 5.0)
    assert [stamp_ns(m) for _, m in remapped] == expected
    assert original == [] and chats == []
    assert '/p/pose -> /q/pose: 50' in player.output()


def test_loop_repeats_until_ctrl_c(start, tmp_path):
    bag = tmp_path / 'b'
    make_bag(bag, 'mcap', seconds=0.5)
    with Probe('player_probe') as probe:
        poses = probe.subscribe('/p/pose', PoseStamped, qos=RELIABLE)
        player = start('bag_player', [bag, '--loop', '--rate', '2', *PLAY])
        assert wait_for(lambda: len(poses) >= 60, 30.0), player.output()
        assert player.interrupt() == 0
    stamps = [stamp_ns(m) for _, m in poses]
    assert stamps[:25] == [T0 + k * 20_000_000 for k in range(25)]
    assert stamps[25:50] == stamps[:25]
    assert 'Playback interrupted' in player.log_path.read_text()


def _missing_metadata(tmp_path):
    (tmp_path / 'empty').mkdir()
    return tmp_path / 'empty', 'has no metadata.yaml'


def _corrupt(tmp_path):
    make_bag(tmp_path / 'b', 'mcap', seconds=0.5)
    file = tmp_path / 'b' / 'b_0.mcap'
    file.write_bytes(file.read_bytes()[:200])
    return tmp_path / 'b', 'b_0.mcap: cannot open the bag'


def _count_mismatch(tmp_path):
    make_bag(tmp_path / 'b', 'sqlite3', seconds=0.5)
    path = tmp_path / 'b' / 'metadata.yaml'
    meta = YAML(typ='safe').load(path.read_text())
    meta['rosbag2_bagfile_information']['topics_with_message_count'][0]['message_count'] += 3
    with path.open('w') as stream:
        YAML(typ='safe').dump(meta, stream)
    return tmp_path / 'b', 'announces 28 messages on /p/pose, the bag holds 25'


def _ros1(tmp_path):
    (tmp_path / 'old.bag').write_bytes(b'#ROSBAG V2.0\n' + bytes(64))
    return tmp_path / 'old.bag', 'a ROS 1 bag'


def _empty_file(tmp_path):
    (tmp_path / 'e.mcap').write_bytes(b'')
    return tmp_path / 'e.mcap', 'the file is empty'


def _nothing_installed(tmp_path):
    make_bag(tmp_path / 'b', 'mcap', seconds=0.5)
    path = tmp_path / 'b' / 'metadata.yaml'
    path.write_text(path.read_text().replace('std_msgs/msg/String', 'std_msgs/msg/NoSuch')
                    .replace('geometry_msgs/msg/PoseStamped', 'geometry_msgs/msg/NoSuch'))
    return tmp_path / 'b', 'nothing to play'


@pytest.mark.parametrize('case', [_missing_metadata, _corrupt, _count_mismatch, _ros1,
                                  _empty_file, _nothing_installed])
def test_unusable_bag_exits_nonzero_with_its_reason(start, tmp_path, case):
    path, reason = case(tmp_path)
    player = start('bag_player', [path])
    assert player.wait(30) == 1
    out = player.output()
    assert '[ERROR]' in out and reason in out and str(path) in out
    assert 'Traceback' not in out


def test_skips_uninstalled_types_plays_legacy_names_and_single_files(start, tmp_path):
    bag = tmp_path / 'b'
    written = make_bag(bag, 'sqlite3', seconds=0.5)
    path = bag / 'metadata.yaml'
    # One topic of a type not installed here, the other under its legacy name pkg/Type.
    path.write_text(path.read_text().replace('std_msgs/msg/String', 'std_msgs/msg/NoSuchType')
                    .replace('geometry_msgs/msg/PoseStamped', 'geometry_msgs/PoseStamped'))
    single = tmp_path / 'single'
    make_bag(single, 'mcap', seconds=0.5)
    poses_sent = [t for topic, t in written if topic == '/p/pose']
    for source in (bag, single / 'single_0.mcap'):
        with Probe('player_probe') as probe:
            poses = probe.subscribe('/p/pose', PoseStamped, qos=RELIABLE)
            player = start('bag_player', [source, '--rate', '4', *PLAY])
            assert player.wait(60) == 0, player.output()
            wait_for(lambda: len(poses) >= len(poses_sent), 5.0)
        assert [stamp_ns(m) for _, m in poses] == poses_sent
        out = player.output()
        if source == bag:
            assert "[WARN] Ignoring a topic '/p/chat', reason: has unknown message type " \
                "'std_msgs/msg/NoSuchType'." in out
            assert 'Playback finished: 25 messages' in out
        else:
            assert 'Playback finished: 30 messages' in out


def test_ctrl_c_while_rclpy_starts_ends_with_0_and_no_traceback(tmp_path, monkeypatch, capsys):
    """SIGINT during rclpy.init (a slow start on a busy machine): exit 0, the bag closed."""
    import rclpy
    from ppts_teleop.nodes import bag_player

    path = tmp_path / 'b'
    make_bag(path)
    closed = []
    real_open = bag_player.open_checked

    def open_checked(folder):
        bag = real_open(folder)
        close = bag.close
        bag.close = lambda: (closed.append(True), close())
        return bag

    def interrupted_init(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(bag_player, 'open_checked', open_checked)
    monkeypatch.setattr(rclpy, 'init', interrupted_init)
    with pytest.raises(SystemExit) as ended:
        bag_player.main(['bag_player', str(path)])
    assert ended.value.code == 0 and closed == [True]
    assert 'Traceback' not in capsys.readouterr().err
