"""Render the generated sources of a robot: the Jinja2 environment and the files it writes.

The environment is strict (``StrictUndefined``: a missing variable is an error, never an
empty string) and whitespace-exact (``trim_blocks``, ``lstrip_blocks``,
``keep_trailing_newline``), so the same config always gives the same bytes.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import jinja2

import tinydsm
from tinydsm.config import RobotConfig
from tinydsm.naming import c_identifier

from .abi import ABI_HEADER, RUNTIME_ABI
from .config import config_context
from .layouts import robot_layouts, structs_of

__all__ = ["GENERATED_FILES", "GENERATOR", "environment", "layouts_context", "configs_context", "render",
           "render_all", "write_all"]

#: The files render_all produces, in order.
GENERATED_FILES = ("dsm_layouts.hpp", "dsm_config.hpp", "dsm_config.cpp")
#: The banner's name of the generator.
GENERATOR = f"codegen (tinydsm {tinydsm.__version__})"

_TEMPLATES = Path(__file__).resolve().parent / "templates"


def environment() -> jinja2.Environment:
    """The one Jinja2 environment of the generator."""
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(_TEMPLATES),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def layouts_context(robot: RobotConfig, *, abi: int = RUNTIME_ABI) -> dict[str, object]:
    """The variables of ``dsm_layouts.hpp.j2`` for ``robot``.

    ``abi`` is the number written into the guard (the tests render a stale one). Raises
    ConfigError when a name is no C identifier, BudgetError when the plan cannot be placed.
    """
    name = c_identifier("name", robot.name)
    layouts, placement = robot_layouts(robot)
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


def configs_context(robot: RobotConfig, *, abi: int = RUNTIME_ABI) -> dict[str, object]:
    """The variables of ``dsm_config.hpp.j2`` and ``dsm_config.cpp.j2`` (codegen.config)."""
    return {"generator": GENERATOR, "abi": abi, "abi_header": ABI_HEADER, **config_context(robot)}


def render(template: str, context: dict[str, object]) -> str:
    """Render ``codegen/templates/<template>.j2``; a missing variable raises UndefinedError."""
    return environment().get_template(template + ".j2").render(context)


def render_all(robot: RobotConfig, *, abi: int = RUNTIME_ABI) -> dict[str, str]:
    """Every generated file of ``robot`` by name, in GENERATED_FILES order (see layouts_context)."""
    config = configs_context(robot, abi=abi)
    return {"dsm_layouts.hpp": render("dsm_layouts.hpp", layouts_context(robot, abi=abi)),
            "dsm_config.hpp": render("dsm_config.hpp", config),
            "dsm_config.cpp": render("dsm_config.cpp", config)}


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
