"""recorder + bag_player through real DDS: what is recorded plays back identically."""
import time

from geometry_msgs.msg import PoseStamped
from harness import wait_for, wait_on_disk
import numpy as np

from ppts_teleop.core import bag_io
from ppts_teleop.core.bag_io import BagReader

import pytest
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from ros_probe import Probe
from std_msgs.msg import String

from test_bag_player import raw_subscribe, same_payload

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RELIABLE = QoSProfile(depth=1000)
N = 100


def pose(k):
    """Return PoseStamped number ``k`` with a distinct stamp and position."""
    msg = PoseStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1000 + k, 1000 * k
    msg.header.frame_id = 'haptic_left'
    msg.pose.position.x = 0.001 * k
    msg.pose.orientation.w = 1.0
    return msg


def make_pose_bag(path, n=60):
    """Write a 1.2 s bag of /p/pose at 50 Hz starting at t = 100 s; return the bag timestamps."""
    stamps = [100_000_000_000 + k * 20_000_000 for k in range(n)]
    with bag_io.BagWriter(path) as writer:
        writer.add_topic('/p/pose', 'geometry_msgs/msg/PoseStamped')
        for k, t in enumerate(stamps):
            writer.write('/p/pose', t, serialize_message(pose(k)))
    return stamps


def decode(topic, data):
    """Return the message the CDR ``data`` of ``topic`` holds."""
    return deserialize_message(data, String if topic.endswith('chat') else PoseStamped)


def wait_matched(publisher, timeout=20.0):
    """Wait until ``publisher`` has a subscriber (discovery done)."""
    return wait_for(lambda: publisher.get_subscription_count() > 0, timeout)


def record(start, bag, topics, storage, extra=()):
    """Start the recorder on ``topics`` and wait until it subscribed to each of them."""
    rec = start('recorder', [*topics, '-o', bag, '-s', storage, *extra])
    for topic in topics:
        name = topic if topic.startswith('/') else '/' + topic
        assert rec.wait_output(f"Subscribed to topic '{name}'", 30.0), rec.output()
    return rec


def stop(rec):
    """Ctrl-C the recorder; return its output (after checking exit status 0)."""
    status = rec.interrupt(20.0)
    out = rec.log_path.read_text()
    assert status == 0, out
    return out


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_record_then_play_back_identically(start, tmp_path, storage):
    bag = tmp_path / 'rt'
    with Probe('recorder_probe') as probe:
        pub_pose = probe.publisher('rt/pose', PoseStamped, qos=RELIABLE)
        pub_chat = probe.publisher('rt/chat', String, qos=RELIABLE)
        pub_sensor = probe.publisher('rt/sensor', PoseStamped, sensor=True)
        rec = record(start, bag, ['rt/pose', 'rt/chat', '/rt/sensor'], storage)
        assert wait_matched(pub_pose) and wait_matched(pub_chat) and wait_matched(pub_sensor)
        sent = []
        for k in range(N):
            pub_pose.publish(pose(k))
            pub_sensor.publish(pose(k))
            sent.append(('/rt/pose', pose(k)))
            if k % 4 == 0:
                msg = String(data=f'chat {k}')
                pub_chat.publish(msg)
                sent.append(('/rt/chat', msg))
            time.sleep(0.01)
        assert wait_on_disk(bag, '/rt/pose', N) == N and wait_on_disk(bag, '/rt/chat', N // 4)
        out = stop(rec)
    assert f'/rt/pose: {N}' in out and f'/rt/chat: {N // 4}' in out
    with BagReader(bag) as reader:
        summary = reader.validate()
        assert reader.storage == storage
        assert summary.counts['/rt/pose'] == N and summary.counts['/rt/chat'] == N // 4
        # Sensor-data (best effort) publishers are received; counts printed = counts in the bag.
        assert summary.counts['/rt/sensor'] >= 0.8 * N
        assert f"/rt/sensor: {summary.counts['/rt/sensor']}" in out
        assert reader.topics['/rt/sensor'].qos[0].reliability.name == 'BEST_EFFORT'
        assert reader.topics['/rt/pose'].qos[0].reliability.name == 'RELIABLE'
        recorded = [(m.topic, m.data) for m in reader.messages(['/rt/pose', '/rt/chat'])]
        stamps = [m.timestamp for m in reader.messages()]
    # Order is kept per topic (DDS gives no order between two publishers' topics).
    for topic in ('/rt/pose', '/rt/chat'):
        assert [decode(topic, d) for t, d in recorded if t == topic] == \
            [m for t, m in sent if t == topic]
    assert stamps == sorted(stamps)

    with Probe('player_probe') as probe:
        poses = raw_subscribe(probe, '/rt/pose', PoseStamped)
        chats = raw_subscribe(probe, '/rt/chat', String)
        player = start('bag_player', [bag, '--topics', '/rt/pose', '/rt/chat',
                                      '--wait-for-subscribers', '15', '--delay', '0.5'])
        assert player.wait(60) == 0, player.output()
        wait_for(lambda: len(poses) >= N and len(chats) >= N // 4, 5.0)
    # Played back: the recorded bytes, in the recorded order, decoding to what was sent.
    for received, topic in ((poses, '/rt/pose'), (chats, '/rt/chat')):
        originals = [d for t, d in recorded if t == topic]
        assert len(received) == len(originals)
        assert all(same_payload(data, original)
                   for (_, data), original in zip(received, originals))
        assert [decode(topic, data) for _, data in received] == \
            [m for t, m in sent if t == topic]
    assert 'Playback finished: 125 messages' in player.output()


def test_all_picks_up_late_topics_and_rosout(start, tmp_path):
    bag = tmp_path / 'all'
    with Probe('recorder_probe') as probe:
        rec = start('recorder', ['--all', '-o', bag, '--max-bag-duration', '0.2'])
        assert rec.wait_output('listening for topics', 30.0), rec.output()
        late = probe.publisher('late/chat', String, qos=RELIABLE)
        assert rec.wait_output("Subscribed to topic '/late/chat'", 30.0), rec.output()
        assert wait_matched(late)
        for k in range(20):
            late.publish(String(data=str(k)))
            time.sleep(0.03)
        probe.node.get_logger().info('a log line')
        assert wait_on_disk(bag, '/late/chat', 20) == 20
        out = stop(rec)
    assert '/late/chat: 20' in out
    assert "Subscribed to topic '/rosout'" in out
    with BagReader(bag) as reader:
        assert reader.validate().counts['/late/chat'] == 20
        assert '/rosout' in reader.topics
        assert len(reader.files) >= 3      # 0.6 s of messages split every 0.2 s
        assert [deserialize_message(m.data, String).data
                for m in reader.messages(['/late/chat'])] == [str(k) for k in range(20)]


def test_receive_stamps_follow_sim_time_from_the_player(start, tmp_path):
    source = tmp_path / 'source'
    written = make_pose_bag(source)
    bag = tmp_path / 'sim'
    # The recorder is the only subscriber: the player waits for it before playing.
    player = start('bag_player', [source, '--clock', '100', '--delay', '0.5',
                                  '--wait-for-subscribers', '30'])
    rec = start('recorder', ['/p/pose', '-o', bag], params={'use_sim_time': True})
    assert rec.wait_output("Subscribed to topic '/p/pose'", 30.0), rec.output()
    assert player.wait(60) == 0, player.output()
    assert wait_on_disk(bag, '/p/pose', len(written)) == len(written)
    stop(rec)
    with BagReader(bag) as reader:
        recorded = [(m.timestamp, m.data) for m in reader.messages()]
    assert len(recorded) == len(written)
    lag = np.array([t - stamp for (t, _), stamp in zip(recorded, written)]) / 1e9
    # Received at the sim time of the player's /clock: the player announces each message's time
    # just before it (best effort, depth 1: that tick may be lost, then the one before counts,
    # at most one message period, 20 ms, earlier), and its clock never passes the bag's end.
    # (How far a busy recorder's clock runs ahead of its queue depends on the load.)
    assert np.all(lag >= -0.02 - 1e-9), lag.min()
    assert np.all(np.array([t for t, _ in recorded]) <= written[-1])


def test_refuses_existing_output_and_missing_topics(start, tmp_path):
    (tmp_path / 'exists').mkdir()
    rec = start('recorder', ['/x', '-o', tmp_path / 'exists'])
    assert rec.wait(30) == 2
    assert 'exists already' in rec.output()
    rec = start('recorder', ['-o', tmp_path / 'none'])
    assert rec.wait(30) == 2
    assert 'give topics to record' in rec.output()
