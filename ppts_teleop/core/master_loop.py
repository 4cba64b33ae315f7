"""
The master side's logic, without ROS: hand samples in, the fused command out at each tick.

One :class:`MasterLoop` holds the two-hand Kalman fusion (:class:`~ppts_teleop.core.
kalman_fusion.HandFusion`) and, per master period, turns its state into the command: the fused
state at t_ref = min(now, t_last + prediction_horizon) (t_last: stamp of the newest fused
sample), mapped device -> master frame as p = scale * p_device + master_offset (m), v = scale *
v_device (m/s). The ``master`` node wires it to topics and a timer; the deterministic replay
drives it on bag time, so both run the same code. Times are seconds on one clock.

Hands: a hand not heard since the start (or since a reset of the fusion) is *waiting*
(:attr:`MasterLoop.waiting`), not dropped; a *dropout* (:attr:`MasterLoop.dropouts`) is a hand
active at one tick and silent for more than ``hand_timeout`` at the next. A reset (clock jump)
returns both hands to waiting without counting a dropout.
"""
from typing import Optional, Sequence, Tuple

import numpy as np

from ppts_teleop.core.clock_jump import ClockJump
from ppts_teleop.core.kalman_fusion import FusionConfig, HandFusion, SIDES
from ppts_teleop.core.params.master import MasterConfig

__all__ = ['MasterLoop', 'fusion_config']


def _triple(v: Sequence[float]) -> Tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])


def fusion_config(m: MasterConfig) -> FusionConfig:
    """Build the FusionConfig from the master's config ``m``."""
    return FusionConfig(
        noise_left=m.noise_left, noise_right=m.noise_right, accel_psd=m.accel_psd,
        hand_timeout=m.hand_timeout, reorder_window=m.reorder_window,
        offset_left=_triple(m.offset_left), offset_right=_triple(m.offset_right),
        estimate_relative_offset=m.estimate_relative_offset, bias_tau=m.bias_tau)


class MasterLoop:
    """Fusion and command of the master for a :class:`MasterConfig` (module docstring)."""

    def __init__(self, m: MasterConfig):
        """Build the fusion and the command mapping from ``m``."""
        self.config = m
        self.fusion = HandFusion(fusion_config(m))
        self.period = 1.0 / m.rate                    # s
        self.horizon = float(m.prediction_horizon)    # s
        self.scale = float(m.scale)
        self.offset = np.array(m.master_offset, dtype=float)  # m
        self.active: Tuple[str, ...] = ()          # the hands fused at the last tick
        self.heard: Tuple[str, ...] = ()           # hands with a fused sample since the (re)start
        self.dropouts = 0                          # active hands gone silent (module docstring)
        self.commands = 0
        self.clock_resets = 0
        self.clock = ClockJump()   # jumps of the master's clock (core/clock_jump.py)

    def on_sample(self, side: str, stamp: float, position: Sequence[float]) -> bool:
        """Fuse one ``side`` sample (position m) at its ``stamp`` (s); False when dropped."""
        accepted = self.fusion.add(side, stamp, position)
        if accepted and side not in self.heard:
            self.heard = tuple(s for s in SIDES if s in self.heard or s == side)
        return accepted

    @property
    def waiting(self) -> Tuple[str, ...]:
        """Hands not heard since the start or the last reset (never counted as dropped)."""
        return tuple(side for side in SIDES if side not in self.heard)

    def tick(self, now: float) -> Optional[Tuple[float, np.ndarray, np.ndarray]]:
        """
        Return the command at ``now`` (s): (t_ref s, position m, velocity m/s), or None.

        None when no hand is active (both silent, or none yet). A jump of the clock (bag loop,
        time set forward), or a clock more than 1 s behind the fused samples, resets the
        fusion. :attr:`active` says which hands count, :attr:`dropouts` counts the active hands
        that went silent.
        """
        fusion = self.fusion
        t_last = fusion.time
        previous = self.active
        if self.clock.check(now) or t_last is not None and now < t_last - 1.0:
            fusion.reset()                          # the clock jumped back (bag loop)
            self.clock_resets += 1
            t_last = None
            previous = self.heard = ()              # both hands waiting again, none dropped
        self.active = active = fusion.active_hands(now) if t_last is not None else ()
        self.dropouts += sum(side not in active for side in previous)
        if not active or t_last is None:
            return None
        horizon = self.horizon
        t_ref = min(now, t_last + horizon) if horizon > 0.0 else t_last
        pos, vel, _ = fusion.state_at(t_ref)
        self.commands += 1
        return t_ref, self.scale * pos + self.offset, self.scale * vel
