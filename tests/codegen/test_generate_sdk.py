"""The generated project builds with a stock Pico SDK 2.x (PICO_SDK_PATH: a checkout kept
outside the repository), and its DSM image in the ELF is the memory model's total.

Without PICO_SDK_PATH the build test skips, saying why; the configure-without-SDK check
needs only cmake."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from elftools.elf.elffile import ELFFile

from codegen.pico import render_project
from codegen.render import GENERATOR
from tinydsm.agent import memory_map
from tinydsm.cli import main
from tinydsm.commands.generate import MANIFEST, manifest_text, write_project
from tinydsm.config import load_robot
from tinydsm.scale import with_copies

SDK = os.environ.get("PICO_SDK_PATH")
ROOT = Path(__file__).resolve().parents[2]


def _object_sizes(elf: Path, name: str) -> list[int]:
    """Sizes of the data objects called ``name``, plain or in a (anonymous) namespace."""
    with open(elf, "rb") as fh:
        symtab = ELFFile(fh).get_section_by_name(".symtab")
        return [s["st_size"] for s in symtab.iter_symbols() if s["st_info"]["type"] == "STT_OBJECT"
                and (s.name == name or s.name.endswith(f"{len(name)}{name}E"))]


@pytest.mark.skipif(shutil.which("cmake") is None, reason="no cmake")
def test_without_the_sdk_configuring_stops_with_a_message(tmp_path):
    assert main(["generate", "-o", str(tmp_path / "fw")]) == 0
    env = {k: v for k, v in os.environ.items() if k != "PICO_SDK_PATH"}
    result = subprocess.run(["cmake", "-S", str(tmp_path / "fw"), "-B", str(tmp_path / "build")],
                            capture_output=True, text=True, env=env)
    assert result.returncode != 0 and "PICO_SDK_PATH is not set" in result.stderr


@pytest.mark.skipif(SDK is None, reason="PICO_SDK_PATH is not set: no Pico SDK to build the firmware with "
                                        "(a 2.x checkout outside the repository; docs/generate.md)")
@pytest.mark.parametrize("copies", [0, 995], ids=["millirobot", "1000-skills"])
def test_the_firmware_builds_with_the_pico_sdk(tmp_path, copies):
    sdk = Path(SDK).resolve()
    assert not sdk.is_relative_to(ROOT), "the Pico SDK must be checked out outside the repository"
    if shutil.which("arm-none-eabi-gcc") is None or shutil.which("cmake") is None:
        pytest.skip("no arm-none-eabi-gcc or cmake")
    out, build = tmp_path / "fw", tmp_path / "build"
    robot = with_copies(load_robot(), "ML", copies)
    files = render_project(robot)
    files[MANIFEST] = manifest_text(files, GENERATOR, robot.name).encode()
    write_project(files, out)
    # no picotool here: the ELF, bin and hex are built, the UF2 is not
    no_picotool = [] if shutil.which("picotool") else ["-DPICO_NO_PICOTOOL=1"]
    subprocess.run(["cmake", "-S", str(out), "-B", str(build), *no_picotool], check=True, capture_output=True,
                   text=True, env={**os.environ, "PICO_SDK_PATH": str(sdk)})
    result = subprocess.run(["cmake", "--build", str(build), "-j2"], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    assert "warning" not in result.stdout + result.stderr  # the firmware's own sources too
    elf = build / "millirobot_firmware.elf"
    size = subprocess.run(["arm-none-eabi-size", str(elf)], capture_output=True, text=True, check=True).stdout
    print(size)  # reported with -s
    assert _object_sizes(elf, "dsm_image") == [memory_map(robot).report().total_bytes]
