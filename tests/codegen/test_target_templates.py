"""The bare target image's templates (tinydsm/codegen/templates/target/): deterministic, strict,
the RP2040 map of tinydsm/config/rp2040.py written once, and every generated header included."""

from __future__ import annotations

import copy
import dataclasses
import re
import tomllib
from pathlib import Path

import jinja2
import pytest

from tinydsm.codegen import GENERATED_FILES, TARGET_FILES, render_target
from tinydsm.codegen.render import render, target_context
from tinydsm.config import rp2040
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.model.errors import ConfigError
from tinydsm.model.sas import COMMAND_BYTES, POSE_PACKET_BYTES, SCALAR_PACKET_BYTES

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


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


def _mailbox_bytes(robot) -> int:
    """The bare image's step mailbox as the rendered mailbox.cpp declares its arrays."""
    c = target_context(robot)
    return (c["mailbox_poses"] * POSE_PACKET_BYTES + c["mailbox_scalars"] * SCALAR_PACKET_BYTES
            + max(len(robot.sas_actuators), 1) * c["mailbox_actions"] * COMMAND_BYTES)


@pytest.mark.parametrize("example, name, step", [("millirobot-written", "MS", "MA"), ("led-robot", "SOS", "DARK")])
@pytest.mark.parametrize("pose_samples", [1, 9])
@pytest.mark.parametrize("monitor", [True, False])
def test_a_sequence_whose_mailbox_cannot_fit_the_rp2040_ram_is_refused_at_its_config(example, name, step, pose_samples,
                                                                                     monitor):
    """A sequence's len(steps) x repeat actions of one step all sit in the image's mailbox (with
    a scalar packet beside each pose packet on the lit robot): the config refuses the first
    length whose mailbox is larger than the RAM, and no shorter one."""
    d = tomllib.loads((EXAMPLES / f"{example}.toml").read_text())
    d["sas"]["pose_samples"] = pose_samples
    i = next(i for i, s in enumerate(d["skills"]) if s["name"] == name)
    seq = d["skills"][i]
    seq.update(steps=[step] * 1_000_000, repeat=1, monitor_steps=monitor)
    with pytest.raises(ConfigError) as info:
        parse_robot(d)
    assert (info.value.key, info.value.value) == (f"skills[{i}].steps", 1_000_000)
    bound = int(str(info.value).rsplit("at most ", 1)[1].replace(",", ""))
    assert f"skill {name}: 1,000,000 steps x 1 = 1,000,000 actions in one step" in str(info.value)
    assert f"in the RP2040's {rp2040.RAM_BYTES:,} B of RAM, which takes at most {bound:,}" in str(info.value)
    seq["steps"] = [step] * bound
    robot = parse_robot(d)
    assert _mailbox_bytes(robot) <= rp2040.RAM_BYTES
    longer = dataclasses.replace(robot.skills[i], steps=robot.skills[i].steps + (step,))
    assert _mailbox_bytes(dataclasses.replace(robot, skills=robot.skills[:i] + (longer,) + robot.skills[i + 1:])) \
        > rp2040.RAM_BYTES
    seq["steps"] = [step] * (bound + 1)
    with pytest.raises(ConfigError, match=rf"^skills\[{i}\]\.steps = {bound + 1}: skill {name}: "):
        parse_robot(d)
    # repeat is blamed when the sequence repeats its steps
    seq.update(steps=[step] * (bound // 32 + 1), repeat=32)
    with pytest.raises(ConfigError, match=rf"^skills\[{i}\]\.repeat = 32: skill {name}: {bound // 32 + 1:,} steps x 32 "):
        parse_robot(d)
