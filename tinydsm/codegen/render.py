"""Render the generated sources of a robot: the Jinja2 environment and the files it writes.

The environment is strict (``StrictUndefined``: a missing variable is an error, never an
empty string) and whitespace-exact (``trim_blocks``, ``lstrip_blocks``,
``keep_trailing_newline``), so the same config always gives the same bytes.
"""

from __future__ import annotations

import functools
import os
import tempfile
from pathlib import Path

import jinja2

import tinydsm
from tinydsm.config import rp2040
from tinydsm.config.mailbox import mailbox_scalars, target_mailbox
from tinydsm.config.naming import c_identifier
from tinydsm.model.agent import memory_map
from tinydsm.model.memory.regions import MemoryMap
from tinydsm.model.params import RobotConfig

from .abi import ABI_HEADER, RUNTIME_ABI
from .config import config_context
from .layouts import robot_layouts, structs_of

__all__ = ["GENERATED_FILES", "TARGET_FILES", "GENERATOR", "environment", "layouts_context", "configs_context",
           "target_context", "render", "render_all", "render_target", "write_all"]

#: The files render_all produces, in order.
GENERATED_FILES = ("dsm_layouts.hpp", "dsm_config.hpp", "dsm_config.cpp", "dsm_skills.cpp")
#: The files of the bare test image render_target produces (templates/target/), in order.
TARGET_FILES = ("link.ld", "startup.cpp", "mailbox.cpp")
#: The banner's name of the generator.
GENERATOR = f"codegen (tinydsm {tinydsm.__version__})"

_TEMPLATES = Path(__file__).resolve().parent / "templates"


def _hex(value: object, digits: int = 0) -> str:
    """``{{ n | hex(8) }}``: 0x and lowercase hex digits, zero-padded to ``digits``;
    int() first, so an undefined variable stays an UndefinedError."""
    return f"0x{int(value):0{digits}x}"  # type: ignore[call-overload]


@functools.cache  # compiling the templates again for every file was three quarters of generate's time
def environment() -> jinja2.Environment:
    """The one Jinja2 environment of the generator, made once per process (its loader still
    reads a template again whose file changed)."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(_TEMPLATES),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["hex"] = _hex
    return env


def layouts_context(robot: RobotConfig, *, abi: int = RUNTIME_ABI, memory: MemoryMap | None = None) -> dict[str, object]:
    """The variables of ``dsm_layouts.hpp.j2`` for ``robot``.

    ``abi`` is the number written into the guard (the tests render a stale one); ``memory``
    the robot's placed plan, when the caller has it (robot_layouts). Raises
    ConfigError when a name is no C identifier, BudgetError when the plan cannot be placed.
    """
    name = c_identifier("name", robot.name)
    layouts, placement = robot_layouts(robot, memory)
    buddy = next((layout for _, layout, _ in placement.meta if layout.name == "BuddyAllocator"), None)
    return {
        "generator": GENERATOR,
        "robot": name,
        "policy": robot.memory.policy,
        "abi": abi,
        "abi_header": ABI_HEADER,
        "structs": structs_of(layouts),
        "names": sorted(layout.name for layout in layouts),
        # the buddy header's shape: its free_head array has top_order + 1 entries
        "buddy_top_order": None if buddy is None else buddy.field("free_head").count - 1,
    }


def configs_context(robot: RobotConfig, *, abi: int = RUNTIME_ABI, memory: MemoryMap | None = None) -> dict[str, object]:
    """The variables of ``dsm_config.hpp.j2`` and ``dsm_config.cpp.j2`` (tinydsm.codegen.config)."""
    return {"generator": GENERATOR, "abi": abi, "abi_header": ABI_HEADER, **config_context(robot, memory)}


def render(template: str, context: dict[str, object]) -> str:
    """Render ``tinydsm/codegen/templates/<template>.j2``; a missing variable raises UndefinedError."""
    return environment().get_template(template + ".j2").render(context)


def render_all(robot: RobotConfig, *, abi: int = RUNTIME_ABI, memory: MemoryMap | None = None) -> dict[str, str]:
    """Every generated file of ``robot`` by name, in GENERATED_FILES order (see layouts_context).

    ``memory``: the robot's placed plan (``tinydsm.model.agent.memory_map``), planned here when
    not given; the files are then rendered from that one placement.
    """
    if memory is None:
        memory = memory_map(robot)
    config = configs_context(robot, abi=abi, memory=memory)
    return {"dsm_layouts.hpp": render("dsm_layouts.hpp", layouts_context(robot, abi=abi, memory=memory)),
            "dsm_config.hpp": render("dsm_config.hpp", config),
            "dsm_config.cpp": render("dsm_config.cpp", config),
            "dsm_skills.cpp": render("dsm_skills.cpp", config)}


def target_context(robot: RobotConfig) -> dict[str, object]:
    """The variables of the bare test image's templates: the RP2040 map and the headers.

    The startup includes every generated header (``render_all``'s .h/.hpp files), so each
    one added to the generator compiles for the target with no change here. Raises
    ConfigError when the robot's name is no C identifier.
    """
    poses, actions = target_mailbox(robot)
    return {
        "generator": GENERATOR,
        "robot": c_identifier("name", robot.name),
        "headers": [name for name in GENERATED_FILES if name.endswith((".h", ".hpp"))],
        "flash_base": rp2040.FLASH_BASE,
        "flash_bytes": rp2040.FLASH_BYTES,
        "sram_base": rp2040.SRAM_BASE,
        "ram_bytes": rp2040.RAM_BYTES,
        "scratch_x_base": rp2040.SCRATCH_X_BASE,
        "scratch_y_base": rp2040.SCRATCH_Y_BASE,
        "scratch_bytes": rp2040.SCRATCH_BYTES,
        "stack_bytes": rp2040.STACK_BYTES,
        "mailbox_poses": poses,
        "mailbox_actions": actions,
        "mailbox_scalars": mailbox_scalars(robot, poses),
    }


def render_target(robot: RobotConfig) -> dict[str, str]:
    """The bare test image's linker script and startup by name, in TARGET_FILES order."""
    context = target_context(robot)
    return {name: render(f"target/{name}", context) for name in TARGET_FILES}


def write_all(robot: RobotConfig, out_dir: str | Path) -> list[Path]:
    """Render and write every generated file into ``out_dir``; return their paths.

    Each file is written to a temporary file and renamed over the old one, so a failure
    leaves nothing half-written; a file whose bytes did not change is not touched.
    """
    rendered = render_all(robot)  # render everything before writing anything
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fname, text in rendered.items():
        path = out / fname
        data = text.encode()
        if not (path.exists() and path.read_bytes() == data):
            fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{fname}.")
            try:
                with os.fdopen(fd, "wb") as fh:
                    fh.write(data)
                os.replace(tmp, path)
            except BaseException:
                os.unlink(tmp)
                raise
        paths.append(path)
    return paths
