"""The CDR codec agrees with rclpy's serialize_message / deserialize_message field by field."""
import math
import random

from ppts_teleop.core.cdr import CdrError, decode_joint_state, JointStateCodec

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

NAMES = ('scara_joint1', 'scara_joint2')


def _random_text(rng, longest):
    # odd and even lengths (alignment), non-ASCII (bytes != characters), empty
    alphabet = 'abcxyz_019é'
    return ''.join(rng.choice(alphabet) for _ in range(rng.randrange(longest + 1)))


def _joint_states(seed=3, count=200):
    rng = random.Random(seed)
    for _ in range(count):
        n = rng.randrange(5)
        msg = JointState(name=[_random_text(rng, 9) for _ in range(n)])
        msg.header.frame_id = _random_text(rng, 7)
        msg.header.stamp.sec = rng.randrange(-2**31, 2**31)
        msg.header.stamp.nanosec = rng.randrange(10**9)
        msg.position = [rng.uniform(-1e3, 1e3) for _ in range(rng.choice([0, n, n + 1]))]
        msg.velocity = [rng.uniform(-1e3, 1e3) for _ in range(rng.choice([0, n]))]
        msg.effort = [rng.uniform(-1e3, 1e3) for _ in range(rng.choice([0, n, 3]))]
        yield msg


def _fields(msg):
    return (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id,
            tuple(msg.name), tuple(msg.position), tuple(msg.velocity), tuple(msg.effort))


def test_joint_state_decode_equals_deserialize_message():
    """Names, frame ids and arrays of every length (empty, odd) come out as rclpy's."""
    checked = 0
    for msg in _joint_states():
        image = decode_joint_state(serialize_message(msg))
        assert tuple(image) == _fields(msg)
        checked += 1
    assert checked == 200


def test_joint_state_pack_deserializes_to_the_same_message():
    """An encoded image is a JointState rclpy reads back exactly; unpack reads it too."""
    for msg in _joint_states(seed=11):
        codec = JointStateCodec(msg.name, msg.header.frame_id)
        data = codec.pack(msg.header.stamp.sec, msg.header.stamp.nanosec,
                          msg.position, msg.velocity, msg.effort)
        assert _fields(deserialize_message(data, JointState)) == _fields(msg)
        assert tuple(codec.unpack(data)) == _fields(msg)
        assert tuple(codec.unpack(serialize_message(msg))) == _fields(msg)


def test_unpack_of_other_names_or_lengths_falls_back_to_the_general_decoder():
    """A codec for the robot's joints still reads any JointState (other names, no effort)."""
    codec = JointStateCodec(NAMES)
    others = [JointState(name=['b', 'a'], position=[1.0, 2.0], velocity=[3.0, 4.0],
                         effort=[5.0, 6.0]),
              JointState(name=list(NAMES), position=[1.0, 2.0], velocity=[3.0, 4.0]),
              JointState(position=[math.inf, -0.0])]
    for msg in others:
        assert tuple(codec.unpack(serialize_message(msg))) == _fields(msg)


@pytest.mark.parametrize('cut', [0, 3, 10, 20, 40, 60, 131])
def test_truncated_or_foreign_images_raise_cdr_error(cut):
    """Every prefix of an image fails with CdrError (the caller then falls back), never else."""
    data = serialize_message(JointState(name=list(NAMES), position=[1.0, 2.0],
                                        velocity=[3.0, 4.0], effort=[5.0, 6.0]))
    assert len(data) == 132
    with pytest.raises(CdrError):
        decode_joint_state(data[:cut])
    with pytest.raises(CdrError):
        JointStateCodec(NAMES).unpack(data[:cut])


def test_big_endian_and_absurd_lengths_raise_cdr_error():
    """A big-endian header or a sequence longer than the image is refused."""
    data = bytearray(serialize_message(JointState(name=['a'], position=[1.0])))
    with pytest.raises(CdrError):
        decode_joint_state(b'\x00\x00' + bytes(data[2:]))
    data[20:24] = (2**31).to_bytes(4, 'little')  # number of names (after stamp and frame_id)
    with pytest.raises(CdrError):
        decode_joint_state(bytes(data))
    with pytest.raises(CdrError):
        JointStateCodec(NAMES).pack(0, 0, [1.0], [float('nan')], ['x'])
