"""What the bag reader accepts and refuses beyond the basics: skips, legacy names, formats."""
from ppts_teleop.core import bags

import pytest

from test_bag_io import make_bag, rewrite_metadata


def edit_topic(info, topic, **fields):
    """Set ``fields`` of ``topic``'s topic_metadata in a metadata mapping."""
    for item in info['topics_with_message_count']:
        if item['topic_metadata']['name'] == topic:
            item['topic_metadata'].update(fields)


def test_unknown_type_is_skipped_on_request_and_the_rest_reads(tmp_path):
    written = make_bag(tmp_path / 'b', 'sqlite3')
    rewrite_metadata(tmp_path / 'b',
                     lambda info: edit_topic(info, '/chat', type='std_msgs/msg/NoSuch'))
    known = set(bags.jazzy_typestore().fielddefs)
    with pytest.raises(bags.UnknownMessageType, match='/chat has unknown message type'):
        bags.BagReader(tmp_path / 'b', is_known=known.__contains__)
    with bags.BagReader(tmp_path / 'b', is_known=known.__contains__,
                        skip_unknown=True) as reader:
        assert list(reader.topics) == ['/pose']
        assert reader.skipped == {'/chat': "has unknown message type 'std_msgs/msg/NoSuch'"}
        assert reader.validate().counts == {'/pose': 20}
        assert [m.timestamp for m in reader.messages()] == \
            [t for topic, t, _ in written if topic == '/pose']


def test_legacy_type_names_read_as_ros2_names(tmp_path):
    make_bag(tmp_path / 'b', 'sqlite3')
    rewrite_metadata(tmp_path / 'b',
                     lambda info: edit_topic(info, '/pose', type='geometry_msgs/PoseStamped'))
    assert bags.normalize_type_name('std_msgs/String') == 'std_msgs/msg/String'
    assert bags.normalize_type_name('std_msgs/msg/String') == 'std_msgs/msg/String'
    with bags.BagReader(tmp_path / 'b') as reader:
        assert reader.topics['/pose'].msgtype == 'geometry_msgs/msg/PoseStamped'
        assert {m.msgtype for m in reader.messages(['/pose'])} == \
            {'geometry_msgs/msg/PoseStamped'}


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_non_cdr_serialization_is_unsupported(tmp_path, storage):
    make_bag(tmp_path / 'b', storage)
    rewrite_metadata(tmp_path / 'b',
                     lambda info: edit_topic(info, '/chat', serialization_format='json'))
    # rosbags (and so this reader) refuses the whole bag, skipping or not.
    for skip in (False, True):
        with pytest.raises(bags.UnsupportedBag, match="format {'json'} is not supported"):
            bags.BagReader(tmp_path / 'b', skip_unknown=skip)


def test_ros1_bag_is_named_as_such(tmp_path):
    file = tmp_path / 'x.bag'
    file.write_bytes(b'#ROSBAG V2.0\n' + bytes(100))
    with pytest.raises(bags.UnsupportedBag, match='ROS 1 bag'):
        bags.BagReader(file)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_single_file_opens_from_its_own_summary(tmp_path, storage):
    written = make_bag(tmp_path / 'b', storage)
    file = tmp_path / 'b' / f'b_0{bags.STORAGES[storage]}'
    (tmp_path / 'b' / 'metadata.yaml').unlink()
    with bags.BagReader(file) as reader:
        assert reader.validate().counts == {'/pose': 20, '/chat': 10}
        assert [(m.topic, m.timestamp, m.data) for m in reader.messages()] == written


def test_compressed_bags_read_back(tmp_path):
    for mode in ('file', 'message'):
        written = make_bag(tmp_path / mode, compression_mode=mode)
        info = bags.metadata.load_metadata(tmp_path / mode)
        assert (info['compression_format'], info['compression_mode']) == ('zstd', mode)
        with bags.BagReader(tmp_path / mode) as reader:
            reader.validate()
            assert [(m.topic, m.timestamp, m.data) for m in reader.messages()] == written
