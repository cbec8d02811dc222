"""emulator: the simulated world of the tinyDSM millirobot (pymunk, top-down).

``World`` takes motor commands and returns camera pose packets, both as the integers
that cross the SAS; ``WorldParams`` holds its physical constants. ``World`` is imported
on first use, so a config (which holds WorldParams) does not load pymunk.

``emulator.target`` (imported on its own, it needs unicorn) is the other side of the SAS:
the runtime's Cortex-M0+ image run in unicorn, with ``emulator.cycles``, its cycle table.
"""

from typing import Any

from emulator.params import WorldParams

__all__ = ["World", "WorldParams"]


def __getattr__(name: str) -> Any:
    if name == "World":
        from emulator.world import World

        return World
    raise AttributeError(f"module 'emulator' has no attribute {name!r}")
