"""
``metadata.yaml`` of a rosbag2 bag folder, written by the rules of rosbag2 Jazzy.

rosbag2 (``rosbag2_storage/yaml.hpp``) reads versions up to 9 and needs, per version: always
``version``, ``storage_identifier``, ``duration``, ``starting_time``, ``message_count``,
``topics_with_message_count`` and ``relative_file_paths``; from 3 the compression fields,
from 4 ``offered_qos_profiles`` (a string before 9, a sequence from 9, see
:mod:`~ppts_teleop.core.bags.qos`), from 5 ``files``, from 6 ``custom_data``, from 7
``type_description_hash``, from 8 ``ros_distro``.
"""
from dataclasses import dataclass
from io import StringIO
import os
from pathlib import Path
from typing import Any, Dict, Optional, Sequence, Union

from ppts_teleop.core.bags.qos import encode_qos, qos_from_yaml

from ruamel.yaml import YAML

__all__ = ['METADATA_VERSION', 'VERSIONS', 'TopicEntry', 'FileEntry', 'metadata_dict',
           'write_metadata', 'load_metadata', 'upgrade_metadata']

#: rosbag2 metadata version written (ROS 2 Jazzy).
METADATA_VERSION = 9
#: Versions this package writes (the ones rosbag2 Jazzy reads with QoS profiles).
VERSIONS = range(4, 10)


@dataclass(frozen=True)
class TopicEntry:
    """A topic as the metadata lists it: QoS profiles are rosbags ``Qos``."""

    name: str
    msgtype: str
    count: int
    qos: tuple = ()
    rihs01: str = ''
    serialization_format: str = 'cdr'


@dataclass(frozen=True)
class FileEntry:
    """One storage file of the bag: name, first and last timestamp (ns), message count."""

    path: str
    first_ns: int
    last_ns: int
    count: int


def metadata_dict(storage: str, topics: Sequence[TopicEntry], files: Sequence[FileEntry],
                  version: int = METADATA_VERSION, compression_format: str = '',
                  compression_mode: str = '', custom_data: Optional[Dict[str, Any]] = None,
                  ros_distro: str = 'jazzy') -> Dict[str, Any]:
    """
    Build the ``rosbag2_bagfile_information`` mapping of metadata ``version`` (4 to 9).

    ``topics`` are :class:`TopicEntry`, ``files`` :class:`FileEntry` in split order.
    """
    if version not in VERSIONS:
        raise ValueError(f'metadata version must be 4 to 9, got {version}')
    used = [f for f in files if f.count]
    start = min((f.first_ns for f in used), default=0)
    end = max((f.last_ns for f in used), default=0)
    topic_list = []
    for topic in topics:
        meta = {'name': topic.name, 'type': topic.msgtype,
                'serialization_format': topic.serialization_format,
                'offered_qos_profiles': encode_qos(topic.qos, version)}
        if version >= 7:
            meta['type_description_hash'] = topic.rihs01
        topic_list.append({'topic_metadata': meta, 'message_count': topic.count})
    info = {
        'version': version,
        'storage_identifier': storage,
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(f.count for f in files),
        'topics_with_message_count': topic_list,
        'compression_format': compression_format,
        'compression_mode': compression_mode,
        'relative_file_paths': [f.path for f in files],
    }
    if version >= 5:
        info['files'] = [{'path': f.path,
                          'starting_time': {'nanoseconds_since_epoch': f.first_ns if f.count
                                            else 0},
                          'duration': {'nanoseconds': f.last_ns - f.first_ns if f.count else 0},
                          'message_count': f.count} for f in files]
    if version >= 6:
        info['custom_data'] = dict(custom_data) if custom_data else None
    if version >= 8:
        info['ros_distro'] = ros_distro
    return info


def write_metadata(folder: Union[str, 'os.PathLike[str]'], info: Dict[str, Any]) -> None:
    """Write ``info`` as ``folder/metadata.yaml`` (atomically: a temporary file, then rename)."""
    yaml = YAML(typ='safe')
    yaml.default_flow_style = False
    stream = StringIO()
    yaml.dump({'rosbag2_bagfile_information': info}, stream)
    folder = Path(folder)
    tmp = folder / 'metadata.yaml.tmp'
    tmp.write_text(stream.getvalue(), 'utf8')
    tmp.replace(folder / 'metadata.yaml')


def load_metadata(folder: Union[str, 'os.PathLike[str]']) -> Dict[str, Any]:
    """Load the ``rosbag2_bagfile_information`` mapping of ``folder/metadata.yaml``."""
    return YAML(typ='safe').load((Path(folder) / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']


def upgrade_metadata(folder: Union[str, 'os.PathLike[str]'],
                     version: int = METADATA_VERSION) -> Dict[str, Any]:
    """
    Rewrite ``folder/metadata.yaml`` in ``version`` without touching the storage files.

    Topics, counts, times and files stay; QoS profiles are re-encoded for ``version``.
    """
    info = load_metadata(folder)
    topics = []
    for item in info['topics_with_message_count']:
        meta = item['topic_metadata']
        topics.append(TopicEntry(meta['name'], meta['type'], int(item['message_count']),
                                 qos_from_yaml(meta.get('offered_qos_profiles') or ''),
                                 meta.get('type_description_hash') or '',
                                 meta.get('serialization_format', 'cdr')))
    files = []
    for entry in info.get('files') or []:
        first = int(entry['starting_time']['nanoseconds_since_epoch'])
        files.append(FileEntry(entry['path'], first,
                               first + int(entry['duration']['nanoseconds']),
                               int(entry['message_count'])))
    if not files:
        raise ValueError(f'{folder}: metadata without per-file entries; use bag_reindex')
    new = metadata_dict(info['storage_identifier'], topics, files, version,
                        info.get('compression_format', ''), info.get('compression_mode', ''),
                        info.get('custom_data'), info.get('ros_distro') or 'jazzy')
    write_metadata(folder, new)
    return new
