"""
Parameters of the ``haptic_device`` node: the schema and its typed config.

The operator model's defaults are :class:`~ppts_teleop.core.operator.OperatorConfig`'s (the one
place they are written); all parameters are read-only (the hand is built at start).
"""
from dataclasses import dataclass, fields
import math
from typing import Any, Optional, Tuple

from ppts_teleop.core.operator import OperatorConfig, PLANES
from ppts_teleop.core.params.schema import finite_list, param, positive, Schema

__all__ = ['HapticConfig', 'SCHEMA', 'operator_config']

_OP = {f.name: f.default for f in fields(OperatorConfig)}


def _op(name: str, description: str, **kw: Any) -> Any:
    """Declare a read-only operator field whose default is OperatorConfig's."""
    return param(_OP[name], description, read_only=True, **kw)


def _windows(value: Any) -> Optional[str]:
    if len(value) % 2:
        return f'dropouts needs pairs t_a, t_b, got {len(value)} values'
    for a, b in zip(value[0::2], value[1::2]):
        if not (math.isfinite(a) and math.isfinite(b)) or b < a:
            return f'dropout window ({a}, {b}) must be finite with t_a <= t_b'
    return None


def _buttons(value: Any) -> Optional[str]:
    if len(value) != 2 or any(v not in (0, 1) for v in value):
        return f'buttons must be [enable, clutch], each 0 or 1, got {list(value)}'
    return None


def _band(value: Any) -> Optional[str]:
    if len(value) != 2 or not 0.0 < value[0] <= value[1]:
        return f'tremor_band must be [low, high] Hz with 0 < low <= high, got {list(value)}'
    return None


@dataclass(frozen=True)
class HapticConfig:
    """One simulated Omega.7 and the hand holding it (paper Section IV.B)."""

    side: str = param('left', 'which hand and device', choices=('left', 'right'),
                      read_only=True)
    rate: float = param(200.0, 'sample and publish rate (Hz)', lo=0.0, hi=2000.0,
                        check=positive('rate'), read_only=True)
    seed: int = _op('seed', 'seeds tremor, drift and sensor noise', lo=0, hi=2**31 - 1)
    radius: float = _op('radius', 'circle radius (m)', lo=0.0, hi=0.5, check=positive('radius'))
    period: float = _op('period', 'time of one revolution (s)', lo=0.0, hi=600.0,
                        check=positive('period'))
    centre: Tuple[float, ...] = _op('centre', 'circle centre in the device frame (m)',
                                    check=finite_list(3, 'centre'))
    start_phase: float = _op('start_phase', 'start angle on the circle (rad)', lo=-10.0,
                             hi=10.0)
    plane: str = _op('plane', 'device axes of the circle', choices=tuple(PLANES))
    direction: int = _op('direction', 'drawing direction: 1 counter-clockwise, -1 clockwise',
                         choices=(1, -1))
    ramp_time: float = _op('ramp_time', 'smooth start: radius and speed ramp (s)', lo=0.0,
                           hi=60.0)
    speed_variation: float = _op('speed_variation', 'relative drawing-speed modulation',
                                 lo=0.0, hi=0.9)
    speed_variation_freq: float = _op('speed_variation_freq', 'frequency of that modulation '
                                      '(Hz)', lo=0.0, hi=10.0,
                                      check=positive('speed_variation_freq'))
    speed_phase: float = _op('speed_phase', 'phase of that modulation (rad)', lo=-10.0, hi=10.0)
    tremor_amplitude: float = _op('tremor_amplitude', 'tremor RMS per axis (m)', lo=0.0,
                                  hi=0.01)
    tremor_band: Tuple[float, ...] = _op('tremor_band', 'tremor frequency band (Hz)',
                                         check=_band)
    drift_amplitude: float = _op('drift_amplitude', 'slow drift amplitude per axis (m)',
                                 lo=0.0, hi=0.05)
    drift_freq: float = _op('drift_freq', 'drift frequency (Hz)', lo=0.0, hi=5.0,
                            check=positive('drift_freq'))
    offset: Tuple[float, ...] = _op('offset', 'constant offset of this hand (m)',
                                    check=finite_list(3, 'offset'))
    noise_std: float = _op('noise_std', 'sensor noise std per axis (m)', lo=0.0, hi=0.01)
    dropouts: Tuple[float, ...] = param((0.0, 0.0), 'silent windows [t_a, t_b, ...] since the '
                                        'start (s); an empty window is none', check=_windows,
                                        read_only=True)
    buttons: Tuple[int, ...] = param((1, 0), 'button states published on haptic/<side>/buttons: '
                                     '[enable (deadman), clutch], 1 = pressed', check=_buttons,
                                     read_only=True)


SCHEMA = Schema(HapticConfig, 'haptic_device')

_OPERATOR_KEYS = tuple(name for name in _OP if name != 'dropouts')


def operator_config(p: HapticConfig) -> OperatorConfig:
    """Build the OperatorConfig of the hand from the node's config."""
    kwargs = {key: getattr(p, key) for key in _OPERATOR_KEYS}
    windows = list(p.dropouts)
    kwargs['dropouts'] = tuple((a, b) for a, b in zip(windows[0::2], windows[1::2]) if b > a)
    return OperatorConfig(**kwargs)
