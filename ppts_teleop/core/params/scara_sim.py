"""Parameters of the ``scara_sim`` node: the schema and the typed config :class:`SimConfig`."""
from dataclasses import dataclass
import math
from typing import Any, Optional, Tuple

from ppts_teleop.core.params.schema import finite_list, param, Schema

__all__ = ['SimConfig', 'SCHEMA']


def _limits(value: Any) -> Optional[str]:
    if len(value) != 2:
        return f'effort_limit needs 2 values, got {len(value)}'
    if any(not (math.isfinite(float(v)) and v > 0.0) for v in value):
        return f'effort_limit values must be finite and > 0, got {list(value)}'
    return None


@dataclass(frozen=True)
class SimConfig:
    """The simulated SCARA (plant, disturbance, limits); max_catch_up applies when set."""

    urdf: str = param('scara_2dof.urdf', 'robot model in ppts_teleop/urdf/', read_only=True)
    publish_rate: float = param(1000.0, 'joint_states rate and integration tick (Hz)', lo=10.0,
                                hi=5000.0, read_only=True)
    integration_step: float = param(1e-4, 'fixed RK4 step of the plant (s)', lo=1e-6, hi=1e-3,
                                    read_only=True)
    max_catch_up: float = param(0.02, 'largest backlog one late tick integrates (s)', lo=1e-3,
                                hi=1.0)
    initial_position: Tuple[float, ...] = param((-0.75, 1.81), 'initial joint angles (rad), the '
                                                'IK of the workspace centre (0.25, 0) m',
                                                check=finite_list(2, 'initial_position'),
                                                read_only=True)
    initial_velocity: Tuple[float, ...] = param((0.0, 0.0), 'initial joint velocities (rad/s)',
                                                check=finite_list(2, 'initial_velocity'),
                                                read_only=True)
    effort_limit: Tuple[float, ...] = param((40.0, 20.0), 'actuator torque limits (N m), the '
                                            'URDF values', check=_limits, read_only=True)
    disturbance_amplitude: Tuple[float, ...] = param(
        (0.0, 0.0), 'amplitude A of the disturbance f(t) = A sin(w t) + noise per joint (N m)',
        check=finite_list(2, 'disturbance_amplitude'), read_only=True)
    disturbance_frequency: Tuple[float, ...] = param(
        (8.0, 10.0), 'angular frequency w of f(t) per joint (rad/s)',
        check=finite_list(2, 'disturbance_frequency'), read_only=True)
    disturbance_noise_std: float = param(0.0, 'std of a Gaussian disturbance torque held 1 ms '
                                         '(N m)', lo=0.0, hi=100.0, read_only=True)
    disturbance_seed: int = param(0, 'seed of the disturbance noise', lo=0, hi=2**31 - 1,
                                  read_only=True)
    command_timeout: float = param(0.3, 'no valid effort command for longer: brake (s, node '
                                   'clock; 0 = off; > the remote command_keepalive + link '
                                   'jitter); run separately only (composed: no link, off)',
                                   lo=0.0, hi=60.0, read_only=True)
    brake_damping: Tuple[float, ...] = param((5.0, 2.0), 'brake effort -brake_damping * v per '
                                             'joint after command_timeout (N m s/rad), clipped '
                                             'to effort_limit', read_only=True,
                                             check=finite_list(2, 'brake_damping',
                                                               positive=True))
    observation_decimation: int = param(1, 'driven in-process (remote_composed), joint_states '
                                        'is for tools only: publish every N-th state; run '
                                        'separately it is the control path, never decimated',
                                        lo=1, hi=100000, read_only=True)


def _cross_check(p: SimConfig) -> Optional[str]:
    steps = (1.0 / p.publish_rate) / p.integration_step
    if steps < 1.0 - 1e-9:
        return (f'integration_step {p.integration_step} s is longer than the publish '
                f'period {1.0 / p.publish_rate} s')
    return None


SCHEMA = Schema(SimConfig, 'scara_sim', cross_check=_cross_check)
