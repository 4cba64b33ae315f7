"""
Parameters of the ``remote`` node: the schema and the typed config :class:`RemoteConfig`.

Nested names (``controller.budget1``, ``trigger.dynamic.lambda``, ``workspace.scale`` ...);
params files nest them as maps. Structural parameters (model, rate, the prescribed performance
and the controller's gains, the reference filter) are read-only; the trigger, the watchdog
timeouts, the workspace map, the feedback ages and the keep-alive apply from the next control
period when set.
The ``controller.*`` fields the remote does not set itself take PracticalConfig's defaults.
"""
from dataclasses import dataclass, fields
import math
from typing import Any, Dict, Optional, Tuple

from ppts_teleop.core.controller_practical import PracticalConfig
from ppts_teleop.core.params.schema import decay, finite_list, param, Schema, section
from ppts_teleop.core.safety import SafetyConfig

__all__ = ['ControllerParams', 'DiagnosticsParams', 'DynamicParams', 'FeedbackParams',
           'ReferenceParams', 'RemoteConfig', 'SCHEMA', 'TriggerParams', 'WatchdogParams',
           'WorkspaceParams', 'controller_dict']

_PRACTICAL = {f.name: f.default for f in fields(PracticalConfig)}


def _practical(name: str, description: str, **kw: Any) -> Any:
    """Declare a read-only controller field whose default is PracticalConfig's."""
    return param(_PRACTICAL[name], description, read_only=True, **kw)


@dataclass(frozen=True)
class ControllerParams:
    """The practical PPTS controller (docs/practical_controller.md), SCARA values of Sec. IV.B."""

    T: float = param(1.0, 'prescribed settling time T (s), eq. 2', lo=1e-3, hi=100.0,
                     read_only=True)
    alpha: float = param(0.0, 'alpha of sigma (1/s), in (0, ln2/T]; 0 = ln2/T', lo=0.0,
                         hi=1e3, read_only=True)
    a: float = param(5.0, 'gain a of Theorem 1 (1/s), a > alpha', lo=1e-6, hi=1e3,
                     read_only=True)
    eps: float = param(0.01, 'prescribed radius of |z1| after T (rad), eps = sqrt(2b/alpha)',
                       lo=1e-9, hi=10.0, read_only=True)
    kc: Tuple[float, ...] = param((4.0, 4.6, 1e-3), 'kc(t) = amplitude exp(-rate t) + floor '
                                  '(rad), Section IV.B', check=decay('kc'), read_only=True)
    delta_kc: Tuple[float, ...] = param((0.1, 4.6, 1e-3), 'delta_kc(t), same on both joints '
                                        '(rad), Section IV.B', check=decay('delta_kc'),
                                        read_only=True)
    budget1: float = param(0.1, 'step-1 loop gain x dt in the linear region (100 1/s at 1 kHz)',
                           lo=1e-3, hi=0.99, read_only=True)
    budget2: float = param(0.3, 'step-2 loop gain x dt in the linear region (300 1/s)',
                           lo=1e-3, hi=1.49, read_only=True)
    initial_error_bound: float = param(1.0, 'largest |z1(0)| the admissible-T check assumes '
                                       '(rad)', lo=1e-6, hi=10.0, read_only=True)
    feedback_delay_steps: int = param(1, 'fixed feedback delay (samples) the controller '
                                      'compensates when feedback.prediction is off', lo=0, hi=5,
                                      read_only=True)
    delay_compensation: str = _practical('delay_compensation', 'how the controller handles '
                                         'that fixed delay',
                                         choices=('predict', 'derate', 'none'))
    iota_sigma: float = _practical('iota_sigma', 'damping of 1/sigma (Remark 5)', lo=0.0,
                                   hi=1.0)
    iota: float = _practical('iota', 'fixed iota1 = iota2 when gain_budget is false', lo=0.0,
                             hi=1.0)
    epsilon1: float = _practical('epsilon1', "mu_c = sqrt((kc'/kc)^2 + epsilon1), eq. 15",
                                 lo=0.0, hi=1.0)
    brake_share: float = _practical('brake_share', 'share of the torque margin used to brake',
                                    lo=0.0, hi=1.0)
    adapt_ratio: float = _practical('adapt_ratio', 'estimator bandwidth / step-2 gain', lo=0.0,
                                    hi=10.0)
    known_input_gain: bool = _practical('known_input_gain', 'departure 1')
    model_based: bool = _practical('model_based', 'departure 2 (false: eqs. 36-38 model-free)')
    gain_budget: bool = _practical('gain_budget', 'departure 3')
    exact_derivative: bool = _practical('exact_derivative', 'departure 4')
    velocity_shaping: bool = _practical('velocity_shaping', 'departure 5')
    disturbance_estimate: str = _practical('disturbance_estimate', 'departure 6',
                                           choices=('leakage', 'projection', 'off'))
    conditional_adaptation: bool = _practical('conditional_adaptation', 'departure 7')
    direction_preserving: bool = _practical('direction_preserving', 'scale the acceleration '
                                            'demand into the torque limit')


@dataclass(frozen=True)
class DynamicParams:
    """Girard's dynamic trigger (docs/trigger.md)."""

    lam: float = param(50.0, 'decay rate lambda of eta (1/s)', lo=1e-6, hi=1e6, name='lambda')
    theta: float = param(0.0011, 'theta (s)', lo=1e-9, hi=10.0)
    eta_max: float = param(0.0005, 'eta_max (N m s): between events |tau - u| < beta|u| + '
                           'gamma + eta_max/theta', lo=1e-12, hi=1e3)


@dataclass(frozen=True)
class TriggerParams:
    """The event trigger of eqs. 9-10 (applies at the next control period when set)."""

    kind: str = param('static', 'periodic (every period), static (eq. 10) or dynamic '
                      '(Girard 2015, docs/trigger.md)', choices=('periodic', 'static', 'dynamic'))
    beta: Tuple[float, ...] = param((0.2, 0.2), 'relative threshold beta_j of eq. 10',
                                    check=finite_list(2, 'trigger.beta'))
    gamma: Tuple[float, ...] = param((0.2, 0.1), 'absolute threshold gamma_j of eq. 10 (N m)',
                                     check=finite_list(2, 'trigger.gamma', positive=True))
    dynamic: DynamicParams = section(DynamicParams)


@dataclass(frozen=True)
class ReferenceParams:
    """The critically damped 3rd-order reference filter (read-only)."""

    omega: float = param(40.0, 'bandwidth of the reference filter (rad/s)', lo=1.0, hi=400.0,
                         read_only=True)
    v_max: float = param(2.0, 'reference velocity bound (rad/s)', lo=1e-3, hi=50.0,
                         read_only=True)
    a_max: float = param(10.0, 'reference acceleration bound (rad/s^2)', lo=1e-3, hi=1e4,
                         read_only=True)
    lead: float = param(0.01, 'playback margin over the minimum command delay (s)', lo=0.0,
                        hi=1.0, read_only=True)


@dataclass(frozen=True)
class WorkspaceParams:
    """Master -> robot base map and IK (scale, yaw, offset apply when set)."""

    scale: float = param(1.0, 'master -> robot position scale', lo=1e-3, hi=100.0)
    yaw: float = param(0.0, 'master -> robot rotation about z (rad)', lo=-math.pi, hi=math.pi)
    offset: Tuple[float, ...] = param((0.25, 0.0), 'robot-base position of the master origin '
                                      '(m)', check=finite_list(2, 'workspace.offset'))
    margin: float = param(0.01, 'distance kept from the elbow singularities (m)', lo=0.0,
                          hi=0.1, read_only=True)
    elbow: int = param(1, 'IK elbow branch (+1: q2 > 0, -1: q2 < 0)', choices=(1, -1),
                       read_only=True)


@dataclass(frozen=True)
class FeedbackParams:
    """Joint-state handling: prediction over its measured age, the age limit."""

    prediction: bool = param(True, 'predict the joint state from its stamp to the control time '
                             'over the measured age (else the controller assumes '
                             'controller.feedback_delay_steps)', read_only=True)
    command_delay: float = param(0.0005, 'assumed send -> apply time of a command, used by the '
                                 'prediction (s)', lo=0.0, hi=0.1)
    max_age: float = param(0.004, 'skip a control period (hold the output) when the newest '
                           'joint state is older than this (s)', lo=1e-4, hi=1.0)


@dataclass(frozen=True)
class WatchdogParams:
    """Stale-data timeouts (apply when set)."""

    command_timeout: float = param(0.25, 'no command pose for longer: hold the reference (s)',
                                   lo=1e-3, hi=60.0)
    feedback_timeout: float = param(0.05, 'no joint_states for longer: stop, send zero effort '
                                    '(s)', lo=1e-3, hi=10.0)


def _rate(what: str) -> Any:
    return finite_list(2, what)


@dataclass(frozen=True)
class DiagnosticsParams:
    """Expected input rates [min, max] (Hz) the diagnostics check (frequency status)."""

    command_rate: Tuple[float, ...] = param((50.0, 150.0), 'delayed/command_pose rate (Hz): '
                                            "the master's 100 Hz", check=_rate('command_rate'),
                                            read_only=True)
    feedback_rate: Tuple[float, ...] = param((500.0, 1500.0), 'joint_states rate (Hz), '
                                             'separate layout', check=_rate('feedback_rate'),
                                             read_only=True)


@dataclass(frozen=True)
class RemoteConfig:
    """Every parameter of the remote (module docstring)."""

    urdf: str = param('scara_2dof.urdf', 'robot model in ppts_teleop/urdf/', read_only=True)
    control_rate: float = param(1000.0, 'control loop rate (Hz)', lo=50.0, hi=5000.0,
                                read_only=True)
    controller: ControllerParams = section(ControllerParams)
    trigger: TriggerParams = section(TriggerParams)
    reference: ReferenceParams = section(ReferenceParams)
    workspace: WorkspaceParams = section(WorkspaceParams)
    feedback: FeedbackParams = section(FeedbackParams)
    watchdog: WatchdogParams = section(WatchdogParams)
    diagnostics: DiagnosticsParams = section(DiagnosticsParams)
    state_decimation: int = param(10, 'publish controller_state every N control periods', lo=1,
                                  hi=100000)
    command_keepalive: float = param(0.1, 'while controlling, re-send the held effort command '
                                     'after this long without one (s, 0 = off; below '
                                     "scara_sim's command_timeout); no trigger event",
                                     lo=0.0, hi=10.0)
    # Operator safety (core/safety.py; defaults in SafetyConfig).
    enable_topic: str = param('', 'enable (deadman) input: commands move the robot only while '
                              'it is held ("" = none, every command passes)', read_only=True)
    enable_button: int = param(-1, 'enable_topic is std_msgs/Bool (-1) or sensor_msgs/Joy, '
                               'this button', lo=-1, hi=63, read_only=True)
    enable_timeout: float = param(SafetyConfig.enable_timeout, 'an enable press older than '
                                  'this counts as released (s)', lo=1e-3, hi=10.0,
                                  read_only=True)
    workspace_box: Tuple[float, ...] = param(SafetyConfig.workspace_box, 'commanded tool '
                                             'positions kept in [x_min, x_max, y_min, y_max] '
                                             '(m, robot base; all 0 = no box)',
                                             check=finite_list(4, 'workspace_box'),
                                             read_only=True)
    command_speed_limit: float = param(SafetyConfig.speed_limit, 'largest commanded tool speed '
                                       '(m/s, 0 = none)', lo=0.0, hi=100.0, read_only=True)

    @property
    def dt(self) -> float:
        """Return the control period (s)."""
        return 1.0 / self.control_rate


def _cross_check(p: RemoteConfig) -> Optional[str]:
    c = p.controller
    alpha = c.alpha or math.log(2.0) / c.T
    if not (0.0 < alpha <= math.log(2.0) / c.T * (1.0 + 1e-12)):
        return f'alpha must be in (0, ln2/T] = (0, {math.log(2.0) / c.T:.6g}], got {alpha}'
    if not c.a > alpha:
        return f'Theorem 1 needs a > alpha, got a={c.a}, alpha={alpha}'
    if p.reference.omega / p.control_rate > 0.5:
        return 'reference.omega / control_rate must be <= 0.5'
    if c.budget1 >= c.budget2:
        return 'controller.budget1 must be below budget2 (step 2 is the faster loop)'
    if c.kc[0] + c.kc[2] <= c.delta_kc[0] + c.delta_kc[2]:
        return 'kc(0) must exceed delta_kc(0) (otherwise e1 = 0 is outside the constraint)'
    return None


SCHEMA = Schema(RemoteConfig, 'remote', cross_check=_cross_check)


def controller_dict(p: RemoteConfig) -> Dict[str, Any]:
    """Return the PracticalConfig fields for the remote's config ``p``."""
    c = p.controller
    d: Dict[str, Any] = {name: getattr(c, name) for name in (
        'T', 'eps', 'a', 'delay_compensation', 'budget1', 'budget2', 'initial_error_bound',
        'iota_sigma', 'iota', 'epsilon1', 'brake_share', 'adapt_ratio', 'known_input_gain',
        'model_based', 'gain_budget', 'exact_derivative', 'velocity_shaping',
        'disturbance_estimate', 'conditional_adaptation', 'direction_preserving')}
    d['kc'] = list(c.kc)
    d['delta_kc'] = [list(c.delta_kc)] * 2
    d['dt'] = p.dt
    d['feedback_delay_steps'] = 0 if p.feedback.prediction else c.feedback_delay_steps
    if c.alpha > 0.0:
        d['alpha'] = c.alpha
    return d
