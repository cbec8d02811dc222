"""codegen: the firmware's configuration, rendered from a validated robot config.

- ``abi``: the runtime ABI number every generated header checks;
- ``layouts``: every record layout of a robot's plan, as C++ structs to render;
- ``render``: the Jinja2 environment and the rendered files, the robot's headers and the
  bare target test image's linker script and startup (``render_target``).

The output is deterministic (no timestamps, plan order) and every identifier that comes
from a config is the name's ``tinydsm.config.naming.c_identifier`` (``-`` becomes ``_``), unique
among the skills.
"""

from .abi import RUNTIME_ABI
from .render import GENERATED_FILES, TARGET_FILES, render_all, render_target, write_all

__all__ = ["RUNTIME_ABI", "GENERATED_FILES", "TARGET_FILES", "render_all", "render_target", "write_all"]
