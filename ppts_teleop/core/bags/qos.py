"""
QoS profiles as rosbag2 stores them in ``offered_qos_profiles``.

Metadata version 9 (Jazzy) holds a YAML sequence whose policies are names (``reliable``,
``keep_last``, ``unknown``); versions 4 to 8 hold one YAML *string* whose policies are the rmw
enum integers. Durations are ``{sec, nsec}``; "infinite" is ``(9223372036, 854775807)``.
"""
from io import StringIO
from typing import Any, Iterable, List, Tuple, Union

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import ReaderError
from rosbags.rosbag2.metadata import dump_qos_v8, dump_qos_v9, parse_qos
from ruamel.yaml import YAML

__all__ = ['INFINITE_TIME', 'make_qos', 'encode_qos', 'qos_to_yaml', 'qos_from_yaml']

#: How rosbag2 on Jazzy writes an infinite QoS duration (deadline, lifespan, lease).
INFINITE_TIME = QosTime(9223372036, 854775807)


def make_qos(reliability: str = 'reliable', durability: str = 'volatile', depth: int = 10,
             history: str = 'keep_last', deadline: Tuple[int, int] = INFINITE_TIME,
             lifespan: Tuple[int, int] = INFINITE_TIME, liveliness: str = 'automatic',
             lease: Tuple[int, int] = INFINITE_TIME,
             avoid_ros_namespace_conventions: bool = False) -> Qos:
    """
    Build a rosbags :class:`~rosbags.interfaces.Qos` from policy names (as rosbag2 spells them).

    Durations are ``QosTime(sec, nsec)``; the defaults are "infinite" as Jazzy reports them.
    """
    def pick(enum: Any, name: str) -> Any:
        try:
            return enum[str(name).upper()]
        except KeyError:
            raise ValueError(f'unknown {enum.__name__} {name!r}') from None

    if int(depth) < 0:
        raise ValueError(f'QoS depth must be >= 0, got {depth}')
    return Qos(pick(QosHistory, history), int(depth), pick(QosReliability, reliability),
               pick(QosDurability, durability), QosTime(*deadline), QosTime(*lifespan),
               pick(QosLiveliness, liveliness), QosTime(*lease),
               bool(avoid_ros_namespace_conventions))


def encode_qos(profiles: Iterable[Qos], version: int) -> Union[str, List[Any]]:
    """``offered_qos_profiles`` for metadata ``version``: a list (9) or a YAML string (4-8)."""
    profiles = list(profiles)
    if version >= 9:
        return dump_qos_v9(profiles)
    return dump_qos_v8(profiles)


def qos_to_yaml(profiles: Iterable[Qos], version: int = 9) -> str:
    """Dump the profiles as one YAML string (as MCAP channels and sqlite3 rows hold them)."""
    items = encode_qos(profiles, version)
    if isinstance(items, str):
        return items
    if not items:
        return ''
    stream = StringIO()
    yaml = YAML(typ='safe')
    yaml.default_flow_style = False
    yaml.dump(items, stream)
    return stream.getvalue().strip()


def qos_from_yaml(text: Union[str, List[Any]]) -> Tuple[Qos, ...]:
    """Parse ``offered_qos_profiles`` (a YAML string or list, any metadata version) into Qos."""
    try:
        return tuple(parse_qos(text))
    except (ReaderError, KeyError, TypeError, ValueError) as exc:
        raise ValueError(f'invalid offered_qos_profiles: {exc}') from None
