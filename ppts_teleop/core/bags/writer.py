"""
Write rosbag2 bag folders, split by size or duration like ``ros2 bag record``.

The folder holds ``metadata.yaml`` (:mod:`~ppts_teleop.core.bags.metadata`, version 9 by
default) and one storage file per split, ``<name>_<k>.mcap`` or ``<name>_<k>.db3`` (with
``--compression-mode file``: ``<name>_<k>.<ext>.zstd``). Messages are written as given (CDR
bytes); nothing is decoded.
"""
from dataclasses import dataclass, field
import os
from pathlib import Path
import shutil
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union

from ppts_teleop.core.bags.errors import BagError, UnknownMessageType
from ppts_teleop.core.bags.metadata import (FileEntry, metadata_dict, METADATA_VERSION,
                                            TopicEntry, VERSIONS, write_metadata)
from ppts_teleop.core.bags.msgtypes import is_valid_type_name, jazzy_typestore
from ppts_teleop.core.bags.reader import STORAGES

from rosbags.interfaces import Qos
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

__all__ = ['BagWriter', 'COMPRESSION_MODES']

_PLUGINS = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
#: ``--compression-mode`` values (format: zstd).
COMPRESSION_MODES = ('none', 'file', 'message')


@dataclass
class _Topic:
    name: str
    msgtype: str
    qos: Tuple[Qos, ...]
    msgdef: str
    rihs01: str
    count: int = 0


@dataclass
class _Split:
    name: str
    writer: Writer
    connections: Dict[str, Any] = field(default_factory=dict)
    count: int = 0
    size: int = 0
    first_ns: Optional[int] = None
    last_ns: Optional[int] = None


class BagWriter:
    """
    Write a rosbag2 bag folder, split by size or duration like ``ros2 bag record``.

    ``storage`` is ``'mcap'`` or ``'sqlite3'``; ``max_bag_size`` (bytes of message data) and
    ``max_bag_duration`` (ns) start a new file ``<name>_<k>`` when exceeded (0: never).
    ``compression_mode`` is ``'none'``, ``'file'`` or ``'message'`` (zstd). ``version`` is the
    metadata version (4 to 9). Message definitions come from ``typestore`` (default: Jazzy), or
    are given to :meth:`add_topic`. The folder must not exist. Use as a context manager: the
    bag is closed and valid even when the block raises.
    """

    def __init__(self, path: Union[str, 'os.PathLike[str]'], storage: str = 'mcap',
                 max_bag_size: int = 0, max_bag_duration: int = 0, typestore: Any = None,
                 compression_mode: str = 'none', version: int = METADATA_VERSION):
        if storage not in STORAGES:
            raise ValueError(f'storage must be one of {sorted(STORAGES)}, got {storage!r}')
        if max_bag_size < 0 or max_bag_duration < 0:
            raise ValueError('max_bag_size and max_bag_duration must be >= 0')
        if compression_mode not in COMPRESSION_MODES:
            raise ValueError(f'compression_mode must be one of {COMPRESSION_MODES}, '
                             f'got {compression_mode!r}')
        if version not in VERSIONS:
            raise ValueError(f'metadata version must be 4 to 9, got {version}')
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f'{self.path}: the output folder exists already, not overwriting')
        self.storage = storage
        self.version = version
        self.compression_mode = '' if compression_mode == 'none' else compression_mode
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration = int(max_bag_duration)
        self.typestore = typestore if typestore is not None else jazzy_typestore()
        self.topics: Dict[str, _Topic] = {}
        self.files: List[FileEntry] = []
        self._split: Optional[_Split] = None
        self._closed = False
        self.path.mkdir(parents=True)

    @property
    def counts(self) -> Dict[str, int]:
        """Messages written per topic."""
        return {name: topic.count for name, topic in self.topics.items()}

    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Qos] = (),
                  msgdef: Optional[str] = None, rihs01: Optional[str] = None) -> None:
        """Declare ``topic`` of ``msgtype`` with its offered QoS profiles (rosbags ``Qos``)."""
        if self._closed:
            raise BagError(f'{self.path}: the bag is closed')
        if topic in self.topics:
            if self.topics[topic].msgtype != msgtype:
                raise BagError(f'{self.path}: topic {topic} was declared with type '
                               f'{self.topics[topic].msgtype}, not {msgtype}')
            return
        if not is_valid_type_name(msgtype):
            raise UnknownMessageType(f'{self.path}: malformed message type {msgtype!r} '
                                     f'for {topic}')
        if msgdef is None or rihs01 is None:
            if msgtype not in self.typestore.fielddefs:
                raise UnknownMessageType(f'{self.path}: no definition of message type '
                                         f'{msgtype!r} for {topic}')
            msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
            rihs01 = self.typestore.hash_rihs01(msgtype)
        self.topics[topic] = _Topic(topic, msgtype, tuple(qos), msgdef, rihs01)
        if self._split is not None:
            self._connect(self._split, self.topics[topic])

    def _connect(self, split: _Split, topic: _Topic) -> None:
        split.connections[topic.name] = split.writer.add_connection(
            topic.name, topic.msgtype, msgdef=topic.msgdef, rihs01=topic.rihs01,
            offered_qos_profiles=topic.qos)

    def _open_split(self) -> _Split:
        name = f'{self.path.name}_{len(self.files)}'
        writer = Writer(self.path / name, version=9 if self.version >= 9 else 8,
                        storage_plugin=_PLUGINS[self.storage])
        if self.compression_mode:
            writer.set_compression(CompressionMode[self.compression_mode.upper()],
                                   CompressionFormat.ZSTD)
        writer.open()
        split = _Split(name, writer)
        for topic in self.topics.values():
            self._connect(split, topic)
        self._split = split
        return split

    def _close_split(self):
        split, self._split = self._split, None
        if split is None:
            return
        split.writer.close()
        folder = self.path / split.name
        suffix = STORAGES[self.storage] + ('.zstd' if self.compression_mode == 'file' else '')
        target = self.path / f'{split.name}{suffix}'
        (folder / f'{split.name}{suffix}').replace(target)
        shutil.rmtree(folder)
        first = split.first_ns or 0
        self.files.append(FileEntry(target.name, first, split.last_ns or first, split.count))

    def write(self, topic: str, timestamp: int, data: bytes) -> None:
        """Append the serialized message ``data`` of ``topic`` received at ``timestamp`` (ns)."""
        if self._closed:
            raise BagError(f'{self.path}: the bag is closed')
        if topic not in self.topics:
            raise BagError(f'{self.path}: topic {topic} was not declared')
        timestamp = int(timestamp)
        split = self._split
        if split is not None and split.count and (
                (self.max_bag_size and split.size + len(data) > self.max_bag_size)
                or (self.max_bag_duration and split.first_ns is not None
                    and timestamp - split.first_ns >= self.max_bag_duration)):
            self._close_split()
            split = None
        if split is None:
            split = self._open_split()
        try:
            split.writer.write(split.connections[topic], timestamp, data)
        except WriterError as exc:
            raise BagError(f'{self.path}: cannot write {topic}: {exc}') from None
        split.count += 1
        split.size += len(data)
        if split.first_ns is None:
            split.first_ns = timestamp
        split.last_ns = timestamp
        self.topics[topic].count += 1

    def flush(self) -> None:
        """
        Put what was written so far on disk, readable after a kill (see ``reindex``).

        MCAP: the pending chunk is closed and written; sqlite3: the transaction is committed.
        """
        split = self._split
        if split is None or self._closed:
            return
        storage: Any = split.writer.storage           # the MCAP or sqlite3 back end
        if self.storage == 'mcap':
            if storage.chunk.bio.tell():
                storage.close_chunk()
            storage.bio.flush()
        else:
            storage.conn.commit()

    def close(self) -> Dict[str, int]:
        """Close the storage file and write ``metadata.yaml``; return the counts per topic."""
        if self._closed:
            return self.counts
        if self._split is None:
            self._open_split()
        self._close_split()
        self._closed = True
        topics = [TopicEntry(t.name, t.msgtype, t.count, t.qos, t.rihs01)
                  for t in self.topics.values()]
        fmt = 'zstd' if self.compression_mode else ''
        write_metadata(self.path, metadata_dict(self.storage, topics, self.files, self.version,
                                                fmt, self.compression_mode))
        return self.counts

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc: Any) -> Literal[False]:
        self.close()
        return False
