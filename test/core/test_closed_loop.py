"""The one closed loop: read -> update -> write -> advance, delays, stop, lockstep catch-up."""
import numpy as np

from ppts_teleop.core.closed_loop import ClosedLoop, STOP
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.robot_model import RobotModel, urdf_path
from ppts_teleop.core.sim_hardware import SimHardware

import pytest

PERIOD = 1e-3


@pytest.fixture()
def hardware():
    """Return the SCARA at rest, plant step 0.1 ms."""
    model = RobotModel.from_urdf(urdf_path('scara_2dof.urdf'))
    plant = Plant(model, 1e-4, effort_limit=[40.0, 20.0])
    plant.reset([0.2, 1.0], [0.0, 0.0])
    return SimHardware(plant, origin=0.0)


@pytest.mark.parametrize('delay,prefill', [(0, False), (2, False), (2, True)])
def test_feedback_is_delivered_delay_periods_late(hardware, delay, prefill):
    """At period k the update sees the reading of period k - delay (or None / the first)."""
    seen = []

    def update(now, reading):
        seen.append(None if reading is None else reading.t)
        return [1.0, -1.0]
    loop = ClosedLoop(hardware, update, PERIOD, feedback_delay=delay, prefill=prefill)
    for k in range(6):
        assert loop.step(k * PERIOD)
    t = [pytest.approx(k * PERIOD) for k in range(6)]
    first = [t[0] if prefill else None] * delay
    assert seen == first + t[:6 - delay]
    assert hardware.plant.steps == 60 and loop.substeps == 10
    np.testing.assert_array_equal(loop.q_sub[-1], hardware.read().q)


def test_stop_ends_before_the_plant_moves_and_none_holds(hardware):
    """STOP: no write, no advance; None keeps the held command."""
    commands = iter([[2.0, 0.0], None, STOP])
    loop = ClosedLoop(hardware, lambda now, r: next(commands), PERIOD)
    assert loop.step(0.0) and loop.step(PERIOD)
    np.testing.assert_array_equal(hardware.command, [2.0, 0.0])
    steps = hardware.plant.steps
    assert not loop.step(2 * PERIOD)
    assert hardware.plant.steps == steps == 20


def test_run_until_catches_up_and_drops_a_long_backlog(hardware):
    """Periods missed by a late call run in order; beyond max_backlog they are dropped."""
    slots, published = [], []
    loop = ClosedLoop(hardware, lambda now, r: slots.append(now), PERIOD, max_backlog=0.01)
    loop.observers.append(lambda reading: published.append((len(slots), reading.t)))
    loop.clock_offset = 50.0
    assert loop.run_until(10.0) == 1
    assert hardware.read().t == pytest.approx(50.0 + 10.0 + PERIOD)
    assert loop.run_until(10.0035) == 3 and loop.late_periods == 2
    assert slots[1:] == pytest.approx([10.001, 10.002, 10.003])
    assert loop.run_until(11.0) == 1 and loop.dropped_periods == 996
    assert [n for n, _ in published] == [1, 4, 5]
    assert [t - 50.0 for _, t in published] == pytest.approx([10.0, 10.003, 11.0])
