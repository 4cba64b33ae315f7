"""
Raw (serialized) subscriptions of the 1 kHz loop, read by the CDR codec.

The remote takes ``joint_states`` as bytes (``create_subscription(..., raw=True)``) and reads
them with :mod:`ppts_teleop.core.cdr`, which costs less than rclpy's conversion into a message
object (docs/performance.md). The topic's type and QoS are the standard ones, so publishers,
tools and the recorder see no difference. An image the codec does not read (another byte order)
goes through rclpy's ``deserialize_message``.
"""
from ppts_teleop.core.cdr import CdrError, JointStateCodec, JointStateImage

from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

__all__ = ['joint_state_image']


def joint_state_image(data: bytes, codec: JointStateCodec) -> JointStateImage:
    """Return the fields of a raw JointState (``codec``: the expected names' fast path)."""
    try:
        return codec.unpack(data)
    except CdrError:
        msg = deserialize_message(data, JointState)
        stamp = msg.header.stamp
        return JointStateImage(stamp.sec, stamp.nanosec, msg.header.frame_id, tuple(msg.name),
                               tuple(msg.position), tuple(msg.velocity), tuple(msg.effort))
