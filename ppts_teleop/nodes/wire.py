"""
The 1 kHz loop's messages on the wire: raw (serialized) subscriptions read by the CDR codec.

``remote`` and ``scara_sim`` exchange ``joint_states`` and ``effort_controller/commands`` as
serialized images (:mod:`ppts_teleop.core.cdr`; the types stay sensor_msgs/JointState and
std_msgs/Float64MultiArray, so tools and the recorder see standard messages). Subscriptions take
the bytes (``raw=True``) and read them here; an image the codec does not read (another byte
order) goes through rclpy's ``deserialize_message``. docs/performance.md has the figures.
"""
from ppts_teleop.core.cdr import (CdrError, decode_float64_array, JointStateCodec,
                                  JointStateImage)

from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

__all__ = ['float64_array_data', 'joint_state_image']


def joint_state_image(data: bytes, codec: JointStateCodec) -> JointStateImage:
    """Return the fields of a raw JointState (``codec``: the expected names' fast path)."""
    try:
        return codec.unpack(data)
    except CdrError:
        msg = deserialize_message(data, JointState)
        stamp = msg.header.stamp
        return JointStateImage(stamp.sec, stamp.nanosec, msg.header.frame_id, tuple(msg.name),
                               tuple(msg.position), tuple(msg.velocity), tuple(msg.effort))


def float64_array_data(data: bytes) -> tuple:
    """Return the ``data`` field of a raw Float64MultiArray."""
    try:
        return decode_float64_array(data)[2]
    except CdrError:
        return tuple(deserialize_message(data, Float64MultiArray).data)
