"""
ROS half of the parameter schemas (ppts_teleop/core/params/): declarations and on-set checks.

:func:`declare_params` declares every parameter of a :class:`~ppts_teleop.core.params.schema.
Schema` with its ParameterDescriptor (description, range, read-only), builds the typed config,
refuses an invalid later set with the reason, and hands a valid one, as a new typed config, to
``on_change`` (which applies it; a parameter that cannot take effect at runtime is read-only).
"""
from typing import Any, Callable, Dict, Iterable, Optional

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.params.schema import Param, Schema

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

__all__ = ['declare_params', 'descriptor', 'GENERIC']


def descriptor(spec: Param) -> ParameterDescriptor:
    """Build the ParameterDescriptor of ``spec`` (ranges are enforced by rclpy itself)."""
    text = spec.description
    if spec.choices is not None:
        text += f' (one of {list(spec.choices)})'
    desc = ParameterDescriptor(description=text, read_only=spec.read_only)
    if spec.lo is not None or spec.hi is not None:
        if isinstance(spec.default, bool):
            pass
        elif isinstance(spec.default, int):
            desc.integer_range = [IntegerRange(
                from_value=int(spec.lo if spec.lo is not None else -2**62),
                to_value=int(spec.hi if spec.hi is not None else 2**62), step=1)]
        elif isinstance(spec.default, float):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(spec.lo if spec.lo is not None else -1e300),
                to_value=float(spec.hi if spec.hi is not None else 1e300), step=0.0)]
    return desc


def _ros_value(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


GENERIC = ('cpu_affinity', 'nice', 'realtime_priority', 'use_sim_time')
"""Parameters every node takes besides its schema's (nodes/runtime.py, rclpy)."""


def _warn_unknown(node, schema: Schema, known: Iterable[str]) -> None:
    """Warn about given parameters this node does not have (a renamed one is ignored by ROS)."""
    given = getattr(node, '_parameter_overrides', {}) or {}
    ok = set(schema.by_name) | set(GENERIC) | set(known)
    unknown = sorted(name for name in given if name not in ok)
    for name in unknown:
        leaf = name.split('.')[-1]
        like = [n for n in schema.by_name if n.split('.')[-1] == leaf or
                n.replace('.', '_').endswith(name)]
        hint = f' (did you mean {", ".join(like)}?)' if like else ''
        node.get_logger().warning(f"parameter {name} is not one of {schema.node}'s: "
                                  f'ignored{hint}')


def declare_params(node, schema: Schema, on_change: Optional[Callable[[Any, set], None]] = None,
                   extra_check: Optional[Callable[[Dict[str, Any]], Optional[str]]] = None,
                   known: Iterable[str] = ()):
    """
    Declare ``schema`` on ``node`` and return its typed config; check and apply later sets.

    ``extra_check(values)`` may refuse values the ROS side alone can judge (message types).
    ``on_change(config, names)`` gets the new config after a valid set of ``names``. Given
    parameters neither in the schema nor ``known`` (another node's in the same process) are
    warned about, with the new name of a renamed one. Raises ConfigError for an invalid value.
    """
    try:
        for spec in schema.params:
            node.declare_parameter(spec.name, _ros_value(spec.default), descriptor(spec))
    except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
        raise ConfigError(str(exc)) from None
    values = {spec.name: node.get_parameter(spec.name).value for spec in schema.params}
    _warn_unknown(node, schema, known)
    config = schema.build(values)
    reason = extra_check(values) if extra_check is not None else None
    if reason:
        raise ConfigError(reason)
    pending: Dict[str, Any] = {}

    def on_set(parameters):
        proposed = dict(values)
        for p in parameters:
            if p.name in schema.by_name:
                proposed[p.name] = p.value
        reason = schema.problem(proposed)
        if reason is None and extra_check is not None:
            reason = extra_check(proposed)
        if reason:
            return SetParametersResult(successful=False, reason=reason)
        pending.clear()
        pending.update(proposed)
        return SetParametersResult(successful=True)

    def on_done(parameters):
        names = {p.name for p in parameters if p.name in schema.by_name}
        if not names:
            return
        values.update({name: pending[name] for name in names})
        if on_change is not None:
            on_change(schema.build(values), names)

    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(on_done)
    return config
