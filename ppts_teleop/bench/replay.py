"""
Benchmark: deterministic replay speed (simulated seconds per wall and per CPU second).

The shipped ``circle_steady`` bag through the core pipeline, on the compiled numerics and on the
NumPy reference (``core.numerics``), and where the compiled replay spends its time: the share of
wall time inside the plant steps, the remote's control tick (and within it the controller,
predictor and reference generator), the fusion of hand samples, and the rest (the pipeline
loop itself).  CPU time is robust to other load on the machine; wall time is not.
Target (issue 8): replay >= 20 x real time.
"""
from pathlib import Path
import time

from ppts_teleop.core.numerics import forced
from ppts_teleop.core.teleop_pipeline import TeleopPipeline
from ppts_teleop.tools.replay import hand_samples, pipeline_params

BAG = Path(__file__).resolve().parents[2] / 'bags' / 'circle_steady'


class _Clock:
    """Wall time (s) spent in wrapped bound methods, per name."""

    def __init__(self):
        self.seconds = {}

    def wrap(self, owner, attr, name):
        inner = getattr(owner, attr)
        self.seconds[name] = 0.0

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.seconds[name] += time.perf_counter() - t0
        setattr(owner, attr, timed)


def _replay(samples, params, compiled, clock=None):
    with forced(compiled):
        pipeline = TeleopPipeline(*params)
    if clock is not None:
        remote = pipeline.remote
        for owner, attr, name in ((pipeline.hardware.plant, 'run', 'plant'),
                                  (remote, 'control', 'remote_control'),
                                  (remote.controller, 'step', 'controller'),
                                  (remote.predictor, 'predict', 'predictor'),
                                  (remote.reference, 'step', 'reference'),
                                  (remote, 'on_feedback', 'remote_on_feedback'),
                                  (remote, 'on_pose', 'remote_on_pose'),
                                  (pipeline.master.fusion, 'add', 'fusion')):
            clock.wrap(owner, attr, name)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    result = pipeline.run(samples)
    return result, time.perf_counter() - wall0, time.process_time() - cpu0


def run(bag=BAG, repeats=2):
    """Replay ``bag`` through the core pipeline on each path; return speeds and the breakdown."""
    samples = hand_samples(bag)
    params = pipeline_params()
    figures = {}
    for name, compiled in (('compiled', True), ('reference', False)):
        runs = [_replay(samples, params, compiled) for _ in range(repeats)]
        result, wall, cpu = min(runs, key=lambda r: r[2])
        simulated = len(result.t) / params[2].control_rate
        figures[f'replay_sim_s_per_wall_s_{name}'] = round(simulated / wall, 2)
        figures[f'replay_sim_s_per_cpu_s_{name}'] = round(simulated / cpu, 2)
        if name == 'compiled':
            figures['replay_simulated_s'] = round(simulated, 2)
            figures['replay_commands_share'] = round(result.summary['commands_sent']
                                                     / result.summary['control_periods'], 3)
    clock = _Clock()
    _, wall, _ = _replay(samples, params, True, clock)
    inside = clock.seconds
    for key, seconds in inside.items():
        figures[f'replay_share_{key}'] = round(seconds / wall, 3)
    outer = inside['plant'] + inside['remote_control'] + sum(
        inside[k] for k in ('remote_on_feedback', 'remote_on_pose', 'fusion'))
    figures['replay_share_pipeline_loop'] = round(1.0 - outer / wall, 3)
    return figures


if __name__ == '__main__':
    for key, value in run().items():
        print(f'{key}: {value}')
