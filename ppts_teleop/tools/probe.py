"""Former home of the background listener: now ppts_teleop.nodes.background (bench imports)."""
from ppts_teleop.nodes.background import BackgroundNode as Probe

__all__ = ['Probe']
