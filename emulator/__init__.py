"""emulator: the simulated world of the tinyDSM millirobot (pymunk, top-down).

``World`` takes motor commands and returns camera pose packets, both as the integers
that cross the SAS; ``WorldParams`` holds its physical constants.
"""

from emulator.params import WorldParams
from emulator.world import World

__all__ = ["World", "WorldParams"]
