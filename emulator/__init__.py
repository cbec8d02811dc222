"""emulator: the simulated world of the tinyDSM millirobot (pymunk, top-down).

``World`` takes motor commands and returns camera pose packets, both as the integers
that cross the SAS; ``WorldParams`` holds its physical constants.

``emulator.target`` (imported on its own, it needs unicorn) is the other side of the SAS:
the runtime's Cortex-M0+ image run in unicorn, with ``emulator.cycles``, its cycle table.
"""

from emulator.params import WorldParams
from emulator.world import World

__all__ = ["World", "WorldParams"]
