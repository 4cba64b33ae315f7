"""Fields read from serialized messages equal the deserialized message's."""
from geometry_msgs.msg import PoseStamped, TwistStamped

from ppts_teleop.core.cdr_fields import header_stamp, joy_buttons, pose_stamped

import pytest

from rclpy.serialization import serialize_message

from sensor_msgs.msg import Joy


def _pose(frame_id):
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1797304749, 340327411
    position = msg.pose.position
    position.x, position.y, position.z = 0.0123456789, -2.5e-3, 1e308
    msg.pose.orientation.w = 1.0
    return msg


@pytest.mark.parametrize('frame_id', ['', 'm', 'haptic_left', 'haptic_right', 'x' * 8, 'é' * 5])
def test_pose_stamped_fields_for_every_frame_id_length(frame_id):
    msg = _pose(frame_id)
    stamp, position = pose_stamped(serialize_message(msg))
    p = msg.pose.position
    assert position == (p.x, p.y, p.z)                  # to the bit
    assert stamp == (1797304749 * 1_000_000_000 + 340327411) * 1e-9
    assert header_stamp(serialize_message(msg)) == stamp


def test_big_endian_is_read_and_other_encodings_are_left_to_the_deserializer():
    data = bytearray(serialize_message(_pose('haptic_left')))
    assert data[:2] == b'\x00\x01'                       # little endian CDR here
    swapped = bytearray(data)
    swapped[1] = 0
    swapped[4:8], swapped[8:12], swapped[12:16] = (data[7:3:-1], data[11:7:-1],
                                                   data[15:11:-1])
    start = 4 + 24            # payload: stamp 8, length 4, "haptic_left\0" 12, 8-aligned
    for k in range(3):
        a = start + 8 * k
        swapped[a:a + 8] = data[a + 7:a - 1:-1]
    assert pose_stamped(bytes(swapped)) == pose_stamped(bytes(data))
    for head in (b'\x00\x07', b'\x00\x03', b'\x01\x01'):   # XCDR2, parameter list, unknown
        assert pose_stamped(head + bytes(data[2:])) is None
    assert pose_stamped(bytes(data[:20])) is None       # truncated


def test_header_stamp_of_other_stamped_types():
    msg = TwistStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 5
    assert header_stamp(serialize_message(msg)) == (12 * 1_000_000_000 + 5) * 1e-9
    assert header_stamp(b'\x00\x01\x00\x00') is None


@pytest.mark.parametrize('frame_id, axes, buttons', [
    ('', [], []), ('haptic_left', [], [1, 0]), ('h', [0.5, -1.0, 0.25], [0, 1, 1]),
    ('haptic_right', [1.0], [-3, 7, 0, 1, 1]),
])
def test_joy_buttons(frame_id, axes, buttons):
    msg = Joy(axes=axes, buttons=buttons)
    msg.header.frame_id = frame_id
    data = serialize_message(msg)
    assert joy_buttons(data) == tuple(buttons)
    assert joy_buttons(b'\x00\x07' + data[2:]) is None
    assert joy_buttons(data[:-1] if buttons else data[:18]) is None
