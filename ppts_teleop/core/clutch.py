"""
The clutch of a teleoperation master, without ROS: re-index the workspace without a jump.

While the clutch is pressed the operator moves the device without moving the robot (no
command passes); on re-engage the offset between device and command is re-indexed so that the
command continues from where it stopped: ``command = device + offset`` with the offset updated
at each re-engage to ``held command - device``. So the first command after re-engaging equals
the last one before the press, and device motion from then on moves the command one to one.
"""
from typing import Optional, Sequence

import numpy as np

__all__ = ['Clutch', 'CLUTCH_BUTTON']

CLUTCH_BUTTON = 1   # index of the clutch in a device's buttons ([enable, clutch])


class Clutch:
    """Device position in, command position out (or None while the clutch is pressed)."""

    def __init__(self, dim: int = 3):
        self.offset = np.zeros(dim)
        self.pressed = False
        self.engagements = 0                 # re-engages (press then release) so far
        self._held: Optional[np.ndarray] = None  # the last command passed (m)
        self._reindex = False

    def press(self, pressed: bool) -> None:
        """Press (True) or release (False) the clutch."""
        if self.pressed and not pressed:
            self.engagements += 1
            self._reindex = True
        self.pressed = bool(pressed)

    def apply(self, device: Sequence[float]) -> Optional[np.ndarray]:
        """Return the command for device position ``device`` (m); None while pressed."""
        p = np.asarray(device, dtype=float)
        if self.pressed:
            return None
        if self._reindex and self._held is not None:
            self.offset = self._held - p
        self._reindex = False
        command = p + self.offset
        self._held = command.copy()
        return command
