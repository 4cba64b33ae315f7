"""
Parameters of a node outside ROS, and the installed params files kept equal to the schemas.

``node_params(schema, path)``: the typed config a node would build from the params file
``path``. ``python -m ppts_teleop.tools.params_files --check config/`` (or ``--write``) compares
(or rewrites) each node's section of the installed files with its schema's defaults.
"""
import argparse
from pathlib import Path
import sys

from ppts_teleop.core.params import haptic_device, master, relay, remote, scara_sim
from ppts_teleop.core.params.schema import flatten_sections, Schema

import yaml

__all__ = ['node_params', 'SCHEMAS', 'differences']

SCHEMAS = {'haptic_device.yaml': haptic_device.SCHEMA, 'master.yaml': master.SCHEMA,
           'relay.yaml': relay.SCHEMA, 'remote.yaml': remote.SCHEMA,
           'scara_sim.yaml': scara_sim.SCHEMA}
"""Installed params file -> the schema of its node."""

_INSTANCES = {'haptic_device.yaml': ('haptic_left', 'haptic_right')}
"""Files whose defaults sit in ``/**`` with one section per started instance."""


def node_params(schema: Schema, path, node_name=None):
    """Return the typed config of ``schema``'s node (or ``node_name``) from the file ``path``."""
    return schema.load(Path(path), node_name)


def _section(data, name):
    return flatten_sections((data.get(name) or {}).get('ros__parameters') or {})


def differences(path):
    """
    Return how the params file ``path`` departs from its schema (empty: none).

    The defaults section (the node's, or ``/**`` for a file of several instances) holds every
    parameter with its schema default, except those every instance section sets; instance
    sections must give a valid config. Unknown names are reported.
    """
    path = Path(path)
    schema = SCHEMAS[path.name]
    data = yaml.safe_load(path.read_text()) or {}
    instances = _INSTANCES.get(path.name, ())
    found = _section(data, '/**' if instances else schema.node)
    own = [_section(data, name) for name in instances]
    per_instance = set.intersection(*(set(o) for o in own)) if own else set()
    problems = [f'{name}: not in the schema'
                for name in sorted(set(found).union(*own) - set(schema.by_name))]
    for spec in schema.params:
        if spec.name in per_instance:
            continue
        if spec.name not in found:
            problems.append(f'{spec.name}: missing (default {spec.default!r})')
        elif spec.convert(found[spec.name]) != spec.default:
            problems.append(f'{spec.name}: {found[spec.name]!r} in the file, '
                            f'{spec.default!r} in the schema')
    for name, values in zip(instances, own):
        reason = schema.problem({**found, **values}) if not problems else None
        if reason:
            problems.append(f'{name}: {reason}')
    return problems


def main(argv=None):
    """Check (default) or write the installed params files against the schemas."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('config', type=Path, help='the config directory')
    parser.add_argument('--write', metavar='FILE', help='print the generated FILE (a schema)')
    args = parser.parse_args(argv)
    if args.write:
        sys.stdout.write(SCHEMAS[args.write].to_yaml())
        return 0
    bad = 0
    for name in SCHEMAS:
        for problem in differences(args.config / name):
            print(f'{name}: {problem}')
            bad += 1
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
