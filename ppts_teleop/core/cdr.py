"""
CDR images of sensor_msgs/JointState, packed and unpacked with ``struct`` (no rclpy here).

The separate layout's feedback, ``joint_states``, arrives at 1 kHz. Letting rclpy convert each
into a message object costs more than reading the serialized image: the remote takes a raw
subscription (``create_subscription(..., raw=True)``) and reads it with
:meth:`JointStateCodec.unpack`; :meth:`JointStateCodec.pack` builds the image that
``Publisher.publish(bytes)`` sends. The image is plain CDR (XCDR1, little endian), as Fast DDS
and rclpy's ``serialize_message`` write it: a 4-byte encapsulation header, then each field
aligned to its size, counted from the end of the header. Receivers get a standard message; the
padding bytes are zero here (rclpy leaves them undefined).

Decoding anything that is not such an image (truncated, big endian, an absurd length) raises
:class:`CdrError`: the caller falls back to rclpy's own ``deserialize_message`` and its checks.
"""
import struct
from typing import NamedTuple, Sequence

__all__ = ['CdrError', 'ENCAPSULATION', 'JointStateCodec', 'JointStateImage',
           'decode_joint_state']

ENCAPSULATION = b'\x00\x01\x00\x00'  # CDR_LE, no options
_HEAD = len(ENCAPSULATION)
_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')      # builtin_interfaces/Time: sec, nanosec


class CdrError(ValueError):
    """Bytes that are not a little-endian CDR image of the expected message."""


class JointStateImage(NamedTuple):
    """The fields of a decoded sensor_msgs/JointState (stamp in sec + nanosec)."""

    sec: int
    nanosec: int
    frame_id: str
    name: tuple
    position: tuple
    velocity: tuple
    effort: tuple


def _pad(offset, size):
    """Bytes of padding before a ``size``-aligned field at ``offset`` (from the data's start)."""
    return -(offset - _HEAD) % size


def _string(text):
    """CDR string: uint32 length with the NUL, the UTF-8 bytes, the NUL (unaligned tail)."""
    raw = text.encode()
    return _U32.pack(len(raw) + 1) + raw + b'\x00'


def _strings(image, texts):
    """Append a sequence<string> to the bytearray ``image`` (each string 4-aligned)."""
    image += b'\x00' * _pad(len(image), 4) + _U32.pack(len(texts))
    for text in texts:
        image += b'\x00' * _pad(len(image), 4) + _string(text)


def _doubles_format(offset, counts):
    """Struct format (no byte order) of sequences<double> of ``counts`` from ``offset``."""
    fmt = []
    for n in counts:
        pad = _pad(offset, 4)
        fmt.append(f'{pad}xI' if pad else 'I')
        offset += pad + 4
        if n:
            pad = _pad(offset, 8)
            fmt.append(f'{pad}x{n}d' if pad else f'{n}d')
            offset += pad + 8 * n
    return ''.join(fmt), offset


class JointStateCodec:
    """
    Pack and unpack JointState images of fixed ``frame_id`` and joint ``names``.

    The header up to the arrays is built once; each array-length combination gets one
    ``struct.Struct`` (cached), so a message is one ``pack`` call. :meth:`unpack` reads an
    image of these names with all three arrays of their length in one ``unpack_from`` and
    any other image by :func:`decode_joint_state`.
    """

    def __init__(self, names: Sequence[str], frame_id: str = ''):
        tail = bytearray(_string(frame_id))
        base = _HEAD + _STAMP.size
        image = bytearray(b'\x00' * base) + tail
        _strings(image, list(names))
        self._after_names = bytes(image[base:])
        self._offset = len(image)
        self._structs: dict = {}
        n = len(names)
        self._names, self._frame_id = tuple(names), frame_id
        self._full = self._struct((n, n, n))
        self._n = n

    def _struct(self, counts):
        key = tuple(counts)
        packer = self._structs.get(key)
        if packer is None:
            fmt, _ = _doubles_format(self._offset, key)
            packer = struct.Struct(f'<4siI{len(self._after_names)}s{fmt}')
            self._structs[key] = packer
        return packer

    def pack(self, sec: int, nanosec: int, position: Sequence[float],
             velocity: Sequence[float], effort: Sequence[float]) -> bytes:
        """Return the image of a JointState stamped ``sec`` + ``nanosec`` (floats, any length)."""
        counts = (len(position), len(velocity), len(effort))
        values = [ENCAPSULATION, sec, nanosec, self._after_names]
        for n, array in zip(counts, (position, velocity, effort)):
            values.append(n)
            values.extend(array)
        try:
            return self._struct(counts).pack(*values)
        except struct.error as exc:
            raise CdrError(f'cannot pack joint state: {exc}') from None

    def unpack(self, data: bytes) -> JointStateImage:
        """Fields of a JointState image; CdrError if it is not one."""
        full = self._full
        if len(data) != full.size or data[12:12 + len(self._after_names)] != self._after_names:
            return decode_joint_state(data)
        values = full.unpack_from(data)
        n = self._n
        if values[0] != ENCAPSULATION or values[4] != n or values[5 + n] != n \
                or values[6 + 2 * n] != n:
            return decode_joint_state(data)
        return JointStateImage(values[1], values[2], self._frame_id, self._names,
                               values[5:5 + n], values[6 + n:6 + 2 * n], values[7 + 2 * n:])


class _Reader:
    """Cursor over one CDR image; every read checks the bounds (CdrError)."""

    __slots__ = ('data', 'offset')

    def __init__(self, data):
        if len(data) < _HEAD or bytes(data[:2]) != ENCAPSULATION[:2]:
            raise CdrError('not a little-endian CDR image')
        self.data, self.offset = data, _HEAD

    def _take(self, size, align):
        start = self.offset + _pad(self.offset, align)
        end = start + size
        if end > len(self.data):
            raise CdrError(f'image truncated at byte {len(self.data)} (need {end})')
        self.offset = end
        return start

    def u32(self):
        return _U32.unpack_from(self.data, self._take(4, 4))[0]

    def stamp(self):
        return _STAMP.unpack_from(self.data, self._take(8, 4))

    def string(self):
        n = self.u32()
        start = self._take(n, 1)
        if n == 0 or self.data[start + n - 1] != 0:
            raise CdrError('string without its terminating NUL')
        try:
            return bytes(self.data[start:start + n - 1]).decode()
        except UnicodeDecodeError as exc:
            raise CdrError(f'string not UTF-8: {exc}') from None

    def count(self, size):
        n = self.u32()
        if n * size > len(self.data) - self.offset:
            raise CdrError(f'sequence of {n} elements longer than the image')
        return n

    def doubles(self):
        n = self.count(8)
        if n == 0:
            return ()
        return struct.unpack_from(f'<{n}d', self.data, self._take(8 * n, 8))


def decode_joint_state(data: bytes) -> JointStateImage:
    """Fields of a JointState image (``raw=True`` subscription); CdrError if it is not one."""
    reader = _Reader(data)
    sec, nanosec = reader.stamp()
    frame_id = reader.string()
    names = tuple(reader.string() for _ in range(reader.count(4)))
    position, velocity, effort = reader.doubles(), reader.doubles(), reader.doubles()
    return JointStateImage(sec, nanosec, frame_id, names, position, velocity, effort)
