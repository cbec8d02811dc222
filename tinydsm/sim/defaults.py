"""The simulated camera's frame rate by default, defined once: ``camera.SimCamera`` takes it, and
so do ``tinydsm hil --rate`` and ``tinydsm link --emulator``. Apart from ``camera``, which
imports the pymunk world, so that a parser reads it at ``--help`` without that; it imports nothing.
"""

from __future__ import annotations

__all__ = ["DEFAULT_RATE_HZ"]

#: Frames per second while the robot rests: a camera's rate, well under the link's capacity
#: (a 21-byte frame takes 1.82 ms at 115,200 baud).
DEFAULT_RATE_HZ = 100
