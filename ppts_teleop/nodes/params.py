"""Declared, validated ROS parameters: descriptors with ranges, an on-set check with a reason."""
from dataclasses import dataclass
import math
from typing import Any, Callable, Optional, Sequence

from ppts_teleop.core.errors import ConfigError

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException


@dataclass(frozen=True)
class Param:
    """
    One parameter: default, description, inclusive range or choices, and an extra check.

    ``check(value)`` returns an error message, or None when the value is fine.
    """

    name: str
    default: Any
    description: str
    lo: Optional[float] = None
    hi: Optional[float] = None
    choices: Optional[Sequence[Any]] = None
    read_only: bool = False
    check: Optional[Callable[[Any], Optional[str]]] = None

    def descriptor(self):
        """Build the ParameterDescriptor (ranges are enforced by rclpy itself)."""
        text = self.description
        if self.choices is not None:
            text += f' (one of {list(self.choices)})'
        desc = ParameterDescriptor(description=text, read_only=self.read_only)
        if self.lo is not None or self.hi is not None:
            if isinstance(self.default, bool):
                pass
            elif isinstance(self.default, int):
                desc.integer_range = [IntegerRange(
                    from_value=int(self.lo if self.lo is not None else -2**62),
                    to_value=int(self.hi if self.hi is not None else 2**62), step=1)]
            elif isinstance(self.default, float):
                desc.floating_point_range = [FloatingPointRange(
                    from_value=float(self.lo if self.lo is not None else -1e300),
                    to_value=float(self.hi if self.hi is not None else 1e300), step=0.0)]
        return desc

    def problem(self, value):
        """Return why ``value`` is refused, or None."""
        if isinstance(value, float) and not math.isfinite(value):
            return f'{self.name} must be finite, got {value}'
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if self.lo is not None and value < self.lo:
                return f'{self.name} must be >= {self.lo}, got {value}'
            if self.hi is not None and value > self.hi:
                return f'{self.name} must be <= {self.hi}, got {value}'
        if self.choices is not None and value not in self.choices:
            return f'{self.name} must be one of {list(self.choices)}, got {value!r}'
        if self.check is not None:
            return self.check(value)
        return None


def finite_list(n, what, positive=False):
    """Return a ``check`` for a list of ``n`` finite numbers (all > 0 with ``positive``)."""
    def check(value):
        if len(value) != n:
            return f'{what} needs {n} values, got {len(value)}'
        if not all(math.isfinite(float(v)) for v in value):
            return f'{what} must be finite, got {list(value)}'
        if positive and any(float(v) <= 0.0 for v in value):
            return f'{what} must be > 0, got {list(value)}'
        return None
    return check


def positive(name):
    """Return a ``check`` for a number > 0 (a descriptor range is inclusive)."""
    def check(value):
        return None if value > 0.0 else f'{name} must be > 0, got {value}'
    return check


def declare_params(node, specs, cross_check=None):
    """
    Declare ``specs`` on ``node``, validate them, and refuse invalid later sets with a reason.

    ``cross_check(values: dict)`` may return a message for an invalid combination. Returns the
    values as a dict. Raises ConfigError at start for an invalid value.
    """
    by_name = {spec.name: spec for spec in specs}
    try:
        for spec in specs:
            node.declare_parameter(spec.name, spec.default, spec.descriptor())
    except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
        raise ConfigError(str(exc)) from None
    values = {name: node.get_parameter(name).value for name in by_name}
    for name, spec in by_name.items():
        reason = spec.problem(values[name])
        if reason:
            raise ConfigError(reason)
    if cross_check is not None:
        reason = cross_check(values)
        if reason:
            raise ConfigError(reason)

    def on_set(parameters):
        proposed = dict(values)
        for param in parameters:
            spec = by_name.get(param.name)
            if spec is None:
                continue
            reason = spec.problem(param.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            proposed[param.name] = param.value
        if cross_check is not None:
            reason = cross_check(proposed)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        values.update(proposed)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values
