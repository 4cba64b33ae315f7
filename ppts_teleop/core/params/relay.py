"""Parameters of the ``relay`` node: the schema and the typed config :class:`RelayConfig`."""
from dataclasses import dataclass
from typing import Any, Optional, Tuple

from ppts_teleop.core.params.schema import Check, finite_list, param, Schema

__all__ = ['RelayConfig', 'SCHEMA', 'LINK_FIELDS']

LINK_FIELDS = ('delay', 'jitter', 'loss')
"""The parameters a set applies to the items that arrive from then on."""


def _topics(what: str) -> Check:
    def check(value: Any) -> Optional[str]:
        if not value or not all(isinstance(v, str) and v for v in value):
            return f'{what} must be a non-empty list of topic names, got {list(value)}'
        if len(set(value)) != len(value):
            return f'{what} has duplicates: {list(value)}'
        return None
    return check


def _type_names(value: Any) -> Optional[str]:
    for name in value:
        if name in ('auto', ''):
            continue
        parts = name.split('/')
        if len(parts) not in (2, 3) or not all(parts):
            return f'message type must look like pkg/msg/Type, got {name!r}'
    return None


@dataclass(frozen=True)
class RelayConfig:
    """The delay line and its topics (delay, jitter and loss apply when set)."""

    delay: float = param(0.5, "added latency (s), the paper's 0.5 s", lo=0.0, hi=60.0)
    input_topics: Tuple[str, ...] = param(('master/command_pose', 'master/command_twist'),
                                          'topics to delay', check=_topics('input_topics'),
                                          read_only=True)
    output_topics: Tuple[str, ...] = param(('delayed/command_pose', 'delayed/command_twist'),
                                           'where the delayed messages go (same order)',
                                           check=_topics('output_topics'), read_only=True)
    types: Tuple[str, ...] = param(('geometry_msgs/msg/PoseStamped',
                                    'geometry_msgs/msg/TwistStamped'),
                                   'message type per topic (pkg/msg/Type), or [auto] (from the '
                                   'graph)', check=_type_names, read_only=True)
    max_queue: int = param(10000, 'messages held at most; overflow drops the oldest', lo=1,
                           hi=10_000_000, read_only=True)
    jitter: float = param(0.0, 'uniform delay jitter half-width (s), order kept', lo=0.0,
                          hi=10.0)
    loss: float = param(0.0, 'probability that a message is lost', lo=0.0, hi=0.999)
    seed: int = param(0, 'seeds jitter and loss', lo=0, hi=2**31 - 1, read_only=True)
    tick: float = param(0.0001, 'shortest release timer period (s)', lo=1e-4, hi=0.1,
                        read_only=True)
    reliable: bool = param(True, 'reliable QoS (false: best effort)', read_only=True)
    qos_depth: int = param(100, 'history depth of subscriptions and publishers', lo=1,
                           hi=10000, read_only=True)
    measure_stamp: bool = param(True, 'also measure release - header.stamp for stamped types',
                                read_only=True)
    input_rate: Tuple[float, ...] = param((50.0, 150.0), 'expected rate of each input topic '
                                          "(Hz), checked by the diagnostics: the master's 100 Hz",
                                          check=finite_list(2, 'input_rate'), read_only=True)


def _cross(p: RelayConfig) -> Optional[str]:
    n_in, n_out = len(p.input_topics), len(p.output_topics)
    if n_in != n_out:
        return f'input_topics ({n_in}) and output_topics ({n_out}) must have equal lengths'
    if set(p.input_topics) & set(p.output_topics):
        return 'an output topic is also an input topic (the relay would feed itself)'
    n_types = len(p.types)
    if n_types not in (1, n_in):
        return f'types needs 1 (applies to all) or {n_in} entries, got {n_types}'
    if n_types == 1 and n_in > 1 and p.types[0] not in ('auto', ''):
        return 'a single types entry must be auto when there are several topics'
    return None


SCHEMA = Schema(RelayConfig, 'relay', cross_check=_cross)
