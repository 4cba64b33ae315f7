"""
Read and check rosbag2 bags: a folder with ``metadata.yaml`` or one ``.mcap`` / ``.db3`` file.

A single storage file without metadata opens from the storage's own summary, as
rosbag2's ``SequentialReader::open`` does. Messages stay serialized (CDR bytes).
"""
from dataclasses import dataclass
import heapq
import os
from pathlib import Path
from typing import (Any, Callable, Dict, Iterable, Iterator, List, Literal, Optional, Tuple,
                    Union)

from ppts_teleop.core.bags.errors import (BagError, CorruptBag, CountMismatch, MissingMetadata,
                                          UnknownMessageType, UnsupportedBag)
from ppts_teleop.core.bags.metadata import load_metadata
from ppts_teleop.core.bags.msgtypes import (is_valid_type_name, jazzy_typestore,
                                            normalize_type_name)

from rosbags.rosbag2 import Reader

__all__ = ['STORAGES', 'BagMessage', 'TopicInfo', 'ReadSummary', 'BagReader']

#: Storage identifiers (``-s``) and their file suffixes.
STORAGES = {'mcap': '.mcap', 'sqlite3': '.db3'}
_ROS1_MAGIC = b'#ROSBAG V'


@dataclass(frozen=True)
class BagMessage:
    """One serialized message: topic, type, timestamp (ns) and CDR bytes."""

    topic: str
    msgtype: str
    timestamp: int
    data: bytes


@dataclass(frozen=True)
class TopicInfo:
    """A topic of a bag: type, message count announced by the metadata, offered QoS profiles."""

    name: str
    msgtype: str
    count: int
    qos: Tuple[Any, ...] = ()
    serialization_format: str = 'cdr'


@dataclass(frozen=True)
class ReadSummary:
    """What a full pass over a bag read: counts per topic, first and last timestamp (ns)."""

    counts: Dict[str, int]
    first_ns: int
    last_ns: int

    @property
    def total(self) -> int:
        """Return the number of messages read."""
        return sum(self.counts.values())


def _serialization(connections: List[Any]) -> str:
    """Return the serialization format of a topic's first connection ('cdr' without one)."""
    return getattr(connections[0].ext, 'serialization_format', 'cdr') if connections else 'cdr'


def _is_ros1(path: Path) -> bool:
    if path.suffix == '.bag':
        return True
    try:
        with path.open('rb') as stream:
            return stream.read(len(_ROS1_MAGIC)) == _ROS1_MAGIC
    except OSError:
        return False


class BagReader:
    """
    Open a bag (a folder with ``metadata.yaml``, or one ``.mcap`` / ``.db3`` file).

    ``is_known(msgtype) -> bool`` decides which message types are usable (default: known to the
    Jazzy typestore, or defined inside the bag). A topic of an unusable type raises
    :class:`UnknownMessageType`, or with ``skip_unknown`` is left out and listed in
    :attr:`skipped` (topic -> reason), as rosbag2's player does. Legacy ``pkg/Type`` names are
    read as ``pkg/msg/Type``. Use as a context manager; raises :class:`BagError` subclasses
    naming the file and the problem.
    """

    def __init__(self, path: Union[str, 'os.PathLike[str]'],
                 is_known: Optional[Callable[[str], bool]] = None, skip_unknown: bool = False):
        self.path = Path(path)
        self._reader: Optional[Reader] = None
        self.topics: Dict[str, TopicInfo] = {}
        self.skipped: Dict[str, str] = {}
        self.storage = ''
        self.files: List[str] = []
        self.start_ns = 0
        self.end_ns = 0
        self.metadata_count = 0
        self.compression = ('', '')
        self.ros_distro = ''
        self.listed: List[TopicInfo] = []
        self.summary: Optional[ReadSummary] = None
        self._skip_unknown = skip_unknown
        self._skipped_counts: Dict[str, int] = {}
        self._open(is_known)

    def _open(self, is_known):
        path = self.path
        if not path.exists():
            raise MissingMetadata(f'{path}: no such bag (folder or .mcap/.db3 file)')
        if path.is_file() and _is_ros1(path):
            raise UnsupportedBag(f'{path}: a ROS 1 bag; convert it first (rosbags-convert)')
        if path.is_dir() and not (path / 'metadata.yaml').is_file():
            raise MissingMetadata(f'{path}: not a bag folder, it has no metadata.yaml '
                                  f'(bag_reindex writes one from the storage files)')
        if path.is_file() and path.suffix not in STORAGES.values():
            raise CorruptBag(f'{path}: unknown storage file type {path.suffix!r} '
                             f'(expected .mcap or .db3)')
        if path.is_file() and path.stat().st_size == 0:
            raise CorruptBag(f'{path}: the file is empty')
        if path.is_dir():
            for name in self._listed_files(path):
                file = path / name
                if file.is_file() and file.stat().st_size == 0:
                    raise CorruptBag(f'{file}: the storage file is empty')
        try:
            reader = Reader(path)
            reader.open()
        except Exception as exc:  # storage back ends raise their own types (apsw, struct)
            if 'Serialization format' in str(exc):
                raise UnsupportedBag(f'{path}: {exc} Only cdr is.') from None
            raise CorruptBag(f'{self._culprit(path)}: cannot open the bag: {exc}') from None
        self._reader = reader
        try:
            self._describe(is_known)
        except BaseException:
            self.close()
            raise

    @classmethod
    def _culprit(cls, path):
        """Name the file that fails to open: a storage file of the folder, else its metadata."""
        if not path.is_dir():
            return path
        for name in cls._listed_files(path):
            file = path / name
            if file.suffix not in STORAGES.values() or not file.is_file():
                continue
            try:
                with Reader(file):
                    pass
            except Exception:  # the reason is the one the whole-bag open reported
                return file
        return path / 'metadata.yaml'

    @staticmethod
    def _listed_files(path):
        try:
            return [Path(name).name for name in load_metadata(path)['relative_file_paths']]
        except Exception:  # a broken metadata file is reported by the reader with its reason
            return []

    def _unusable(self, topic, count, reason):
        if not self._skip_unknown:
            raise UnknownMessageType(f'{self.path}: topic {topic} {reason}')
        self.skipped[topic] = reason
        self._skipped_counts[topic] = count

    def _describe(self, is_known: Optional[Callable[[str], bool]]) -> None:
        reader = self._open_reader
        self.storage = 'mcap' if self._storage_files()[0].suffix == '.mcap' else 'sqlite3'
        self.files = [str(file) for file in self._storage_files()]
        self.compression = (reader.compression_format or '', reader.compression_mode or '')
        self.ros_distro = reader.ros_distro or ''
        self.listed = [TopicInfo(topic, normalize_type_name(info.msgtype or '?'), info.msgcount,
                                 (), _serialization(info.connections))
                       for topic, info in reader.topics.items()]
        store = None
        for topic, info in reader.topics.items():
            if info.msgtype is None:
                types = sorted({conn.msgtype for conn in info.connections})
                self._unusable(topic, info.msgcount, f'has several types {types}')
                continue
            msgtype = normalize_type_name(info.msgtype)
            if not is_valid_type_name(msgtype):
                self._unusable(topic, info.msgcount,
                               f'has a malformed message type {info.msgtype!r}')
                continue
            if is_known is not None:
                known = is_known(msgtype)
            else:
                if store is None:
                    store = jazzy_typestore()
                known = msgtype in store.fielddefs or bool(info.msgdef.data)
            if not known:
                self._unusable(topic, info.msgcount,
                               f'has unknown message type {msgtype!r}')
                continue
            qos = ()
            for conn in info.connections:
                qos = tuple(getattr(conn.ext, 'offered_qos_profiles', ()) or ()) or qos
            self.topics[topic] = TopicInfo(topic, msgtype, info.msgcount, qos)
        self.metadata_count = reader.message_count
        self.start_ns = reader.start_time if reader.message_count else 0
        self.end_ns = reader.end_time - 1 if reader.message_count else 0

    @property
    def _open_reader(self) -> Reader:
        if self._reader is None:
            raise BagError(f'{self.path}: the bag is closed')
        return self._reader

    def _storage_files(self) -> List[Path]:
        storage: Any = self._open_reader.storage        # one file or a split (.storages)
        subs = getattr(storage, 'storages', None)
        if subs is None:
            return [Path(storage.path)]
        return [Path(sub.path) for sub in subs] or [self.path]

    def _storages(self) -> List[Any]:
        storage = self._open_reader.storage
        return getattr(storage, 'storages', None) or [storage]

    @property
    def duration_ns(self) -> int:
        """Time from the first to the last message (ns), from the metadata."""
        return max(0, self.end_ns - self.start_ns)

    def messages(self, topics: Optional[Iterable[str]] = None,
                 start_ns: Optional[int] = None) -> Iterator[BagMessage]:
        """
        Yield messages of ``topics`` (all usable when None) from ``start_ns`` on, in order.

        Split files are merged by timestamp (ties keep file order, then order within the file).
        """
        wanted = set(self.topics) if topics is None else set(topics) & set(self.topics)
        compressed = self._open_reader.compression_mode == 'message'
        sources = []
        for storage in self._storages():
            conns = [conn for conn in storage.connections if conn.topic in wanted]
            if conns:
                sources.append(self._read_storage(storage, conns, start_ns, compressed,
                                                  self.topics))
        return heapq.merge(*sources, key=lambda msg: msg.timestamp)

    @staticmethod
    def _read_storage(storage, conns, start_ns, compressed, topics):
        decompress = None
        if compressed:
            from rosbags.rosbag2.reader import zstd
            decompress = zstd.decompress
        try:
            for conn, timestamp, data in storage.messages(conns, start_ns, None):
                if decompress is not None:
                    data = decompress(data)
                yield BagMessage(conn.topic, topics[conn.topic].msgtype, int(timestamp),
                                 bytes(data))
        except GeneratorExit:
            raise
        except Exception as exc:  # any back-end failure here means a damaged file
            raise CorruptBag(f'{storage.path}: cannot read messages: '
                             f'{type(exc).__name__}: {exc}') from None

    def validate(self) -> ReadSummary:
        """
        Read every usable message and compare the counts with the metadata; return them.

        Raises :class:`CountMismatch` naming the bag, the topic and both numbers.
        """
        counts = dict.fromkeys(self.topics, 0)
        first = last = None
        for msg in self.messages():
            counts[msg.topic] += 1
            if first is None:
                first = msg.timestamp
            last = msg.timestamp
        where = self.path / 'metadata.yaml' if self.path.is_dir() else self.path
        for topic, info in sorted(self.topics.items()):
            if counts[topic] != info.count:
                raise CountMismatch(f'{where}: the metadata announces {info.count} messages on '
                                    f'{topic}, the bag holds {counts[topic]}')
        total = sum(counts.values()) + sum(self._skipped_counts.values())
        if total != self.metadata_count:
            raise CountMismatch(f'{where}: the metadata announces {self.metadata_count} '
                                f'messages in all, the bag holds {total}')
        self.summary = ReadSummary(counts, first or 0, last or 0)
        return self.summary

    def close(self) -> None:
        """Close the storage files."""
        reader, self._reader = self._reader, None
        if reader is not None and reader.is_open:
            reader.close()

    def __enter__(self) -> 'BagReader':
        return self

    def __exit__(self, *exc: Any) -> Literal[False]:
        self.close()
        return False
