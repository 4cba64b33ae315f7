"""Deadman, command limits and clutch: the operator-safety logic of core/safety.py, clutch.py."""
import math

import numpy as np

from ppts_teleop.core.clutch import Clutch
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.safety import CommandLimits, Deadman, SafetyConfig

import pytest


def test_without_an_enable_input_every_command_passes():
    deadman = Deadman(SafetyConfig())
    assert deadman.admit(0.0) and deadman.admit(100.0) and deadman.refused == 0


def test_the_deadman_passes_only_fresh_presses():
    deadman = Deadman(SafetyConfig(require_enable=True, enable_timeout=0.25))
    assert not deadman.admit(0.0)                     # never pressed
    deadman.press(1.0, True)
    assert deadman.admit(1.1) and deadman.admit(1.25)
    assert not deadman.admit(1.26)                    # the enable input went silent
    deadman.press(1.3, True)
    assert deadman.admit(1.3)
    deadman.press(1.4, False)                         # released
    assert not deadman.admit(1.41)
    assert deadman.refused == 3 and deadman.releases == 1


def test_the_workspace_box_clamps_and_counts():
    limits = CommandLimits(SafetyConfig(workspace_box=(0.1, 0.4, -0.2, 0.2)))
    assert np.allclose(limits.limit(0.0, [0.25, 0.0, 0.0]), [0.25, 0.0, 0.0])
    assert np.allclose(limits.limit(0.01, [1.0, -1e308, 0.0]), [0.4, -0.2, 0.0])
    assert limits.box_clamps == 1 and limits.speed_limited == 0


def test_the_speed_limit_caps_the_step_in_stamp_time():
    limits = CommandLimits(SafetyConfig(speed_limit=0.5))
    limits.limit(0.0, [0.25, 0.0])
    p = limits.limit(0.01, [0.35, 0.0])               # 10 m/s asked, 0.5 m/s allowed
    assert np.allclose(p, [0.255, 0.0])
    q = limits.limit(0.02, [0.2575, 0.0])             # 0.25 m/s from the limited one: passes
    assert np.allclose(q, [0.2575, 0.0])
    assert limits.speed_limited == 1 and limits.box_clamps == 0


@pytest.mark.parametrize('kwargs', [{'enable_timeout': 0.0}, {'speed_limit': -1.0},
                                    {'speed_limit': math.inf},
                                    {'workspace_box': (0.4, 0.1, -0.2, 0.2)},
                                    {'workspace_box': (0.1, 0.4, 0.2)}])
def test_bad_safety_settings_are_refused(kwargs):
    with pytest.raises(ConfigError):
        SafetyConfig(**kwargs)


def test_the_clutch_reindexes_without_a_jump():
    clutch = Clutch()
    path = [clutch.apply([0.01 * k, 0.0, 0.0]) for k in range(5)]
    assert np.allclose(path[-1], [0.04, 0.0, 0.0])
    clutch.press(True)
    assert clutch.apply([0.10, 0.05, 0.0]) is None    # the device moves, the command does not
    clutch.press(False)
    first = clutch.apply([0.10, 0.05, 0.0])
    assert np.allclose(first, path[-1])               # no jump on re-engage
    assert np.allclose(clutch.apply([0.11, 0.05, 0.0]), [0.05, 0.0, 0.0])  # one to one again
    assert clutch.engagements == 1
