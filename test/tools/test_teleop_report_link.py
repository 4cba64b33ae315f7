"""The demo report's link figures: bytes/s on effort_controller/commands, inter-event times."""
import types

import numpy as np

from ppts_teleop.core.bag_io import jazzy_typestore
from ppts_teleop.tools.teleop_report import command_link

import pytest


def test_command_bytes_and_inter_event_times():
    """36-byte CDR commands at 0, 3, 5, 10 ms: 4 x 36 B over 10 ms; gaps 2 / 3 ms."""
    store = jazzy_typestore()
    array = store.types['std_msgs/msg/Float64MultiArray']
    layout = store.types['std_msgs/msg/MultiArrayLayout']
    times = [0.0, 0.003, 0.005, 0.010]
    commands = [(100.0 + t, array(layout=layout(dim=[], data_offset=0),
                                  data=np.array([1.0, -2.0]))) for t in times]
    events = [(0.0, types.SimpleNamespace(data=[t, 1.0, 1.0, 0.0, 0.0])) for t in times]
    out = command_link(commands, events, {'trigger': 'dynamic'})
    assert out['command_bytes_per_s'] == pytest.approx(4 * 36 / 0.010)
    assert out['command_inter_event_min'] == pytest.approx(0.002)
    assert out['command_inter_event_median'] == pytest.approx(0.003)
    assert out['trigger'] == 'dynamic'
    empty = command_link([], [], {})
    assert empty['command_bytes_per_s'] is None and empty['command_inter_event_min'] is None
