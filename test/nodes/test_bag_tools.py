"""recorder controls and the bag tools through real DDS: SIGKILL + bag_reindex, pause, info."""
import time

from harness import wait_for, wait_on_disk

from ppts_teleop.core.bags import BagReader

import pytest
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from ros_probe import Probe
from std_msgs.msg import String
from std_srvs.srv import Trigger

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RELIABLE = QoSProfile(depth=1000)


def recorded_texts(bag, topic):
    """Return the std_msgs/String texts recorded on ``topic``, in bag order."""
    with BagReader(bag) as reader:
        reader.validate()
        return [deserialize_message(m.data, String).data for m in reader.messages([topic])]


def start_recording(start, probe, bag, extra=()):
    """Start a recorder of /k/chat; return it and a matched publisher on it."""
    pub = probe.publisher('/k/chat', String, qos=RELIABLE)
    rec = start('recorder', ['--topics', '/k/chat', '-o', bag, *extra])
    assert rec.wait_output("Subscribed to topic '/k/chat'", 30.0), rec.output()
    assert wait_for(lambda: pub.get_subscription_count() > 0, 20.0)
    return rec, pub


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_sigkilled_recording_is_kept_up_to_the_kill_after_reindex(start, tmp_path, storage):
    bag = tmp_path / 'killed'
    with Probe('kill_probe') as probe:
        rec, pub = start_recording(start, probe, bag, ['-s', storage])
        for k in range(100):
            pub.publish(String(data=f'm{k}'))
            time.sleep(0.01)
        # until the recorder has flushed them all (it flushes every 0.25 s), then the kill
        assert wait_on_disk(bag, '/k/chat', 100) == 100
        rec.proc.kill()
        rec.proc.wait(10)
    assert not (bag / 'metadata.yaml').exists()
    info = start('bag_info', [bag])
    assert info.wait(30) == 1
    assert 'no metadata.yaml' in info.output() and 'bag_reindex' in info.output()
    assert 'Traceback' not in info.output()
    reindex = start('bag_reindex', [bag])
    assert reindex.wait(30) == 0, reindex.output()
    assert 'Wrote' in reindex.output() and '100 messages' in reindex.output()
    assert recorded_texts(bag, '/k/chat') == [f'm{k}' for k in range(100)]
    info = start('bag_info', [bag])
    assert info.wait(30) == 0, info.output()
    assert 'Topic information: Topic: /k/chat | Type: std_msgs/msg/String | Count: 100 | ' \
        'Serialization Format: cdr' in info.output()


def test_start_paused_records_only_after_resume(start, tmp_path):
    bag = tmp_path / 'paused'
    with Probe('pause_probe') as probe:
        rec, pub = start_recording(start, probe, bag, ['--start-paused', '--node-name', 'rec'])
        assert 'paused, listening' in rec.output()
        for k in range(20):
            pub.publish(String(data=f'early{k}'))
            time.sleep(0.01)
        time.sleep(0.5)
        client = probe.node.create_client(Trigger, '/rec/resume')
        assert client.wait_for_service(timeout_sec=20.0)
        future = client.call_async(Trigger.Request())
        assert wait_for(future.done, 20.0) and future.result().success
        assert rec.wait_output('Recording resumed.', 10.0)
        for k in range(30):
            pub.publish(String(data=f'late{k}'))
            time.sleep(0.01)
        assert wait_on_disk(bag, '/k/chat', 30) >= 30
        assert rec.interrupt(20.0) == 0
    assert recorded_texts(bag, '/k/chat') == [f'late{k}' for k in range(30)]
