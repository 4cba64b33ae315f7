"""
Read what an interrupted MCAP file holds up to where it stops (SIGKILL, power loss).

A recording killed before it closed has no summary, footer or final chunk; every complete
record before the cut is still valid (MCAP spec: records are length-prefixed). :func:`scan_mcap`
walks them, into chunks too, and returns schemas, channels and messages; a cut record ends it.
"""
from dataclasses import dataclass, field
import os
import struct
from typing import Union

__all__ = ['McapScan', 'scan_mcap']

_MAGIC = b'\x89MCAP0\r\n'
_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK = 0x03, 0x04, 0x05, 0x06


@dataclass
class McapScan:
    """Records of an MCAP file: schema id -> (name, encoding, text), channels, messages."""

    schemas: dict = field(default_factory=dict)
    channels: dict = field(default_factory=dict)   # id -> (topic, schema id, encoding, meta)
    messages: list = field(default_factory=list)   # (log time ns, channel id, bytes)
    complete: bool = True


class _Cut(Exception):
    """The data ends inside a record."""


def _string(buf, pos):
    (size,) = struct.unpack_from('<I', buf, pos)
    end = pos + 4 + size
    if end > len(buf):
        raise _Cut
    return bytes(buf[pos + 4:end]).decode(), end


def _records(buf, scan, decompress):
    pos = 0
    while pos < len(buf):
        if pos + 9 > len(buf):
            raise _Cut
        op, size = struct.unpack_from('<BQ', buf, pos)
        body = buf[pos + 9:pos + 9 + size]
        if len(body) < size:
            if op == _CHUNK:
                _partial_chunk(body, scan, decompress)
            raise _Cut
        pos += 9 + size
        if op == _SCHEMA:
            (sid,) = struct.unpack_from('<H', body, 0)
            name, at = _string(body, 2)
            encoding, at = _string(body, at)
            data, _ = _string(body, at)
            scan.schemas[sid] = (name, encoding, data)
        elif op == _CHANNEL:
            cid, sid = struct.unpack_from('<HH', body, 0)
            topic, at = _string(body, 4)
            encoding, at = _string(body, at)
            (meta_size,) = struct.unpack_from('<I', body, at)
            at, end, meta = at + 4, at + 4 + meta_size, {}
            while at < end:
                key, at = _string(body, at)
                meta[key], at = _string(body, at)
            scan.channels[cid] = (topic, sid, encoding, meta)
        elif op == _MESSAGE:
            cid, _, log_time, _ = struct.unpack_from('<HIQQ', body, 0)
            scan.messages.append((log_time, cid, bytes(body[22:])))
        elif op == _CHUNK:
            _, _, raw_size, _ = struct.unpack_from('<QQQI', body, 0)
            compression, at = _string(body, 28)
            (data_size,) = struct.unpack_from('<Q', body, at)
            data = body[at + 8:at + 8 + data_size]
            _records(decompress(compression, bytes(data), raw_size), scan, decompress)


def _partial_chunk(body, scan, decompress):
    """Read the records of a chunk cut short: only an uncompressed one still yields them."""
    compression, at = _string(body, 28)
    if compression == '':
        _records(body[at + 8:], scan, decompress)


def _decompress(compression, data, raw_size):
    if compression == '':
        return data
    if compression == 'zstd':
        from rosbags.rosbag2.reader import zstd
        return zstd.decompress(data)
    if compression == 'lz4':
        import lz4.frame
        return lz4.frame.decompress(data)
    raise ValueError(f'unsupported MCAP chunk compression {compression!r}')


def scan_mcap(path: Union[str, 'os.PathLike[str]']) -> 'McapScan':
    """Scan the MCAP file at ``path`` record by record; ``complete`` is False if it was cut."""
    data = memoryview(open(path, 'rb').read())
    if bytes(data[:8]) != _MAGIC:
        raise ValueError(f'{path}: not an MCAP file (bad magic)')
    scan = McapScan()
    closed = len(data) >= 16 and bytes(data[-8:]) == _MAGIC
    try:
        _records(data[8:-8] if closed else data[8:], scan, _decompress)
    except (_Cut, struct.error):
        scan.complete = False
    scan.complete = scan.complete and closed
    scan.messages.sort(key=lambda item: item[0])
    return scan
