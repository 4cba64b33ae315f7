"""The deterministic replay pipeline: repeatable, and it keeps the controller's promises."""
import dataclasses
from pathlib import Path

import numpy as np

from ppts_teleop.core.operator import OperatorConfig, OperatorHand
from ppts_teleop.core.teleop_pipeline import HandSample, TeleopPipeline
from ppts_teleop.tools.replay import pipeline_params

import pytest

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def operator_samples(seconds, rate=200.0, base=1000.0, dropout_left=None):
    """Both hands drawing the default circle, stamped from ``base`` s, arriving 0.3 ms later."""
    hands = {side: OperatorHand(OperatorConfig(seed=k + 1)) for k, side in
             enumerate(('left', 'right'))}
    samples = []
    for k in range(int(seconds * rate)):
        t = k / rate
        for side, hand in hands.items():
            if side == 'left' and dropout_left and dropout_left[0] <= t < dropout_left[1]:
                continue
            samples.append(HandSample(base + t + 3e-4, side, base + t, tuple(hand.sample(t))))
    return samples


@pytest.fixture(scope='module')
def params():
    """Return the shipped params files' values."""
    return pipeline_params(CONFIG)


@pytest.fixture(scope='module')
def run(params):
    """One 4 s replay of synthetic operator samples."""
    return TeleopPipeline(*params).run(operator_samples(3.0), t_end=4.0)


def test_replay_is_bit_for_bit_repeatable(params, run):
    """The same inputs give the same traces and the same event count."""
    again = TeleopPipeline(*params).run(operator_samples(3.0), t_end=4.0)
    for name, array in run.arrays().items():
        np.testing.assert_array_equal(array, again.arrays()[name], err_msg=name)
    assert again.summary['commands_sent'] == run.summary['commands_sent']


def test_tracking_starts_after_the_link_delay(params, run):
    """Commands reach the remote only after the relay's delay: control starts after 0.5 s."""
    periods = len(run.t)
    dt = params[2].dt
    # 4 s of steps; the first 0.5 s + one master period + one feedback step have no command.
    assert 4.0 / dt - periods >= (params[1].delay + 1.0 / params[0].rate) / dt - 2


def test_constraint_and_event_trigger(run):
    """The constraint holds at every period; commands are sent on events only, below 1/period."""
    assert run.summary['constraint_violations'] == 0
    inside = (run.e1 > run.lower) & (run.e1 < run.upper)
    assert inside.all()
    assert 0 < run.summary['commands_sent'] == len(run.event_t) < len(run.t)
    # The held command changes only at events.
    changes = np.count_nonzero(np.any(np.diff(run.u, axis=0) != 0.0, axis=1))
    assert changes <= len(run.event_t)


def test_master_stops_when_both_hands_are_silent(params):
    """No command once both hands have been silent for longer than the hand timeout."""
    master = TeleopPipeline(*params).master
    master.on_sample('left', 0.0, (0.0, 0.0, 0.0))
    master.on_sample('right', 0.0, (0.0, 0.0, 0.0))
    m = params[0]
    assert master.tick(0.01) is not None and master.active == ('left', 'right')
    assert master.tick(m.hand_timeout + 0.01) is None and master.active == ()


def test_a_disturbed_plant_replays_repeatably(params):
    """The scara_sim disturbance enters the replay: repeatable, and it moves the plant."""
    master, relay, remote, sim = params
    disturbed = dataclasses.replace(sim, disturbance_amplitude=(3.0, 1.5),
                                    disturbance_noise_std=0.5, disturbance_seed=7)
    samples = operator_samples(1.0)
    runs = [TeleopPipeline(master, relay, remote, cfg).run(samples, t_end=1.5)
            for cfg in (sim, disturbed, disturbed)]
    np.testing.assert_array_equal(runs[1].q, runs[2].q)
    np.testing.assert_array_equal(runs[1].u, runs[2].u)
    assert runs[1].q.shape == runs[0].q.shape
    assert np.abs(runs[1].q - runs[0].q).max() > 1e-6
    assert runs[1].summary['constraint_violations'] == 0
