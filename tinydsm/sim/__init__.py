"""The simulated world: the pymunk millirobot, its camera, and the motor loop in C (docs/world.md).

- ``world``: ``World`` takes motor commands and returns camera pose packets, the integers that
  cross the SAS (its parameters are ``tinydsm.config.world``);
- ``drive``: the world's per-step motor and friction loop in C on pymunk's chipmunk (drive.c),
  bit-identical to ``World._advance``, built by cffi on first use;
- ``camera``: the world as a firmware's link sees it, a camera that sends pose frames.
"""
