"""Ready-made Python blocks: :class:`~cosim.blocks.pid.PID`, :class:`~cosim.blocks.noise.WhiteNoise`."""

from cosim.blocks.noise import WhiteNoise
from cosim.blocks.pid import PID

__all__ = ["PID", "WhiteNoise"]
