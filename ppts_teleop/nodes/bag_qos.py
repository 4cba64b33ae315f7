"""
QoS profile overrides for the bag tools (``--qos-profile-overrides-path``), as ``ros2 bag``.

The YAML file maps a topic to policies: ``history`` / ``reliability`` / ``durability`` /
``liveliness`` by their short names, ``depth`` as an integer, ``deadline`` / ``lifespan`` /
``liveliness_lease_duration`` as ``{sec, nsec}``, ``avoid_ros_namespace_conventions``.
"""
from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
import yaml

__all__ = ['load_qos_overrides', 'profile_from_dict']

_POLICIES = {'history': HistoryPolicy, 'reliability': ReliabilityPolicy,
             'durability': DurabilityPolicy, 'liveliness': LivelinessPolicy}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
_VALUES = ('depth', 'avoid_ros_namespace_conventions')


def profile_from_dict(policies):
    """Make a QoSProfile from a dict of policies as ``ros2 bag`` override files spell them."""
    kwargs = {'history': HistoryPolicy.KEEP_LAST, 'depth': 10}
    for key, value in dict(policies).items():
        if key in _POLICIES:
            try:
                kwargs[key] = _POLICIES[key][str(value).upper()]
            except KeyError:
                raise ValueError(f'unknown {key} {value!r}') from None
        elif key in _DURATIONS:
            if not isinstance(value, dict) or not {'sec', 'nsec'} <= set(value):
                raise ValueError(f'{key} must give both sec and nsec')
            if value['sec'] < 0 or value['nsec'] < 0:
                raise ValueError(f'{key} may not be negative')
            kwargs[key] = Duration(seconds=value['sec'], nanoseconds=value['nsec'])
        elif key in _VALUES:
            if key == 'depth' and int(value) < 0:
                raise ValueError('depth may not be negative')
            kwargs[key] = value
        else:
            raise ValueError(f'unexpected key {key!r} for a QoS profile')
    return QoSProfile(**kwargs)


def load_qos_overrides(path):
    """Read an override file: topic -> QoSProfile. Raises ValueError naming the file."""
    if not path:
        return {}
    try:
        with open(path) as stream:
            data = yaml.safe_load(stream) or {}
        if not isinstance(data, dict):
            raise ValueError('expected a mapping of topic names to QoS policies')
        return {str(topic): profile_from_dict(policies) for topic, policies in data.items()}
    except (OSError, yaml.YAMLError, ValueError, TypeError) as exc:
        raise ValueError(f'{path}: invalid QoS profile overrides: {exc}') from None
