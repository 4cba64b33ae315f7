"""
metadata.yaml decoded by rosbag2 Jazzy's rules (``rosbag2_storage/yaml.hpp``, ``qos.cpp``).

The decoder below is written from the field list of those files: what each metadata version
requires, and that ``offered_qos_profiles`` is a YAML string for versions 4 to 8 (policies as
rmw enum integers) and a YAML sequence from version 9 (policies as names); a string in a
version 9 file is a decoding error there, as is a missing required field.
"""
from pathlib import Path

from ppts_teleop.core import bags

import pytest
from ruamel.yaml import YAML

from test_bag_io import make_bag

HISTORY = {'system_default', 'keep_last', 'keep_all', 'unknown'}
RELIABILITY = {'system_default', 'reliable', 'best_effort', 'unknown', 'best_available'}
DURABILITY = {'system_default', 'transient_local', 'volatile', 'unknown', 'best_available'}
LIVELINESS = {'system_default', 'automatic', 'manual_by_topic', 'unknown', 'best_available'}
SHIPPED = Path(__file__).resolve().parents[2] / 'bags'


class Rejected(Exception):
    """rosbag2 would fail to decode this metadata."""


def need(node, key, kind):
    """``node[key]`` must exist and be of ``kind`` (yaml-cpp ``as<T>()`` throws otherwise)."""
    if not isinstance(node, dict) or key not in node:
        raise Rejected(f'missing {key}')
    value = node[key]
    if kind is int and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
        raise Rejected(f'{key} is not an unsigned integer: {value!r}')
    if kind is not int and not isinstance(value, kind):
        raise Rejected(f'{key} is not {kind}: {value!r}')
    return value


def decode_time(node, key):
    """``rmw_time_t``: ``sec`` and ``nsec`` (uint64)."""
    value = need(node, key, dict)
    return need(value, 'sec', int), need(value, 'nsec', int)


def decode_qos(item):
    """One ``rclcpp::QoS``: integer policies (version <= 8 form) or names (version 9 form)."""
    if not isinstance(item, dict):
        raise Rejected('a QoS profile is not a map')
    numeric = isinstance(item.get('history'), int) and 0 <= item['history'] <= 3
    for key, names in (('history', HISTORY), ('reliability', RELIABILITY),
                       ('durability', DURABILITY), ('liveliness', LIVELINESS)):
        value = need(item, key, int if numeric else str)
        if not numeric and value not in names:
            raise Rejected(f'{key} {value!r} is not a policy name')
    need(item, 'depth', int)
    for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        decode_time(item, key)
    need(item, 'avoid_ros_namespace_conventions', bool)
    return numeric


def decode_qos_vector(node, version):
    """``offered_qos_profiles`` of ``version``; returns the decoded profiles' forms."""
    if version >= 9:
        if not isinstance(node, list):
            raise Rejected('offered_qos_profiles is not a sequence (version 9)')
        items = node
    else:
        if not isinstance(node, str):
            raise Rejected('offered_qos_profiles is not a string (version < 9)')
        items = YAML(typ='safe').load(node) if node else []
        if not isinstance(items, list):
            raise Rejected('offered_qos_profiles string does not hold a sequence')
    return [decode_qos(item) for item in items]


def decode_metadata(text):
    """Decode a metadata.yaml as rosbag2 Jazzy does; return (version, decoded topics)."""
    root = YAML(typ='safe').load(text)
    info = need(root, 'rosbag2_bagfile_information', dict)
    version = need(info, 'version', int)
    need(info, 'storage_identifier', str)
    need(need(info, 'duration', dict), 'nanoseconds', int)
    need(need(info, 'starting_time', dict), 'nanoseconds_since_epoch', int)
    need(info, 'message_count', int)
    topics = []
    for entry in need(info, 'topics_with_message_count', list):
        meta = need(entry, 'topic_metadata', dict)
        topic = {key: need(meta, key, str) for key in ('name', 'type', 'serialization_format')}
        topic['count'] = need(entry, 'message_count', int)
        if version >= 4:
            topic['qos_numeric'] = decode_qos_vector(meta.get('offered_qos_profiles'), version) \
                if 'offered_qos_profiles' in meta else need(meta, 'offered_qos_profiles', str)
        if version >= 7:
            topic['hash'] = need(meta, 'type_description_hash', str)
        topics.append(topic)
    for path in need(info, 'relative_file_paths', list):
        if not isinstance(path, str):
            raise Rejected('relative_file_paths holds a non-string')
    if version >= 3:
        need(info, 'compression_format', str)
        need(info, 'compression_mode', str)
    if version >= 5:
        for entry in need(info, 'files', list):
            need(entry, 'path', str)
            need(need(entry, 'starting_time', dict), 'nanoseconds_since_epoch', int)
            need(need(entry, 'duration', dict), 'nanoseconds', int)
            need(entry, 'message_count', int)
    if version >= 6:
        if 'custom_data' not in info:
            raise Rejected('missing custom_data')
        custom = info['custom_data']
        if custom is not None and not (isinstance(custom, dict) and all(
                isinstance(v, str) for v in custom.values())):
            raise Rejected('custom_data is not a map of strings')
    if version >= 8:
        need(info, 'ros_distro', str)
    return version, topics


def test_decoder_rejects_the_string_form_in_version_9():
    text = ('rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n'
            '  duration: {nanoseconds: 0}\n  starting_time: {nanoseconds_since_epoch: 0}\n'
            '  message_count: 0\n  topics_with_message_count:\n  - message_count: 0\n'
            '    topic_metadata: {name: /a, type: std_msgs/msg/String, '
            'serialization_format: cdr, offered_qos_profiles: "", type_description_hash: ""}\n'
            '  relative_file_paths: []\n  compression_format: ""\n  compression_mode: ""\n'
            '  files: []\n  custom_data: ~\n  ros_distro: jazzy\n')
    with pytest.raises(Rejected, match='not a sequence'):
        decode_metadata(text)
    good = text.replace('offered_qos_profiles: ""', 'offered_qos_profiles: []')
    assert decode_metadata(good)[0] == 9
    with pytest.raises(Rejected, match='missing ros_distro'):
        decode_metadata(good.replace('  ros_distro: jazzy\n', ''))
    assert decode_metadata(good.replace('version: 9', 'version: 7').replace(
        'offered_qos_profiles: []', 'offered_qos_profiles: ""'))[0] == 7


@pytest.mark.parametrize('version', list(bags.VERSIONS))
@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_written_metadata_decodes_by_rosbag2_rules(tmp_path, version, storage):
    written = make_bag(tmp_path / 'b', storage, version=version)
    text = (tmp_path / 'b' / 'metadata.yaml').read_text()
    got_version, topics = decode_metadata(text)
    assert got_version == version
    assert [(t['name'], t['type'], t['count']) for t in topics] == [
        ('/pose', 'geometry_msgs/msg/PoseStamped', 20), ('/chat', 'std_msgs/msg/String', 10)]
    # One profile per topic, in the form of its version: integers before 9, names from 9.
    assert all(t['qos_numeric'] == [version < 9] for t in topics)
    if version >= 7:
        assert all(t['hash'].startswith('RIHS01_') for t in topics)
    with bags.BagReader(tmp_path / 'b') as reader:
        assert reader.topics['/pose'].qos[0].reliability.name == 'BEST_EFFORT'
        assert reader.topics['/chat'].qos[0].durability.name == 'TRANSIENT_LOCAL'
        assert [(m.topic, m.timestamp, m.data) for m in reader.messages()] == written


def test_topic_without_profiles_is_an_empty_sequence_in_version_9(tmp_path):
    with bags.BagWriter(tmp_path / 'b') as writer:
        writer.add_topic('/a', 'std_msgs/msg/String')
    info = YAML(typ='safe').load((tmp_path / 'b' / 'metadata.yaml').read_text())
    meta = info['rosbag2_bagfile_information']['topics_with_message_count'][0]
    assert meta['topic_metadata']['offered_qos_profiles'] == []
    decode_metadata((tmp_path / 'b' / 'metadata.yaml').read_text())


def shipped_bag_folders():
    """Every bag folder shipped in bags/ (operator bags and graph references)."""
    return sorted(p.parent for p in SHIPPED.glob('**/metadata.yaml'))


@pytest.mark.parametrize('folder', shipped_bag_folders(),
                         ids=lambda p: str(p.relative_to(SHIPPED)))
def test_shipped_bags_decode_as_version_9(folder):
    version, topics = decode_metadata((folder / 'metadata.yaml').read_text())
    assert version == 9 and topics
    assert all(t['qos_numeric'] == [False] for t in topics)


def test_upgrade_rewrites_only_the_metadata(tmp_path):
    written = make_bag(tmp_path / 'b', version=8)
    file = tmp_path / 'b' / 'b_0.mcap'
    before = file.read_bytes()
    bags.upgrade_metadata(tmp_path / 'b')
    assert file.read_bytes() == before
    assert decode_metadata((tmp_path / 'b' / 'metadata.yaml').read_text())[0] == 9
    with bags.BagReader(tmp_path / 'b') as reader:
        reader.validate()
        assert [(m.topic, m.timestamp, m.data) for m in reader.messages()] == written
