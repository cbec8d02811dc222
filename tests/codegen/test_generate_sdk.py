"""The generated project builds with a stock Pico SDK 2.x (PICO_SDK_PATH: a checkout kept
outside the repository), warning-free with -DTINYDSM_WERROR=ON, and its DSM image in the
ELF is the memory model's total. The sizes the docs quote for the firmware (text, data, bss,
dsm_image: the tables headed "SDK firmware build" in docs/generate.md and docs/target.md)
are the ones measured here, so a stale figure fails.

The firmware links the C API (tinydsm.h) and no unit-test hook (tinydsm_test.h): the ELF's
symbols are checked. Without PICO_SDK_PATH the build test skips, saying why; the configure-without-SDK check
needs only cmake, and the docs' tables are checked for their builds without either."""

from __future__ import annotations

import dataclasses
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from elftools.elf.elffile import ELFFile

from tinydsm.codegen.pico import FIRMWARE_RAM_BYTES, RUNTIME_CALLS, render_project
from tinydsm.codegen.render import GENERATOR
from tinydsm.model.agent import memory_map
from tinydsm.toolchain import target_build
from tinydsm.toolchain.c_api import HEADER, functions, unit_hooks
from tinydsm.cli import main
from tinydsm.cli.commands.generate import MANIFEST, manifest_text, write_project
from tinydsm.config.robot import load_robot
from tinydsm.plan.scale import with_copies
from tinydsm.plan.report import budget_report

SDK = os.environ.get("PICO_SDK_PATH")
ROOT = Path(__file__).resolve().parents[2]
#: The docs that quote the firmware's sizes.
DOCS = (ROOT / "docs" / "generate.md", ROOT / "docs" / "target.md")
#: The lighting robot: an LED on PWM, a brightness sensor on the ADC, LB and SOS.
LED_ROBOT = ROOT / "examples" / "led-robot.toml"
#: The builds measured: (the config, None for the built-in one; copies of ML added; [firmware] log).
BUILDS = {"millirobot": (None, 0, "usb"), "millirobot-log-link": (None, 0, "link"), "1000-skills": (None, 995, "usb"),
          "led-robot": (LED_ROBOT, 0, "usb")}
_HEADER = "| SDK firmware build | text B | data B | bss B | dsm_image B |"
_ROW = re.compile(r"^\| `(?P<build>[\w-]+)` \| (?P<text>[\d,]+) \| (?P<data>[\d,]+) \| (?P<bss>[\d,]+) \| "
                  r"(?P<dsm_image>[\d,]+) \|$")


def quoted_sizes() -> list[tuple[str, str, dict[str, int]]]:
    """Every row of the docs' "SDK firmware build" tables: (doc, build, sizes)."""
    rows = []
    for doc in DOCS:
        lines = doc.read_text().splitlines()
        for i, line in enumerate(lines):
            if line.strip() != _HEADER:
                continue
            for row in (line.strip() for line in lines[i + 2:]):
                if not row.startswith("|"):
                    break
                match = _ROW.match(row)
                assert match, f"{doc.name}: a row of the firmware sizes table is not `build` | n | n | n | n: {row}"
                sizes = {k: int(v.replace(",", "")) for k, v in match.groupdict().items() if k != "build"}
                rows.append((doc.name, match["build"], sizes))
    return rows


def test_the_docs_quote_sizes_of_measured_builds_only():
    rows = quoted_sizes()
    assert {doc for doc, _, _ in rows} == {d.name for d in DOCS}
    assert {build for doc, build, _ in rows if doc == "generate.md"} == set(BUILDS)
    assert all(build in BUILDS for _, build, _ in rows)


def test_werror_is_the_user_s_choice():
    cmake = render_project(load_robot())["CMakeLists.txt"].decode()
    assert 'option(TINYDSM_WERROR "treat the firmware\'s own warnings as errors" OFF)' in cmake
    code = [line for line in cmake.splitlines() if not line.lstrip().startswith("#")]
    assert [line for line in code if "-Werror" in line] == [
        "set(TINYDSM_STRICT -Wall -Wextra $<$<BOOL:${TINYDSM_WERROR}>:-Werror> "
        "$<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti>)"]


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


@pytest.mark.skipif(SDK is None or shutil.which("cmake") is None, reason="no PICO_SDK_PATH or no cmake")
@pytest.mark.parametrize("how", ["config", "cmake"])
def test_a_board_of_another_chip_stops_the_configure_with_a_message(tmp_path, how):
    """The budget, the watchdog's range and the pins are the RP2040's: a Pico 2 (an RP2350
    board), from [pins] board or from -DPICO_BOARD, must not build another chip's firmware."""
    config = tmp_path / "robot.toml"
    config.write_text((ROOT / "tinydsm" / "configs" / "millirobot.toml").read_text()
                      + ('\n[pins]\nboard = "pico2"\n' if how == "config" else ""))
    assert main(["generate", "--config", str(config), "-o", str(tmp_path / "fw")]) == 0
    define = ["-DPICO_BOARD=pico2"] if how == "cmake" else []
    result = subprocess.run(["cmake", "-S", str(tmp_path / "fw"), "-B", str(tmp_path / "build"), *define],
                            capture_output=True, text=True, env={**os.environ, "PICO_SDK_PATH": SDK})
    assert result.returncode != 0
    assert "PICO_BOARD pico2 builds for PICO_PLATFORM rp2350-arm-s; this firmware is the RP2040's" in \
        " ".join(result.stderr.split())


def _store_for(robot):
    """The default [persist] store, or, for an image too large for it, two erase groups at the
    end of the flash (a snapshot of 1,000 skills takes whole sectors: 26 of them)."""
    from tinydsm.model.params import FLASH_BYTES, PersistConfig
    from tinydsm.model.persist import SECTOR
    from tinydsm.model.persist import min_sectors

    sectors = min_sectors(budget_report(memory_map(robot)).total_bytes)  # as tinydsm scale writes it
    if sectors <= robot.persist.sectors:
        return robot.persist
    return PersistConfig(offset=FLASH_BYTES - sectors * SECTOR, sectors=sectors, every_steps=robot.persist.every_steps)


def _symbol_names(elf: Path) -> set[str]:
    """Every symbol name of the ELF's symbol table."""
    with elf.open("rb") as f:
        return {s.name for s in ELFFile(f).get_section_by_name(".symtab").iter_symbols()}


def _flash_end(elf: Path) -> int:
    """The flash offset where the firmware ends: the linker's __flash_binary_end, less XIP_BASE."""
    with open(elf, "rb") as fh:
        symtab = ELFFile(fh).get_section_by_name(".symtab")
        return symtab.get_symbol_by_name("__flash_binary_end")[0]["st_value"] - 0x1000_0000


def _main_ram(elf: Path) -> int:
    """The bytes the ELF's sections take in the RP2040's 256 KiB main SRAM (vector table, .data,
    .bss, heap: what the SDK's linker script puts there; the stacks are in the scratch banks)."""
    from tinydsm.config import rp2040

    with elf.open("rb") as f:
        return sum(s["sh_size"] for s in ELFFile(f).iter_sections()
                   if s["sh_flags"] & 2 and rp2040.SRAM_BASE <= s["sh_addr"] < rp2040.SCRATCH_X_BASE)


def _size(elf: Path) -> dict[str, int]:
    """arm-none-eabi-size's text, data and bss of ``elf``."""
    out = subprocess.run(["arm-none-eabi-size", str(elf)], capture_output=True, text=True, check=True).stdout
    print(out)  # reported with -s
    text, data, bss = out.splitlines()[1].split()[:3]
    return {"text": int(text), "data": int(data), "bss": int(bss)}


@pytest.mark.skipif(SDK is None, reason="PICO_SDK_PATH is not set: no Pico SDK to build the firmware with "
                                        "(a 2.x checkout outside the repository; docs/generate.md)")
@pytest.mark.parametrize("build", sorted(BUILDS))
def test_the_firmware_builds_with_the_pico_sdk(tmp_path, build):
    sdk = Path(SDK).resolve()
    assert not sdk.is_relative_to(ROOT), "the Pico SDK must be checked out outside the repository"
    if shutil.which("arm-none-eabi-gcc") is None or shutil.which("cmake") is None:
        pytest.skip("no arm-none-eabi-gcc or cmake")
    out, build_dir = tmp_path / "fw", tmp_path / "build"
    path, copies, log = BUILDS[build]
    robot = with_copies(load_robot(path), "ML", copies) if copies else load_robot(path)
    robot = dataclasses.replace(robot, firmware=dataclasses.replace(robot.firmware, log=log))
    robot = dataclasses.replace(robot, persist=_store_for(robot))
    files = render_project(robot)
    files[MANIFEST] = manifest_text(files, GENERATOR, robot.name).encode()
    write_project(files, out)
    # no picotool here: the ELF, bin and hex are built, the UF2 is not
    no_picotool = [] if shutil.which("picotool") else ["-DPICO_NO_PICOTOOL=1"]
    subprocess.run(["cmake", "-S", str(out), "-B", str(build_dir), "-DTINYDSM_WERROR=ON", *no_picotool],
                   check=True, capture_output=True, text=True, env={**os.environ, "PICO_SDK_PATH": str(sdk)})
    result = subprocess.run(["cmake", "--build", str(build_dir), "-j2"], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    assert "warning" not in result.stdout + result.stderr  # the firmware's own sources too
    elf = build_dir / f"{robot.name}_firmware.elf"
    symbols = _symbol_names(elf)
    # the C API it links: the calls its sources make, and no more than the core's flash is measured on
    api = {f.name for f in functions((HEADER,))}
    core = _symbol_names(target_build.build(robot, unit_hooks=False, api=RUNTIME_CALLS).elf) & api
    assert set(RUNTIME_CALLS) <= symbols & api <= core, sorted(symbols & api)
    # the drivers of its body: the LED's PWM (led.cpp) and the ADC's (hardware_adc) only where it has them
    assert ("adc_init" in symbols) == (path == LED_ROBOT)
    assert path != LED_ROBOT or {"_ZN7tinydsm8firmware7led_setEml", "_ZN7tinydsm8firmware7actuateEPK11dsm_command"} <= symbols
    assert symbols & set(unit_hooks()) == set(), "the firmware links a unit-test hook"
    measured = {**_size(elf), "dsm_image": _object_sizes(elf, "dsm_image")[0]}
    assert _object_sizes(elf, "dsm_image") == [budget_report(memory_map(robot)).total_bytes]
    # the firmware's own RAM beside the image is within the bound generate refuses an image by
    own_ram = _main_ram(elf) - measured["dsm_image"]
    assert own_ram <= FIRMWARE_RAM_BYTES[log], own_ram
    # the snapshot store lies past the firmware in flash (the boot refuses otherwise)
    assert _flash_end(elf) <= robot.persist.offset, f"the firmware ends at {_flash_end(elf):#x}, past the store"
    quoted = [(doc, sizes) for doc, name, sizes in quoted_sizes() if name == build]
    assert quoted, f"the docs quote no sizes of {build}"
    for doc, sizes in quoted:
        assert sizes == measured, f"{doc} quotes {sizes} for {build}; measured {measured}: update the docs"
