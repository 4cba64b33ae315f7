"""
``ros2 bag reindex``: write ``metadata.yaml`` for a bag folder from its storage files.

Also finishes a recording that was killed before it closed (SIGKILL, power loss): its last
split is still in the writer's working folder ``<bag>/<name>_<k>/``. A cut MCAP file is
rewritten from every complete record it holds (:mod:`~ppts_teleop.core.bags.recover`); an
sqlite3 file holds what was committed. Both then move next to the other splits.
"""
import os
from pathlib import Path
import re
import shutil
from typing import Any, Dict, List, Union

from ppts_teleop.core.bags.errors import CorruptBag, MissingMetadata
from ppts_teleop.core.bags.metadata import (FileEntry, metadata_dict, METADATA_VERSION,
                                            TopicEntry, write_metadata)
from ppts_teleop.core.bags.msgtypes import jazzy_typestore, normalize_type_name
from ppts_teleop.core.bags.qos import qos_from_yaml
from ppts_teleop.core.bags.reader import STORAGES
from ppts_teleop.core.bags.recover import scan_mcap

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg

__all__ = ['reindex', 'recover_splits']

_SUFFIXES = {suffix: storage for storage, suffix in STORAGES.items()}
_SPLIT = re.compile(r'_(\d+)$')


def _split_index(path):
    match = _SPLIT.search(path.name.split('.')[0])
    return int(match[1]) if match else -1


def _type_hash(store, msgtype, msgdef):
    """RIHS01 hash of ``msgtype``, from the Jazzy types or the bag's own definition; or ''."""
    try:
        if msgtype not in store.fielddefs:
            store.register(get_types_from_msg(msgdef, msgtype))
        return store.hash_rihs01(msgtype)
    except Exception:  # a definition rosbags cannot parse: the hash stays unknown
        return ''


def _rewrite_mcap(cut, target):
    """Write the complete records of the cut MCAP file ``cut`` as a closed MCAP ``target``."""
    scan = scan_mcap(cut)
    store = jazzy_typestore()
    work = target.parent / f'.{target.stem}.recovering'
    shutil.rmtree(work, ignore_errors=True)
    writer = Writer(work, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections = {}
    for cid, (topic, sid, encoding, meta) in sorted(scan.channels.items()):
        name, _, text = scan.schemas.get(sid, ('', '', ''))
        msgtype = normalize_type_name(name)
        rihs01 = _type_hash(store, msgtype, text) or 'RIHS01_' + '0' * 64
        connections[cid] = writer.add_connection(
            topic, msgtype, msgdef=text, rihs01=rihs01, serialization_format=encoding,
            offered_qos_profiles=qos_from_yaml(meta.get('offered_qos_profiles', '')))
    for stamp, cid, data in scan.messages:
        if cid in connections:
            writer.write(connections[cid], stamp, data)
    writer.close()
    (work / f'{work.name}.mcap').replace(target)
    shutil.rmtree(work)
    return len(scan.messages)


def recover_splits(folder: Union[str, 'os.PathLike[str]']) -> List[str]:
    """Move splits left open in ``<folder>/<name>_<k>/`` next to the others; return their names."""
    folder = Path(folder)
    moved = []
    for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
        if not _SPLIT.search(sub.name):
            continue
        produced = False
        for suffix in STORAGES.values():
            file = sub / f'{sub.name}{suffix}'
            if not file.is_file() or file.stat().st_size == 0:
                continue
            target = folder / file.name
            if suffix == '.mcap':
                _rewrite_mcap(file, target)
            else:
                file.replace(target)
            moved.append(target.name)
            produced = True
        if produced or not any(p.stat().st_size for p in sub.iterdir()):
            shutil.rmtree(sub)
    return moved


def _describe(file, store):
    """Topics (name -> dict) and the FileEntry of one storage file."""
    try:
        with Reader(file) as reader:
            topics = {}
            for topic, info in reader.topics.items():
                conn = info.connections[0]
                msgtype = normalize_type_name(info.msgtype or conn.msgtype)
                topics[topic] = {
                    'msgtype': msgtype, 'count': info.msgcount,
                    'qos': tuple(getattr(conn.ext, 'offered_qos_profiles', ()) or ()),
                    'format': getattr(conn.ext, 'serialization_format', 'cdr'),
                    'hash': conn.digest or _type_hash(store, msgtype, conn.msgdef.data)}
            count = reader.message_count
            first = reader.start_time if count else 0
            last = reader.end_time - 1 if count else 0
    except Exception as exc:  # back ends raise their own types
        raise CorruptBag(f'{file}: cannot read the storage file: {exc}') from None
    return topics, FileEntry(file.name, first, last, count)


def reindex(folder: Union[str, 'os.PathLike[str]'],
            version: int = METADATA_VERSION) -> Dict[str, Any]:
    """Write ``folder/metadata.yaml`` from the storage files found there; return the mapping."""
    folder = Path(folder)
    if not folder.is_dir():
        raise MissingMetadata(f'{folder}: no such bag folder')
    recover_splits(folder)
    files = sorted((p for p in folder.iterdir() if p.suffix in _SUFFIXES and p.is_file()),
                   key=lambda p: (_split_index(p), p.name))
    if not files:
        raise MissingMetadata(f'{folder}: no .mcap or .db3 storage file to index')
    kinds = {_SUFFIXES[p.suffix] for p in files}
    if len(kinds) > 1:
        raise CorruptBag(f'{folder}: storage files of several kinds {sorted(kinds)}')
    store = jazzy_typestore()
    topics: Dict[str, Dict[str, Any]] = {}
    entries = []
    for file in files:
        found, entry = _describe(file, store)
        entries.append(entry)
        for name, item in found.items():
            if name in topics:
                topics[name]['count'] += item['count']
            else:
                topics[name] = item
    listed = [TopicEntry(name, t['msgtype'], t['count'], t['qos'], t['hash'], t['format'])
              for name, t in topics.items()]
    info = metadata_dict(kinds.pop(), listed, entries, version)
    write_metadata(folder, info)
    return info
