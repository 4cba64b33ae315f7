"""Bag reading, checking and writing (ppts_teleop.core.bag_io) on tiny bags made here."""
from pathlib import Path

from ppts_teleop.core import bag_io
from ppts_teleop.core.bag_io import (BagError, BagReader, BagWriter, CorruptBag, CountMismatch,
                                     MissingMetadata, UnknownMessageType)
from ppts_teleop.core.errors import DomainError

import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from ruamel.yaml import YAML

STORE = bag_io.jazzy_typestore()
POSE = 'geometry_msgs/msg/PoseStamped'
STRING = 'std_msgs/msg/String'


def pose_bytes(stamp_ns, x):
    """Return a serialized PoseStamped whose header stamp is ``stamp_ns``."""
    cls = STORE.types[POSE]
    sec, nsec = divmod(stamp_ns, 10**9)
    msg = cls(header=STORE.types['std_msgs/msg/Header'](
        stamp=STORE.types['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec), frame_id='f'),
        pose=STORE.types['geometry_msgs/msg/Pose'](
            position=STORE.types['geometry_msgs/msg/Point'](x=x, y=0.0, z=0.0),
            orientation=STORE.types['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0,
                                                                    w=1.0)))
    return bytes(STORE.serialize_cdr(msg, POSE))


def string_bytes(text):
    """Return a serialized std_msgs/String."""
    return bytes(STORE.serialize_cdr(STORE.types[STRING](data=text), STRING))


def make_bag(path, storage='mcap', n=30, **options):
    """Bag with /pose (every message, 10 ms apart) and /chat (every third one); return messages."""
    written = []
    with BagWriter(path, storage, **options) as writer:
        writer.add_topic('/pose', POSE, [bag_io.make_qos('best_effort', depth=5)])
        writer.add_topic('/chat', STRING, [bag_io.make_qos('reliable', 'transient_local', 1)])
        for i in range(n):
            t = 1_000_000_000 + i * 10_000_000
            topic, data = ('/chat', string_bytes(f'm{i}')) if i % 3 == 0 else \
                ('/pose', pose_bytes(t, float(i)))
            writer.write(topic, t, data)
            written.append((topic, t, data))
    return written


def metadata(path):
    """Return the parsed metadata.yaml of a bag folder."""
    return YAML(typ='safe').load((Path(path) / 'metadata.yaml').read_text())


def rewrite_metadata(path, edit):
    """Apply ``edit(info)`` to the bag's metadata.yaml."""
    meta = metadata(path)
    edit(meta['rosbag2_bagfile_information'])
    with (Path(path) / 'metadata.yaml').open('w') as stream:
        YAML(typ='safe').dump(meta, stream)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_round_trip_keeps_topics_types_order_bytes_and_qos(tmp_path, storage):
    bag = tmp_path / 'b'
    written = make_bag(bag, storage)
    assert sorted(p.name for p in bag.iterdir()) == \
        ['b_0' + bag_io.STORAGES[storage], 'metadata.yaml']
    with BagReader(bag) as reader:
        assert reader.storage == storage
        assert {t: i.msgtype for t, i in reader.topics.items()} == {'/pose': POSE,
                                                                    '/chat': STRING}
        assert reader.topics['/pose'].count == 20 and reader.topics['/chat'].count == 10
        assert reader.topics['/pose'].qos[0].reliability.name == 'BEST_EFFORT'
        assert reader.topics['/pose'].qos[0].depth == 5
        assert reader.topics['/chat'].qos[0].durability.name == 'TRANSIENT_LOCAL'
        summary = reader.validate()
        assert summary.counts == {'/pose': 20, '/chat': 10}
        assert (summary.first_ns, summary.last_ns) == (written[0][1], written[-1][1])
        assert reader.start_ns == written[0][1] and reader.end_ns == written[-1][1]
        read = [(m.topic, m.timestamp, m.data) for m in reader.messages()]
        assert read == written
        only = list(reader.messages(['/chat'], start_ns=written[10][1]))
        assert [m.timestamp for m in only] == [t for top, t, _ in written[10:] if top == '/chat']


def test_metadata_is_what_rosbag2_jazzy_writes(tmp_path):
    make_bag(tmp_path / 'b')
    info = metadata(tmp_path / 'b')['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['message_count'] == 30 and info['relative_file_paths'] == ['b_0.mcap']
    assert info['duration']['nanoseconds'] == 29 * 10_000_000
    topic = info['topics_with_message_count'][0]['topic_metadata']
    # rosbag2 Jazzy (version 9) decodes offered_qos_profiles as a sequence of policy names.
    assert [q['reliability'] for q in topic['offered_qos_profiles']] == ['best_effort']
    assert topic['type_description_hash'].startswith('RIHS01_')
    assert info['files'][0]['message_count'] == 30


def test_qos_yaml_round_trip():
    profiles = (bag_io.make_qos('best_effort', 'volatile', 7),
                bag_io.make_qos('reliable', 'transient_local', 1, deadline=(1, 5)))
    assert bag_io.qos_from_yaml(bag_io.qos_to_yaml(profiles)) == profiles
    assert bag_io.qos_to_yaml(()) == ''
    with pytest.raises(ValueError, match='unknown QosReliability'):
        bag_io.make_qos('sometimes')


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_split_by_duration_reads_across_files(tmp_path, storage):
    bag = tmp_path / 'split'
    written = make_bag(bag, storage, n=30, max_bag_duration=100_000_000)
    info = metadata(bag)['rosbag2_bagfile_information']
    assert len(info['relative_file_paths']) == 3
    assert [f['message_count'] for f in info['files']] == [10, 10, 10]
    with BagReader(bag) as reader:
        assert len(reader.files) == 3
        assert reader.validate().counts == {'/pose': 20, '/chat': 10}
        assert [(m.topic, m.timestamp, m.data) for m in reader.messages()] == written


def test_split_files_overlapping_in_time_are_merged_in_time_order(tmp_path):
    bag = tmp_path / 'overlap'
    stamps = [0, 20, 40, 10, 30, 50]
    data = string_bytes('x' * 10)
    with BagWriter(bag, 'mcap', max_bag_size=3 * len(data)) as writer:
        writer.add_topic('/s', STRING)
        for t in stamps:
            writer.write('/s', t, data)
    assert len(metadata(bag)['rosbag2_bagfile_information']['files']) == 2
    with BagReader(bag) as reader:
        assert [m.timestamp for m in reader.messages()] == sorted(stamps)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_single_storage_file_opens_without_metadata(tmp_path, storage):
    make_bag(tmp_path / 'b', storage)
    file = tmp_path / 'b' / f'b_0{bag_io.STORAGES[storage]}'
    with BagReader(file) as reader:
        assert reader.validate().counts == {'/pose': 20, '/chat': 10}


def test_reads_bags_written_by_plain_rosbags_version_8(tmp_path):
    with Writer(tmp_path / 'v8', version=8, storage_plugin=StoragePlugin.SQLITE3) as writer:
        conn = writer.add_connection('/chat', STRING, typestore=STORE)
        for i in range(5):
            writer.write(conn, 100 + i, string_bytes(str(i)))
    with BagReader(tmp_path / 'v8') as reader:
        assert reader.validate().counts == {'/chat': 5}
        assert [m.timestamp for m in reader.messages()] == [100, 101, 102, 103, 104]


def test_missing_metadata_names_the_folder(tmp_path):
    (tmp_path / 'nobag').mkdir()
    with pytest.raises(MissingMetadata, match=r'nobag: not a bag folder, it has no metadata'):
        BagReader(tmp_path / 'nobag')
    with pytest.raises(MissingMetadata, match='nothere: no such bag'):
        BagReader(tmp_path / 'nothere')
    assert issubclass(MissingMetadata, BagError) and issubclass(BagError, DomainError)
    assert issubclass(BagError, ValueError)


def test_unknown_message_type_names_topic_and_type(tmp_path):
    make_bag(tmp_path / 'b')

    def rename(info):
        info['topics_with_message_count'][1]['topic_metadata']['type'] = 'nope_msgs/msg/Nope'
    rewrite_metadata(tmp_path / 'b', rename)
    with pytest.raises(UnknownMessageType, match=r'b: topic /chat has unknown message type '
                                                 r"'nope_msgs/msg/Nope'"):
        BagReader(tmp_path / 'b')
    make_bag(tmp_path / 'c')
    with pytest.raises(UnknownMessageType, match='unknown message type'):
        BagReader(tmp_path / 'c', is_known=lambda msgtype: msgtype != STRING)


def test_malformed_type_is_refused_by_reader_and_writer(tmp_path):
    make_bag(tmp_path / 'b')

    def rename(info):
        info['topics_with_message_count'][0]['topic_metadata']['type'] = 'not a type'
    rewrite_metadata(tmp_path / 'b', rename)
    with pytest.raises(UnknownMessageType, match="malformed message type 'not a type'"):
        BagReader(tmp_path / 'b')
    with BagWriter(tmp_path / 'w') as writer:
        with pytest.raises(UnknownMessageType, match='malformed'):
            writer.add_topic('/x', 'std_msgs/String')
        with pytest.raises(UnknownMessageType, match='no definition of message type'):
            writer.add_topic('/x', 'nope_msgs/msg/Nope')


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_empty_storage_file_is_reported(tmp_path, storage):
    make_bag(tmp_path / 'b', storage)
    file = tmp_path / 'b' / f'b_0{bag_io.STORAGES[storage]}'
    file.write_bytes(b'')
    with pytest.raises(CorruptBag, match=f'{file.name}: the storage file is empty'):
        BagReader(tmp_path / 'b')
    with pytest.raises(CorruptBag, match='the file is empty'):
        BagReader(file)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_truncated_or_garbage_storage_file_is_corrupt(tmp_path, storage):
    make_bag(tmp_path / 'b', storage, n=300)
    file = tmp_path / 'b' / f'b_0{bag_io.STORAGES[storage]}'
    raw = file.read_bytes()
    file.write_bytes(raw[:len(raw) // 2] if storage == 'mcap' else b'garbage' * 100)
    with pytest.raises(CorruptBag, match=file.name):
        with BagReader(tmp_path / 'b') as reader:
            reader.validate()


def test_garbage_metadata_is_corrupt(tmp_path):
    make_bag(tmp_path / 'b')
    (tmp_path / 'b' / 'metadata.yaml').write_text('rosbag2_bagfile_information: [1, 2\n')
    with pytest.raises(CorruptBag, match='metadata.yaml: cannot open the bag'):
        BagReader(tmp_path / 'b')


def test_count_mismatch_names_topic_and_numbers(tmp_path):
    make_bag(tmp_path / 'b')

    def inflate(info):
        info['topics_with_message_count'][0]['message_count'] = 21
    rewrite_metadata(tmp_path / 'b', inflate)
    with BagReader(tmp_path / 'b') as reader:
        with pytest.raises(CountMismatch,
                           match='announces 21 messages on /pose, the bag holds 20'):
            reader.validate()

    make_bag(tmp_path / 'c', 'sqlite3')

    def total(info):
        info['message_count'] = 31
    rewrite_metadata(tmp_path / 'c', total)
    with BagReader(tmp_path / 'c') as reader:
        with pytest.raises(CountMismatch, match='announces 31 messages in all, the bag holds 30'):
            reader.validate()


def test_writer_refuses_existing_folder_and_undeclared_topic(tmp_path):
    (tmp_path / 'exists').mkdir()
    with pytest.raises(BagError, match='exists already'):
        BagWriter(tmp_path / 'exists')
    with pytest.raises(ValueError, match='storage must be one of'):
        BagWriter(tmp_path / 'x', storage='rosbag1')
    with BagWriter(tmp_path / 'w') as writer:
        with pytest.raises(BagError, match='topic /undeclared was not declared'):
            writer.write('/undeclared', 0, b'')
    with BagReader(tmp_path / 'w') as reader:
        assert reader.validate().total == 0 and reader.topics == {}


def test_bag_is_closed_and_valid_when_the_block_raises(tmp_path):
    with pytest.raises(RuntimeError):
        with BagWriter(tmp_path / 'w', 'sqlite3') as writer:
            writer.add_topic('/chat', STRING)
            for i in range(4):
                writer.write('/chat', i, string_bytes(str(i)))
            raise RuntimeError('boom')
    with BagReader(tmp_path / 'w') as reader:
        assert reader.validate().counts == {'/chat': 4}


def test_register_msg_type_from_msg_files(tmp_path):
    share = tmp_path / 'share'
    (share / 'demo_msgs' / 'msg').mkdir(parents=True)
    (share / 'demo_msgs' / 'msg' / 'Inner.msg').write_text('float64 value\n')
    (share / 'demo_msgs' / 'msg' / 'Outer.msg').write_text(
        'std_msgs/Header header\nInner[] items\nstring name\n')
    store = bag_io.jazzy_typestore()
    assert not bag_io.register_msg_type(store, 'demo_msgs/msg/Missing', [share])
    assert bag_io.register_msg_type(store, 'demo_msgs/msg/Outer', [share])
    assert 'demo_msgs/msg/Inner' in store.fielddefs
    with BagWriter(tmp_path / 'b', typestore=store) as writer:
        writer.add_topic('/outer', 'demo_msgs/msg/Outer')
        msg = store.types['demo_msgs/msg/Outer'](
            header=STORE.types['std_msgs/msg/Header'](
                stamp=STORE.types['builtin_interfaces/msg/Time'](sec=1, nanosec=2),
                frame_id='x'),
            items=[store.types['demo_msgs/msg/Inner'](value=2.5)], name='n')
        writer.write('/outer', 5, bytes(store.serialize_cdr(msg, 'demo_msgs/msg/Outer')))
    # The bag carries the definition, so it is readable where the type is not installed.
    with BagReader(tmp_path / 'b') as reader:
        (only,) = list(reader.messages())
        assert store.deserialize_cdr(only.data, only.msgtype).items[0].value == 2.5
