"""The bare target image's templates (tinydsm/codegen/templates/target/): deterministic, strict,
the RP2040 map of tinydsm/config/rp2040.py written once, and every generated header included."""

from __future__ import annotations

import dataclasses
import re

import jinja2
import pytest

from tinydsm.codegen import GENERATED_FILES, TARGET_FILES, render_target
from tinydsm.codegen.render import render, target_context
from tinydsm.config import rp2040
from tinydsm.config.robot import load_robot
from tinydsm.model.errors import ConfigError


def test_the_files_are_deterministic():
    first, second = render_target(load_robot()), render_target(load_robot())
    assert tuple(first) == TARGET_FILES and first == second


def test_the_linker_script_places_the_rp2040_map():
    ld = render_target(load_robot())["link.ld"]
    regions = {m[0]: (int(m[1], 16), int(m[2], 16))
               for m in re.findall(r"^\s*(\w+) \(\w+\) : ORIGIN = (0x[0-9a-f]+), LENGTH = (0x[0-9a-f]+)", ld, re.M)}
    assert regions == {
        "FLASH": (rp2040.FLASH_BASE, rp2040.FLASH_BYTES),
        "RAM": (rp2040.SRAM_BASE, rp2040.RAM_BYTES),
        "SCRATCH_X": (rp2040.SCRATCH_X_BASE, rp2040.SCRATCH_BYTES),
        "SCRATCH_Y": (rp2040.SCRATCH_Y_BASE, rp2040.SCRATCH_BYTES),
    }
    assert "__StackTop = ORIGIN(SCRATCH_Y) + LENGTH(SCRATCH_Y);" in ld
    assert f"__StackLimit = __StackTop - {rp2040.STACK_BYTES:#x};" in ld


def test_the_startup_includes_every_generated_header():
    startup = render_target(load_robot())["startup.cpp"]
    included = re.findall(r'^#include "([^"]+)"', startup, re.M)
    assert included == ["tinydsm.h", *(n for n in GENERATED_FILES if n.endswith((".h", ".hpp")))]


def test_the_mailbox_returns_the_c_api_s_codes_by_name():
    """The mailbox's dsm_io says REPLAY_EXHAUSTED and ACTIONS_FULL as tinydsm.h names them:
    no code is a number of its own that a renumbered enum would leave behind."""
    mailbox = render_target(load_robot())["mailbox.cpp"]
    assert re.findall(r"return (\w+);", mailbox).count("DSM_E_REPLAY_EXHAUSTED") == 2
    assert "return DSM_E_ACTIONS_FULL;" in mailbox
    io = mailbox.split("uint8_t mailbox_read_pose", 1)[1].split("}  // namespace")[0]
    assert not re.search(r"return [1-9]\d*[;u]", io)


def test_a_missing_variable_is_an_error():
    context = target_context(load_robot())
    del context["stack_bytes"]
    with pytest.raises(jinja2.UndefinedError):
        render("target/link.ld", context)


def test_a_robot_name_that_is_no_c_identifier_is_refused():
    with pytest.raises(ConfigError, match="name"):
        render_target(dataclasses.replace(load_robot(), name="two words"))
