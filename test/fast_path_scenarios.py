"""
Seeded scenarios of the operator model and the two-hand fusion, for the reference tests.

``test/data/*_reference.npz`` hold these scenarios' outputs as computed by the
implementation before its per-sample costs were cut (docs/performance.md, phase 3); the tests
check that the current code reproduces them to 1e-12 (to the bit on the machine that made
them). Regenerate them only for a deliberate change of the model (run this file).
"""
from pathlib import Path

import numpy as np

from ppts_teleop.core.kalman_fusion import FusionConfig, HandFusion
from ppts_teleop.core.operator import OperatorConfig, OperatorHand

DATA = Path(__file__).resolve().parent / 'data'

OPERATOR_CONFIGS = [
    {'seed': 1, 'offset': (0.003, 0.002, 0.0)},
    {'seed': 7, 'plane': 'xz', 'direction': -1, 'ramp_time': 0.0, 'centre': (0.01, -0.02, 0.03),
     'start_phase': 0.4, 'speed_phase': 1.1},
    {'seed': 3, 'plane': 'yz', 'noise_std': 0.0, 'tremor_amplitude': 0.0,
     'drift_amplitude': 0.0, 'speed_variation': 0.0},
]


def operator_times():
    """Sample times (s): before the start, the ramp, a long run, and irregular stamps."""
    rng = np.random.default_rng(11)
    regular = np.arange(-0.05, 12.0, 0.0137)
    return np.concatenate([regular, np.sort(rng.uniform(0.0, 600.0, 200))])


def operator_outputs():
    """Return {name: array} of sample, true_state and intended over operator_times()."""
    t = operator_times()
    out = {}
    for k, kwargs in enumerate(OPERATOR_CONFIGS):
        hand = OperatorHand(OperatorConfig(**kwargs))
        out[f'sample_{k}'] = np.array([hand.sample(float(s)) for s in t])
        out[f'true_pos_{k}'] = np.array([hand.true_state(float(s))[0] for s in t])
        out[f'true_vel_{k}'] = np.array([hand.true_state(float(s))[1] for s in t])
        out[f'intended_vel_{k}'] = np.array([hand.intended(float(s))[1] for s in t])
    return out


def fusion_outputs():
    """
    Feed two seeded hands to a HandFusion with jitter, reordering, gaps and bad samples.

    Returns {name: array}: per sample the accepted flag, every 10 ms the fused state, and the
    final covariance, offset estimate and counters.
    """
    rng = np.random.default_rng(5)
    left = OperatorHand(OperatorConfig(seed=1, offset=(0.003, 0.002, 0.0)))
    right = OperatorHand(OperatorConfig(seed=2, offset=(-0.002, -0.003, 0.001)))
    fusion = HandFusion(FusionConfig(offset_left=(0.001, 0.0, 0.0)))
    events = []
    for side, hand, phase in (('left', left, 0.0), ('right', right, 0.0025)):
        for k in range(int(20.0 / 0.005)):
            stamp = k * 0.005 + phase + float(rng.uniform(-0.001, 0.001))
            if side == 'right' and 6.0 <= stamp < 6.5:
                continue                       # one hand silent: timeout, the other carries on
            if 12.0 <= stamp < 12.4:
                continue                       # both silent: the filter restarts
            arrival = stamp + (0.004 if rng.random() < 0.1 else 0.0)    # late: reordered
            events.append((arrival, side, stamp, hand.sample(stamp)))
    events.sort(key=lambda e: e[0])
    bad = {100: [np.nan, 0.0, 0.0], 200: [2.0, 0.0, 0.0], 300: None}
    accepted, states = [], []
    next_tick = 0.0
    for n, (arrival, side, stamp, position) in enumerate(events):
        while next_tick <= arrival:
            pos, vel, valid = fusion.state_at(next_tick)
            states.append(np.r_[next_tick, pos, vel, float(valid)])
            next_tick += 0.01
        if n in bad:                           # a bad sample, or a repeated stamp
            extra = bad[n] if bad[n] is not None else position
            accepted.append(fusion.add(side, fusion.last_stamp(side) or stamp, extra))
        value = tuple(position.tolist()) if n % 2 else position
        accepted.append(fusion.add(side, stamp, value))
    stats = fusion.stats()
    return {'accepted': np.array(accepted), 'states': np.array(states),
            'covariance': fusion.covariance, 'relative_offset': fusion.relative_offset,
            'counters': np.array([v for k, v in sorted(stats.items())
                                  if k != 'relative_offset_m'], dtype=float)}


if __name__ == '__main__':
    DATA.mkdir(exist_ok=True)
    np.savez_compressed(DATA / 'operator_reference.npz', **operator_outputs())
    np.savez_compressed(DATA / 'fusion_reference.npz', **fusion_outputs())
