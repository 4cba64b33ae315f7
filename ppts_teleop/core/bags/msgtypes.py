"""Message type names and definitions: the Jazzy typestore, ``.msg`` files, legacy names."""
from pathlib import Path
import re
from typing import Any, Iterable, Optional

from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from rosbags.typesys.store import Typestore

__all__ = ['jazzy_typestore', 'is_valid_type_name', 'normalize_type_name', 'register_msg_type']

_TYPE_NAME = re.compile(r'^[A-Za-z][A-Za-z0-9_]*/(msg|srv|action)/[A-Za-z][A-Za-z0-9_]*$')
_LEGACY_NAME = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/([A-Za-z][A-Za-z0-9_]*)$')


def is_valid_type_name(msgtype: Optional[str]) -> bool:
    """Tell whether ``msgtype`` is a ROS 2 interface name such as ``std_msgs/msg/String``."""
    return bool(_TYPE_NAME.match(msgtype or ''))


def normalize_type_name(msgtype: str) -> str:
    """
    Return the ROS 2 name of ``msgtype``: legacy ``pkg/Type`` becomes ``pkg/msg/Type``.

    Bags of early rosbag2 releases store ``pkg/Type``; rosbag2 still reads them. Other names
    come back unchanged (check them with :func:`is_valid_type_name`).
    """
    match = _LEGACY_NAME.match(msgtype or '')
    return f'{match[1]}/msg/{match[2]}' if match else msgtype


def jazzy_typestore() -> Typestore:
    """Return a rosbags typestore with the ROS 2 Jazzy standard message types."""
    return get_typestore(Stores.ROS2_JAZZY)


def _referenced_types(fielddef):
    """Names of message types referenced by a rosbags field definition tree."""
    found = set()

    def walk(node):
        if isinstance(node, str):
            if is_valid_type_name(node):
                found.add(node)
        elif isinstance(node, (tuple, list)):
            for item in node:
                walk(item)

    walk(fielddef)
    return found


def register_msg_type(typestore: Typestore, msgtype: str, share_dirs: Iterable[Any]) -> bool:
    """
    Make ``msgtype`` known to ``typestore`` from ``<share>/<pkg>/msg/<Name>.msg`` files.

    Dependencies are registered too. ``share_dirs`` are install ``share`` folders to search.
    Returns True when the type is (now) known; False when no definition file was found.
    """
    found = {}

    def load(name, chain):
        if name in typestore.fielddefs or name in found:
            return True
        if name in chain or not is_valid_type_name(name):
            return False
        pkg, kind, base = name.split('/')
        files = [Path(share) / pkg / kind / f'{base}.msg' for share in share_dirs]
        file = next((f for f in files if f.is_file()), None)
        if file is None:
            return False
        parsed = get_types_from_msg(file.read_text(), name)
        for dep in sorted(_referenced_types(parsed[name]) - {name}):
            if not load(dep, chain | {name}):
                return False
        found.update(parsed)
        return True

    if not load(msgtype, frozenset()):
        return False
    if found:
        typestore.register(found)
    return True
