"""Parameters of the ``master`` node: the schema and the typed config :class:`MasterConfig`."""
from dataclasses import dataclass
from typing import Tuple

from ppts_teleop.core.clutch import CLUTCH_BUTTON
from ppts_teleop.core.params.schema import finite_list, param, positive, Schema

__all__ = ['MasterConfig', 'SCHEMA']


@dataclass(frozen=True)
class MasterConfig:
    """Kalman fusion of both hands and the command stream (all read-only: built at start)."""

    rate: float = param(100.0, "command rate (Hz), the paper's control frequency", lo=0.0,
                        hi=1000.0, check=positive('rate'), read_only=True)
    hand_timeout: float = param(0.25, 'a hand silent for longer is dropped (s)', lo=0.0,
                                hi=10.0, check=positive('hand_timeout'), read_only=True)
    noise_left: float = param(0.0005, 'measurement noise std of the left hand (m)', lo=0.0,
                              hi=0.1, check=positive('noise_left'), read_only=True)
    noise_right: float = param(0.0005, 'measurement noise std of the right hand (m)', lo=0.0,
                               hi=0.1, check=positive('noise_right'), read_only=True)
    accel_psd: float = param(0.05, 'white-acceleration spectral density q of the model '
                             '(m^2/s^3)', lo=0.0, hi=1e4, check=positive('accel_psd'),
                             read_only=True)
    reorder_window: float = param(0.1, 'late samples up to this age are fused in order (s)',
                                  lo=0.0, hi=1.0, read_only=True)
    offset_left: Tuple[float, ...] = param((0.0, 0.0, 0.0), 'static calibration offset of the '
                                           'left device (m)', check=finite_list(3, 'offset_left'),
                                           read_only=True)
    offset_right: Tuple[float, ...] = param((0.0, 0.0, 0.0), 'static calibration offset of the '
                                            'right device (m)',
                                            check=finite_list(3, 'offset_right'),
                                            read_only=True)
    estimate_relative_offset: bool = param(True, 'learn the left-right offset online',
                                           read_only=True)
    bias_tau: float = param(2.0, 'time constant of the relative offset estimate (s)', lo=0.0,
                            hi=1000.0, check=positive('bias_tau'), read_only=True)
    prediction_horizon: float = param(0.0, 'predict the fused state ahead of the newest sample '
                                      '(s)', lo=0.0, hi=1.0, read_only=True)
    scale: float = param(1.0, 'device-to-master motion scale', lo=0.0, hi=100.0,
                         check=positive('scale'), read_only=True)
    master_offset: Tuple[float, ...] = param((0.0, 0.0, 0.0), 'master-frame position of the '
                                             'device origin (m)',
                                             check=finite_list(3, 'master_offset'),
                                             read_only=True)
    frame_id: str = param('master', 'frame of the commands', read_only=True)
    clutch_button: int = param(CLUTCH_BUTTON, 'button of haptic/<side>/buttons that is the '
                               'clutch (either hand; -1: none): no command while held, '
                               're-indexed on release', lo=-1, hi=63, read_only=True)
    hand_rate: Tuple[float, ...] = param((150.0, 250.0), 'expected rate of each hand (Hz), '
                                         'checked by the diagnostics',
                                         check=finite_list(2, 'hand_rate'), read_only=True)


SCHEMA = Schema(MasterConfig, 'master')
