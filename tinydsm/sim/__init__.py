"""The simulated world: the pymunk millirobot, its camera, its light, and the motor loop in C (docs/world.md).

- ``world``: ``World`` takes an action's commands (motors, LEDs) and returns camera pose packets
  and brightness readings, the integers that cross the SAS (its parameters are
  ``tinydsm.config.world``);
- ``light``: the LEDs, the room's drifting light and the brightness sensor on the 12-bit ADC;
- ``drive``: the world's per-step motor and friction loop in C on pymunk's chipmunk (drive.c),
  bit-identical to ``World._advance``, built by cffi on first use;
- ``camera``: the world as a firmware's link sees it, a camera that sends pose frames, at
  ``defaults``' rate unless told otherwise (a module of its own, read by the parsers at ``--help``).
"""
