"""``ros2 bag info`` for a bag: the same fields and layout as rosbag2 Jazzy prints them."""
import os
from pathlib import Path
import time
from typing import Sequence, Union

from ppts_teleop.core.bags.reader import BagReader, TopicInfo

__all__ = ['format_info', 'bag_info', 'format_size', 'format_stamp']

_INDENT = ' ' * 19
_SERVICE_SUFFIX = '/_service_event'


def format_size(size: float) -> str:
    """File size as rosbag2 prints it: ``512 B``, ``23.4 KiB``, ``1.0 MiB``."""
    units = ['B', 'KiB', 'MiB', 'GiB', 'TiB']
    value, index = float(size), 0
    while value >= 1024 and index < 4:
        value /= 1024
        index += 1
    return f'{value:.0f} {units[index]}' if index == 0 else f'{value:.1f} {units[index]}'


def _seconds(ns):
    sec, frac = divmod(int(ns), 1_000_000_000)
    return f'{sec}.{frac:09d}'


def format_stamp(ns: int) -> str:
    """Format a time point: local date, time with ns, and seconds since epoch in parentheses."""
    sec, frac = divmod(int(ns), 1_000_000_000)
    local = time.localtime(sec)
    day = time.strftime('%b %e %Y', local)
    return f'{day} {time.strftime("%H:%M:%S", local)}.{frac:09d} ({_seconds(ns)})'


def _is_service_event(topic):
    return topic.name.endswith(_SERVICE_SUFFIX) and topic.msgtype.endswith('_Event')


def format_info(files: Sequence[str], size: int, storage: str, ros_distro: str, start_ns: int,
                duration_ns: int, topics: Sequence[TopicInfo]) -> str:
    """Build the text of ``ros2 bag info``; ``topics``: TopicInfo (name, type, count, format)."""
    services = [t for t in topics if _is_service_event(t)]
    plain = [t for t in topics if not _is_service_event(t)]
    lines = ['', 'Files:             ' + (files[0] if files else '')]
    lines += [_INDENT + name for name in files[1:]]
    lines += [f'Bag size:          {format_size(size)}',
              f'Storage id:        {storage}',
              f'ROS Distro:        {ros_distro or "unknown"}',
              f'Duration:          {_seconds(duration_ns)}s',
              f'Start:             {format_stamp(start_ns)}',
              f'End:               {format_stamp(start_ns + duration_ns)}',
              f'Messages:          {sum(t.count for t in plain)}']
    rows = [f'Topic: {t.name} | Type: {t.msgtype} | Count: {t.count} | '
            f'Serialization Format: {t.serialization_format}' for t in plain]
    lines.append('Topic information: ' + (rows[0] if rows else ''))
    lines += [_INDENT + row for row in rows[1:]]
    lines.append(f'Service:           {len(services)}')
    rows = [f'Service: {t.name[:-len(_SERVICE_SUFFIX)]} | Type: {t.msgtype[:-len("_Event")]}'
            f' | Event Count: {t.count} | Serialization Format: {t.serialization_format}'
            for t in services]
    lines.append('Service information: ' + (rows[0] if rows else ''))
    lines += [_INDENT + '  ' + row for row in rows[1:]]
    return '\n'.join(lines) + '\n'


def bag_info(path: Union[str, 'os.PathLike[str]']) -> str:
    """``ros2 bag info`` of the bag at ``path`` (folder or single storage file)."""
    path = Path(path)
    with BagReader(path, is_known=lambda msgtype: True, skip_unknown=True) as reader:
        files = [Path(f) for f in reader.files]
        names = [f.name for f in files]
        size = sum(f.stat().st_size for f in files if f.is_file())
        return format_info(names, size, reader.storage, reader.ros_distro, reader.start_ns,
                           reader.duration_ns, reader.listed)
