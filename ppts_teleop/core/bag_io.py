"""Bags (rosbag2, MCAP or sqlite3): the names of :mod:`ppts_teleop.core.bags`, kept here too."""
from ppts_teleop.core.bags import *  # noqa: F401,F403
from ppts_teleop.core.bags import __all__  # noqa: F401
