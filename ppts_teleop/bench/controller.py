"""
Benchmark of the practical PPTS controller and the closed-loop simulator (prints figures).

Section IV.A run (planar robot, plant RK4 at 1e-4 s, controller at 1 kHz, paper trigger), on
the compiled numerics and on the NumPy reference (``core.numerics``):

- controller step time (median, p99, us), each path;
- closed-loop simulated seconds per wall second and per CPU second of this process (CPU time
  is robust to other load on the machine; wall time is not), each path, and with only the
  controller or only the plant compiled (what each kernel buys);
- the share of the compiled loop's time spent in the controller and plant calls (the rest is
  the loop: reference, trigger, records, constraint checks);
- plant step time (compiled, closed-form reference, pinocchio), warm, best of 3 runs.

Targets (issue 8): step median <= 5 us, closed loop >= 50 x real time.
"""

import time

import numpy as np

from ppts_teleop.core.controller_practical import PracticalConfig, PracticalController
from ppts_teleop.core.numerics import forced
from ppts_teleop.core.planar_robot import (paper_reference, paper_x1d, PaperDisturbance,
                                           planar_model, X1_0, X2_0)
from ppts_teleop.core.plant import Plant
from ppts_teleop.core.simulator import simulate
from ppts_teleop.core.trigger import EventTrigger

__all__ = ['run']


class _Timed:
    """Wrap a controller and record the wall time of each step (s)."""

    def __init__(self, inner):
        self.inner = inner
        self.config = inner.config
        self.times = []

    def reset(self, t0):
        self.inner.reset(t0)

    def applied(self, u):
        self.inner.applied(u)

    def step(self, t, x1, x2, ref):
        t0 = time.perf_counter()
        out = self.inner.step(t, x1, x2, ref)
        self.times.append(time.perf_counter() - t0)
        return out


class _TimedPlant:
    """Wrap a Plant and add up the wall time spent in ``run`` (s)."""

    def __init__(self, inner):
        object.__setattr__(self, 'inner', inner)
        object.__setattr__(self, 'seconds', 0.0)

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def __setattr__(self, name, value):
        setattr(self.inner, name, value)

    def run(self, u, n_steps, q_out=None):
        t0 = time.perf_counter()
        out = self.inner.run(u, n_steps, q_out)
        object.__setattr__(self, 'seconds', self.seconds + time.perf_counter() - t0)
        return out


def _loop(controller_compiled, plant_compiled, t_end, timed=False):
    """One closed-loop run; returns (SimResult, wall s, cpu s, controller wrapper, plant)."""
    model = planar_model()
    cfg = PracticalConfig.planar_paper(T=1.0)
    with forced(controller_compiled and plant_compiled):
        constraint = cfg.constraint()
    controller = PracticalController(cfg, model, compiled=controller_compiled)
    plant = Plant(model, 1e-4, effort_limit=3000.0, disturbance=PaperDisturbance(0),
                  compiled=plant_compiled)
    plant.reset(X1_0, X2_0)
    trig = EventTrigger(0.4, 50.0)
    ctl = _Timed(controller) if timed else controller
    plant_used = _TimedPlant(plant) if timed else plant
    wall0, cpu0 = time.perf_counter(), time.process_time()
    res = simulate(ctl, plant_used, paper_reference, trig, t_end=t_end, dt_control=1e-3,
                   constraint=constraint, x1d_fn=paper_x1d)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return res, wall, cpu, ctl, plant_used


def _plant_step_us(fast, compiled, n=5000, repeats=3):
    """
    Return the wall time per plant step (us) of ``Plant.run(u, n)``, warm, best of repeats.

    A first run loads the kernel and draws the disturbance table (as the loop figures run
    after ``_loop(True, True, 0.01)``); each timed run starts again from X1_0, X2_0.
    """
    plant = Plant(planar_model(), 1e-4, disturbance=PaperDisturbance(0), fast=fast,
                  compiled=compiled)
    u = np.array([300.0, -100.0])
    plant.reset(X1_0, X2_0)
    plant.run(u, n)
    best = float('inf')
    for _ in range(repeats):
        plant.reset(X1_0, X2_0)
        t0 = time.perf_counter()
        plant.run(u, n)
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e6


def _best(runs):
    """Return the run with the least CPU time (the least disturbed by other load)."""
    return min(runs, key=lambda r: r[2])


def run(t_end=2.0, repeats=3):
    """Measure and return the figures as a dict (times in us, rates in sim s per wall/CPU s)."""
    figures = {}
    _loop(True, True, 0.01)                                  # load the kernels
    for name, flags in (('compiled', (True, True)), ('reference', (False, False))):
        res, _, _, timed, _ = _loop(*flags, t_end, timed=True)
        steps = np.array(timed.times) * 1e6
        figures[f'controller_step_median_us_{name}'] = round(float(np.median(steps)), 2)
        figures[f'controller_step_p99_us_{name}'] = round(float(np.percentile(steps, 99)), 2)
    for name, flags in (('compiled', (True, True)), ('reference', (False, False)),
                        ('controller_only', (True, False)), ('plant_only', (False, True))):
        res, wall, cpu, _, _ = _best([_loop(*flags, t_end) for _ in range(repeats)])
        figures[f'closed_loop_sim_s_per_wall_s_{name}'] = round(t_end / wall, 2)
        figures[f'closed_loop_sim_s_per_cpu_s_{name}'] = round(t_end / cpu, 2)
        if name == 'compiled':
            ref_res = res
    _, wall, _, timed, plant = _loop(True, True, t_end, timed=True)
    figures['closed_loop_kernel_share'] = round((sum(timed.times) + plant.seconds) / wall, 3)
    figures['event_share'] = round(ref_res.events_share(), 4)
    figures['violations'] = ref_res.violations
    figures['z1_at_T'] = ref_res.norm('z1', 1.0)
    figures['plant_step_us_compiled'] = round(_plant_step_us(True, True), 3)
    figures['plant_step_us_closed_form_reference'] = round(_plant_step_us(True, False), 3)
    figures['plant_step_us_pinocchio'] = round(_plant_step_us(False, False), 3)
    return figures


def main():
    """Print the figures."""
    for key, value in run().items():
        print(f'{key}: {value:.4g}' if isinstance(value, float) else f'{key}: {value}')


if __name__ == '__main__':
    main()
