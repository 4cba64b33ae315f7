"""Parameter values of a node outside ROS: its declared defaults overlaid with a params file."""
from pathlib import Path

from ppts_teleop.core.errors import ConfigError

import yaml

__all__ = ['node_params']


def node_params(specs, path, node_name):
    """
    Values of ``specs`` (the node's Param list) for ``node_name`` from the params file ``path``.

    The file is in ROS params-file form: ``/**:`` and ``<node_name>:`` sections, each with
    ``ros__parameters``; the node's section wins. Values are checked like the node checks them.
    """
    values = {spec.name: spec.default for spec in specs}
    text = Path(path).read_text()
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f'{path}: not valid YAML: {exc}') from None
    for section in ('/**', node_name, '/' + node_name):
        values.update((data.get(section) or {}).get('ros__parameters', {}) or {})
    for spec in specs:
        if isinstance(spec.default, float) and isinstance(values[spec.name], int):
            values[spec.name] = float(values[spec.name])
        reason = spec.problem(values[spec.name])
        if reason:
            raise ConfigError(f'{path}: {reason}')
    return values
