"""
Read a few fields of a serialized (CDR) message without building the Python message.

A subscription with ``raw=True`` hands the callback the message's bytes. Building the Python
message from them (what rclpy does otherwise) creates one object per nested message, about 17 µs
for a PoseStamped here; the master needs only its stamp and position, at 400 samples per second.

Layout (OMG CDR, as rmw_fastrtps and rmw_cyclonedds write ROS 2 messages): 4 bytes of
encapsulation header (bytes 0-1: 0x0000 big endian, 0x0001 little endian; other encodings
are not read here), then the fields in order, each aligned to its size counted from the end of
the header. A string is a uint32 length (the terminating NUL included) and its bytes.
"""
import struct
from typing import Optional, Tuple

__all__ = ['header_stamp', 'joy_buttons', 'pose_stamped']

_STAMP = {True: struct.Struct('<iI'), False: struct.Struct('>iI')}  # Time (sec, nanosec)
_LENGTH = {True: struct.Struct('<I'), False: struct.Struct('>I')}
_ENDIAN = {True: '<', False: '>'}
_POINT = {True: struct.Struct('<3d'), False: struct.Struct('>3d')}


def header_stamp(data: bytes) -> Optional[float]:
    """
    Return header.stamp (s) of a serialized message whose first field is a Header, or None.

    None for data too short to hold one.
    """
    if len(data) < 12:
        return None
    sec, nanosec = _STAMP[bool(data[1] & 1)].unpack_from(data, 4)
    return (sec * 1_000_000_000 + nanosec) * 1e-9


def pose_stamped(data: bytes) -> Optional[Tuple[float, Tuple[float, float, float]]]:
    """
    Return (header.stamp s, (x, y, z) m of pose.position) of a serialized PoseStamped.

    None when the encapsulation is not plain CDR, or the data is too short: the caller then
    deserializes the message.
    """
    if len(data) < 16 or data[0] != 0 or data[1] > 1:
        return None
    little = data[1] == 1
    sec, nanosec = _STAMP[little].unpack_from(data, 4)
    (length,) = _LENGTH[little].unpack_from(data, 12)     # header.frame_id
    offset = 12 + length                                  # from the end of the encapsulation
    offset += -offset % 8                                 # a double: 8-aligned
    if len(data) < 4 + offset + 24:
        return None
    return ((sec * 1_000_000_000 + nanosec) * 1e-9,
            _POINT[little].unpack_from(data, 4 + offset))


def joy_buttons(data: bytes) -> Optional[Tuple[int, ...]]:
    """
    Return the ``buttons`` (tuple of int) of a serialized sensor_msgs/Joy.

    None when the encapsulation is not plain CDR, or the data is too short: the caller then
    deserializes the message.
    """
    if len(data) < 16 or data[0] != 0 or data[1] > 1:
        return None
    little = data[1] == 1
    length = _LENGTH[little]
    offset = 4 + 12 + length.unpack_from(data, 12)[0]    # after header.frame_id
    offset += -(offset - 4) % 4                           # axes: uint32 count, float32s
    if len(data) < offset + 4:
        return None
    offset += 4 + 4 * length.unpack_from(data, offset)[0]
    if len(data) < offset + 4:
        return None
    (count,) = length.unpack_from(data, offset)           # buttons: uint32 count, int32s
    if len(data) < offset + 4 + 4 * count:
        return None
    return struct.unpack_from(f'{_ENDIAN[little]}{count}i', data, offset + 4)
