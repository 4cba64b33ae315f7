"""bag_reindex and recovery of killed recordings (ppts_teleop.core.bags.reindex, recover)."""
from pathlib import Path
import shutil

from ppts_teleop.core import bags
from ppts_teleop.core.bags.info import bag_info, format_size
from ppts_teleop.core.bags.recover import scan_mcap
from ppts_teleop.core.bags.reindex import reindex

import pytest

from test_bag_io import make_bag, POSE, pose_bytes, STRING, string_bytes
from test_bag_metadata import decode_metadata


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_reindex_writes_the_metadata_of_a_split_folder_that_has_none(tmp_path, storage):
    written = make_bag(tmp_path / 'b', storage, n=60, max_bag_duration=150_000_000)
    assert len(list((tmp_path / 'b').glob('b_*'))) == 4
    before = bags.metadata.load_metadata(tmp_path / 'b')
    (tmp_path / 'b' / 'metadata.yaml').unlink()
    with pytest.raises(bags.MissingMetadata, match='bag_reindex'):
        bags.BagReader(tmp_path / 'b')
    info = reindex(tmp_path / 'b')
    assert decode_metadata((tmp_path / 'b' / 'metadata.yaml').read_text())[0] == 9
    for key in ('relative_file_paths', 'files', 'message_count', 'duration', 'starting_time',
                'storage_identifier'):
        assert info[key] == before[key], key
    assert by_name(info) == by_name(before)
    with bags.BagReader(tmp_path / 'b') as reader:
        reader.validate()
        assert [(m.topic, m.timestamp, m.data) for m in reader.messages()] == written


def by_name(meta):
    """Topics of a metadata mapping, sorted by name."""
    return sorted(meta['topics_with_message_count'],
                  key=lambda item: item['topic_metadata']['name'])


def killed_copy(tmp_path, storage, flushed, unflushed):
    """Copy of a bag folder taken while the writer is open (as SIGKILL leaves it)."""
    writer = bags.BagWriter(tmp_path / 'rec', storage)
    writer.add_topic('/pose', POSE, [bags.make_qos('best_effort', depth=5)])
    writer.add_topic('/chat', STRING)
    written = []
    for i in range(flushed + unflushed):
        t = 10**9 + i * 10**7
        topic, data = ('/chat', string_bytes(str(i))) if i % 4 == 0 else ('/pose',
                                                                          pose_bytes(t, 1.0))
        writer.write(topic, t, data)
        written.append((topic, t, data))
        if i + 1 == flushed:
            writer.flush()
    shutil.copytree(tmp_path / 'rec', tmp_path / 'killed' / 'rec')
    writer.close()
    return tmp_path / 'killed' / 'rec', written


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_killed_recording_is_readable_up_to_the_last_flush(tmp_path, storage):
    folder, written = killed_copy(tmp_path, storage, flushed=40, unflushed=7)
    assert not (folder / 'metadata.yaml').exists()
    info = reindex(folder)
    assert info['relative_file_paths'] == [f'rec_0{bags.STORAGES[storage]}']
    assert sorted(p.name for p in folder.iterdir()) == \
        ['metadata.yaml', f'rec_0{bags.STORAGES[storage]}']
    with bags.BagReader(folder) as reader:
        reader.validate()
        read = [(m.topic, m.timestamp, m.data) for m in reader.messages()]
        assert reader.topics['/pose'].qos[0].reliability.name == 'BEST_EFFORT'
    assert read == written[:40]


def test_scan_of_a_cut_mcap_keeps_every_complete_message(tmp_path):
    written = make_bag(tmp_path / 'b', n=50)
    file = tmp_path / 'b' / 'b_0.mcap'
    whole = scan_mcap(file)
    assert whole.complete and [(t, d) for t, _, d in whole.messages] == \
        [(t, d) for _, t, d in written]
    data = file.read_bytes()
    for cut in (len(data) // 3, len(data) // 2, len(data) - 40):
        (tmp_path / 'cut.mcap').write_bytes(data[:cut])
        scan = scan_mcap(tmp_path / 'cut.mcap')
        assert not scan.complete
        got = [(t, d) for t, _, d in scan.messages]
        assert got == [(t, d) for _, t, d in written][:len(got)]
    assert len(got) == len(written)      # the cut fell after the last message record


def test_info_prints_what_ros2_bag_info_prints(tmp_path):
    make_bag(tmp_path / 'b', 'sqlite3')
    text = bag_info(tmp_path / 'b')
    lines = text.splitlines()
    assert lines[0] == '' and lines[1] == 'Files:             b_0.db3'
    assert 'Storage id:        sqlite3' in lines and 'ROS Distro:        jazzy' in lines
    assert 'Duration:          0.290000000s' in lines and 'Messages:          30' in lines
    assert any(line.startswith('Start:') and line.endswith('(1.000000000)') for line in lines)
    assert any(line.endswith('(1.290000000)') for line in lines if line.startswith('End:'))
    at = next(i for i, line in enumerate(lines) if line.startswith('Topic information: '))
    rows = {lines[at][len('Topic information: '):], lines[at + 1][19:]}
    assert lines[at + 1].startswith(' ' * 19 + 'Topic: ')
    assert rows == {'Topic: /pose | Type: geometry_msgs/msg/PoseStamped | Count: 20 | '
                    'Serialization Format: cdr',
                    'Topic: /chat | Type: std_msgs/msg/String | Count: 10 | '
                    'Serialization Format: cdr'}
    assert lines[-2:] == ['Service:           0', 'Service information: ']
    size = (tmp_path / 'b' / 'b_0.db3').stat().st_size
    assert f'Bag size:          {format_size(size)}' in lines
    assert [format_size(n) for n in (512, 2048, 5 * 2**20)] == ['512 B', '2.0 KiB', '5.0 MiB']


def test_reindex_refuses_folders_without_storage_files(tmp_path):
    (tmp_path / 'e').mkdir()
    with pytest.raises(bags.MissingMetadata, match='no .mcap or .db3'):
        reindex(tmp_path / 'e')
    with pytest.raises(bags.MissingMetadata, match='no such bag folder'):
        reindex(Path(tmp_path / 'none'))


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_info_of_a_single_storage_file_without_metadata(tmp_path, storage):
    make_bag(tmp_path / 'b', storage)
    file = tmp_path / 'b' / f'b_0{bags.STORAGES[storage]}'
    (tmp_path / 'b' / 'metadata.yaml').unlink()
    lines = bag_info(file).splitlines()
    assert f'Files:             {file.name}' in lines and f'Storage id:        {storage}' in lines
    assert 'Messages:          30' in lines and 'Duration:          0.290000000s' in lines
