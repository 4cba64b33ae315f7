"""
One declaration per parameter: a frozen dataclass is the schema, the defaults and the typed config.

In the manner of generate_parameter_library: each field of a node's config dataclass is made by
:func:`param` (default, description, inclusive range or choices, read-only, an extra check) or by
:func:`section` (a nested dataclass: its fields are named ``section.field``). From that one
place come the ROS declarations (``nodes/params.py``), the installed ``config/*.yaml`` (held
equal by a test, or written by :meth:`Schema.to_yaml`) and the typed config the core classes take
(:meth:`Schema.build`). Plain Python: no ROS import, testable alone.
"""
from dataclasses import dataclass, Field, field, fields, is_dataclass, MISSING
import math
from pathlib import Path
from typing import Any, Callable, Dict, Generic, Iterable, List, Mapping, Optional, Sequence
from typing import Tuple, Type, TypeVar

from ppts_teleop.core.errors import ConfigError

__all__ = ['Param', 'Schema', 'param', 'section', 'finite_list', 'positive', 'decay',
           'flatten_sections', 'read_params_file']

Check = Callable[[Any], Optional[str]]
C = TypeVar('C')


@dataclass(frozen=True)
class Param:
    """
    One parameter: dotted ``name``, default, description, range or choices, an extra check.

    ``check(value)`` returns an error message, or None when the value is fine.
    """

    name: str
    default: Any
    description: str
    lo: Optional[float] = None
    hi: Optional[float] = None
    choices: Optional[Sequence[Any]] = None
    read_only: bool = False
    check: Optional[Check] = None

    def problem(self, value: Any) -> Optional[str]:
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

    def convert(self, value: Any) -> Any:
        """Return ``value`` in the default's type (tuples for lists, float for an int)."""
        default = self.default
        if isinstance(default, tuple):
            kind = type(default[0]) if default else float
            return tuple(kind(v) for v in value)
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        return value


def param(default: Any, description: str, lo: Optional[float] = None,
          hi: Optional[float] = None, choices: Optional[Sequence[Any]] = None,
          read_only: bool = False, check: Optional[Check] = None,
          name: Optional[str] = None) -> Any:
    """Declare one config field as a parameter (``name`` when the field's is a keyword)."""
    meta = {'param': {'description': description, 'lo': lo, 'hi': hi, 'choices': choices,
                      'read_only': read_only, 'check': check, 'name': name}}
    return field(default=default, metadata=meta)


def section(cls: Type[Any]) -> Any:
    """Declare a nested config: its parameters are named ``<field>.<name>``."""
    return field(default_factory=cls, metadata={'section': cls})


def _walk(cls: Type[Any], prefix: str) -> Iterable[Tuple[Tuple[str, ...], Param]]:
    for f in fields(cls):
        if 'section' in f.metadata:
            for path, spec in _walk(f.metadata['section'], f'{prefix}{f.name}.'):
                yield (f.name,) + path, spec
            continue
        meta = dict(f.metadata['param'])
        name = prefix + (meta.pop('name') or f.name)
        yield (f.name,), Param(name, _default(f), **meta)


def _default(f: 'Field[Any]') -> Any:
    if f.default is not MISSING:
        return f.default
    raise ConfigError(f'parameter field {f.name} needs a default')


class Schema(Generic[C]):
    """The parameters of one node: the specs of its config dataclass ``cls`` (module doc)."""

    def __init__(self, cls: Type[C], node: str,
                 cross_check: Optional[Callable[[C], Optional[str]]] = None):
        """Collect the parameters of ``cls`` for the node named ``node``."""
        if not is_dataclass(cls):
            raise ConfigError(f'{cls!r} is not a dataclass')
        self.cls = cls
        self.node = node
        self.cross_check = cross_check
        walked = list(_walk(cls, ''))
        self.params: List[Param] = [spec for _, spec in walked]
        self.by_name: Dict[str, Param] = {spec.name: spec for spec in self.params}
        self._paths = {spec.name: path for path, spec in walked}

    def defaults(self) -> Dict[str, Any]:
        """Return name -> default of every parameter."""
        return {spec.name: spec.default for spec in self.params}

    def values(self, config: C) -> Dict[str, Any]:
        """Return name -> value of ``config`` (the inverse of :meth:`build`)."""
        out = {}
        for name, path in self._paths.items():
            value: Any = config
            for part in path:
                value = getattr(value, part)
            out[name] = value
        return out

    def build(self, values: Mapping[str, Any]) -> C:
        """
        Check ``values`` (name -> value; missing names take their defaults) and build the config.

        Raises ConfigError with the reason for an unknown name or an invalid value.
        """
        unknown = sorted(set(values) - set(self.by_name))
        if unknown:
            raise ConfigError(f'{self.node}: unknown parameters {unknown}')
        merged = self.defaults()
        for name, value in values.items():
            spec = self.by_name[name]
            reason = spec.problem(value)
            if reason:
                raise ConfigError(reason)
            merged[name] = spec.convert(value)
        config = self._make(self.cls, merged, '')
        if self.cross_check is not None:
            reason = self.cross_check(config)
            if reason:
                raise ConfigError(reason)
        return config

    def _make(self, cls: Type[Any], merged: Mapping[str, Any], prefix: str) -> Any:
        kwargs = {}
        for f in fields(cls):
            if 'section' in f.metadata:
                kwargs[f.name] = self._make(f.metadata['section'], merged, f'{prefix}{f.name}.')
            else:
                kwargs[f.name] = merged[prefix + (f.metadata['param']['name'] or f.name)]
        return cls(**kwargs)

    def problem(self, config_values: Mapping[str, Any]) -> Optional[str]:
        """Return why ``config_values`` are refused, or None (as :meth:`build`, no raise)."""
        try:
            self.build(config_values)
        except ConfigError as exc:
            return str(exc)
        return None

    def load(self, path: Path, node_name: Optional[str] = None) -> C:
        """Build the config from a ROS params file (``/**`` and the node's section)."""
        values = read_params_file(path, node_name or self.node)
        try:
            return self.build(values)
        except ConfigError as exc:
            raise ConfigError(f'{path}: {exc}') from None

    def to_yaml(self, header: str = '') -> str:
        """Return a ROS params file of the defaults, nested maps, descriptions as comments."""
        lines = [f'# {line}' if line else '#' for line in header.splitlines()]
        lines += [f'{self.node}:', '  ros__parameters:']
        opened: Tuple[str, ...] = ()
        for spec in self.params:
            *parents, leaf = spec.name.split('.')
            common = 0
            while common < min(len(parents), len(opened)) and \
                    parents[common] == opened[common]:
                common += 1
            for depth in range(common, len(parents)):
                lines.append('    ' + '  ' * depth + f'{parents[depth]}:')
            opened = tuple(parents)
            indent = '    ' + '  ' * len(parents)
            text = f'{indent}{leaf}: {_yaml_value(spec.default)}'
            lines.append(f'{text:<44} # {spec.description}' + (
                ' (read-only)' if spec.read_only else ''))
        return '\n'.join(lines) + '\n'


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, tuple):
        return '[' + ', '.join(_yaml_value(v) for v in value) + ']'
    if isinstance(value, str):
        return repr(value) if value in ('', 'true', 'false', 'on', 'off', 'yes', 'no') \
            else value
    text = repr(value)
    if isinstance(value, float) and 'e' in text and '.' not in text:
        mantissa, exponent = text.split('e')
        text = f'{mantissa}.0e{exponent}'      # YAML 1.1 reads 1e-05 as a string
    return text


def flatten_sections(data: Mapping[str, Any], prefix: str = '') -> Dict[str, Any]:
    """Flatten nested maps of a params file into dotted names (``a: {b: 1}`` -> ``a.b``)."""
    out: Dict[str, Any] = {}
    for key, value in data.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            out.update(flatten_sections(value, name + '.'))
        else:
            out[name] = value
    return out


def read_params_file(path: Path, node_name: str) -> Dict[str, Any]:
    """Return the flat parameters of ``node_name`` in a ROS params file (``/**`` then the node)."""
    import yaml
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'{path}: cannot read a params file: {exc}') from None
    values: Dict[str, Any] = {}
    for name in ('/**', node_name, '/' + node_name):
        values.update(flatten_sections((data.get(name) or {}).get('ros__parameters') or {}))
    return values


def finite_list(n: int, what: str, positive: bool = False) -> Check:
    """Return a ``check`` for a list of ``n`` finite numbers (all > 0 with ``positive``)."""
    def check(value: Any) -> Optional[str]:
        if len(value) != n:
            return f'{what} needs {n} values, got {len(value)}'
        if not all(math.isfinite(float(v)) for v in value):
            return f'{what} must be finite, got {list(value)}'
        if positive and any(float(v) <= 0.0 for v in value):
            return f'{what} must be > 0, got {list(value)}'
        return None
    return check


def positive(name: str) -> Check:
    """Return a ``check`` for a number > 0 (a descriptor range is inclusive)."""
    def check(value: Any) -> Optional[str]:
        return None if value > 0.0 else f'{name} must be > 0, got {value}'
    return check


def decay(what: str) -> Check:
    """Return a ``check`` for [amplitude >= 0, rate >= 0, floor > 0] of kc-like functions."""
    def check(value: Any) -> Optional[str]:
        reason = finite_list(3, what)(value)
        if reason:
            return reason
        if value[1] < 0.0 or value[2] <= 0.0 or value[0] < 0.0:
            return f'{what} = [amplitude, rate, floor] needs amplitude >= 0, rate >= 0, floor > 0'
        return None
    return check
