"""The master's core: fused command with scale and offset, silence, clock jumps."""
import numpy as np

from ppts_teleop.core.master_loop import fusion_config, MasterLoop
from ppts_teleop.core.params.master import SCHEMA

import pytest

VALUES = {'rate': 100.0, 'hand_timeout': 0.25, 'noise_left': 5e-4, 'noise_right': 5e-4,
          'accel_psd': 0.05, 'reorder_window': 0.1, 'offset_left': [0.0, 0.0, 0.0],
          'offset_right': [0.0, 0.0, 0.0], 'estimate_relative_offset': True, 'bias_tau': 2.0,
          'prediction_horizon': 0.0, 'scale': 2.0, 'master_offset': [0.1, 0.0, -0.2]}
PARAMS = SCHEMA.build(VALUES)


def test_command_is_the_scaled_fused_state_at_the_newest_stamp():
    """t_ref = t_last without a horizon; p = scale * p_fused + offset."""
    loop = MasterLoop(PARAMS)
    assert loop.tick(0.0) is None and loop.active == ()
    for k in range(20):
        t = 0.01 * k
        loop.on_sample('left', t, (0.05, 0.0, 0.0))
        loop.on_sample('right', t, (0.05, 0.0, 0.0))
    t_ref, pos, vel = loop.tick(0.2)
    assert t_ref == pytest.approx(0.19) and loop.active == ('left', 'right')
    np.testing.assert_allclose(pos, [0.2, 0.0, -0.2], atol=1e-3)
    np.testing.assert_allclose(vel, 0.0, atol=1e-2)
    assert loop.period == 0.01 and loop.commands == 1
    assert fusion_config(PARAMS).hand_timeout == 0.25


def test_silence_and_a_clock_jump_back():
    """No command once both hands are silent; a jump back by > 1 s resets the fusion."""
    loop = MasterLoop(SCHEMA.build(dict(VALUES, prediction_horizon=0.05)))
    loop.on_sample('left', 10.0, (0.0, 0.0, 0.0))
    assert loop.tick(10.02)[0] == pytest.approx(10.02)        # min(now, t_last + horizon)
    assert loop.tick(10.3) is None and loop.active == ()
    assert loop.tick(5.0) is None and loop.clock_resets == 1
    assert loop.fusion.time is None


def test_a_hand_never_heard_is_waiting_a_heard_one_silent_is_a_dropout():
    """Dropouts count active hands gone silent; never-heard hands wait; a reset drops none."""
    loop = MasterLoop(PARAMS)                          # hand_timeout 0.25 s
    for k in range(300):                               # 3 s with nothing heard: waiting only
        assert loop.tick(0.01 * k) is None
    assert loop.waiting == ('left', 'right') and loop.dropouts == 0
    for k in range(300, 400):                          # the left hand alone for 1 s
        loop.on_sample('left', 0.01 * k, (0.0, 0.0, 0.0))
        assert loop.tick(0.01 * k + 0.005) is not None
    assert loop.active == ('left',) and loop.waiting == ('right',) and loop.dropouts == 0
    for k in range(400, 450):                          # then both
        for side in ('left', 'right'):
            loop.on_sample(side, 0.01 * k, (0.0, 0.0, 0.0))
        loop.tick(0.01 * k + 0.005)
    assert loop.active == ('left', 'right') and loop.waiting == () and loop.dropouts == 0
    for k in range(450, 500):                          # the right one stops: one dropout
        loop.on_sample('left', 0.01 * k, (0.0, 0.0, 0.0))
        loop.tick(0.01 * k + 0.005)
    assert loop.active == ('left',) and loop.dropouts == 1
    for k in range(500, 600):                          # and the left one: the second
        assert loop.tick(0.01 * k + 0.005) is None or k < 525
    assert loop.active == () and loop.dropouts == 2 and loop.clock_resets == 0
    for k in range(5):                                 # back, then the clock jumps back
        loop.on_sample('left', 6.0 + 0.01 * k, (0.0, 0.0, 0.0))
        loop.tick(6.0 + 0.01 * k + 0.005)
    assert loop.active == ('left',)
    assert loop.tick(1.0) is None and loop.clock_resets == 1
    assert loop.waiting == ('left', 'right') and loop.dropouts == 2   # reset: waiting, not dropped
    assert loop.tick(1.5) is None and loop.dropouts == 2
