"""
Fast DDS discovery at start-up: the package's participant profile, unless the user named one.

Fast DDS 2.x announces a new participant 5 times at 100 ms, then every 3 s. Measured here
(issue 8, two devices running, a subscriber started beside them, 16 hand matches): the match
came 1.1-3.0 s after the subscription in 5 of them, that is at a periodic announcement, the
first five having found no answer. ``config/fastdds_local.xml`` keeps the first announcements
for 3 s (30 at 100 ms); every match then came within 0.05-0.22 s (docs/reliability.md).
Called before ``rclpy.init`` (Fast DDS reads the variables when the first participant of the
process is made); a profile the user or a tool set (two hosts: tools/fastdds_profiles.py)
is kept.
"""
import os
from typing import MutableMapping, Optional

PROFILE = 'fastdds_local.xml'
"""The one-host participant profile, in the package's ``config/``."""

PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
"""Where Fast DDS 2.x and 3.x look for the default profile file."""

__all__ = ['PROFILE', 'PROFILE_VARIABLES', 'use_local_profile']


def use_local_profile(environ: Optional[MutableMapping[str, str]] = None) -> Optional[str]:
    """
    Point Fast DDS at :data:`PROFILE` in ``environ`` (default ``os.environ``).

    Returns the path set, or None when a profile variable is already set (left as it is) or
    the file is not found.
    """
    from ppts_teleop.tools.fastdds_profiles import template

    environ = os.environ if environ is None else environ
    if any(environ.get(name) for name in PROFILE_VARIABLES):
        return None
    try:
        path = str(template(PROFILE))
    except FileNotFoundError:
        return None
    for name in PROFILE_VARIABLES:
        environ[name] = path
    return path
