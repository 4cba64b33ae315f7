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
