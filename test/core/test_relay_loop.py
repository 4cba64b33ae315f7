"""The link's core: order, arrival times, timer wake-ups, clock jumps, live link changes."""
from ppts_teleop.core.params.relay import SCHEMA
from ppts_teleop.core.relay_loop import delay_config, IDLE_PERIOD, RelayLoop

import pytest

PARAMS = SCHEMA.build({'delay': 0.5, 'max_queue': 100, 'jitter': 0.0, 'loss': 0.0, 'seed': 0})


def test_items_come_out_in_order_with_their_arrival_times():
    """Released once due, in order; push says when the timer must be re-armed."""
    link = RelayLoop(PARAMS)
    assert link.wait(0.0, 1e-3) == IDLE_PERIOD
    assert link.push(1.0, 'a') and not link.push(1.1, 'b')
    assert link.wait(1.2, 1e-3) == pytest.approx(0.3)
    assert link.pop_due(1.45) == []
    assert link.pop_due(1.55) == [(1.0, 'a')]
    assert link.wait(1.6, 1e-3) == 1e-3             # overdue: the shortest period
    assert link.pop_due(1.6) == [(1.1, 'b')]
    assert delay_config(PARAMS).max_items == 100 and link.delay == 0.5


def test_clock_jump_back_clears_and_link_changes_apply_to_new_items():
    """A jump back empties the line (counted); delay changes affect later arrivals only."""
    link = RelayLoop(PARAMS)
    link.push(10.0, 'a')
    link.pop_due(10.1)
    assert link.pop_due(2.0) == [] and link.clock_resets == 1 and len(link.line) == 0
    assert link.set_link({'delay': 0.1, 'seed': 5}) == {'delay': 0.1}
    link.push(3.0, 'b')
    assert link.pop_due(3.1) == [(3.0, 'b')]
