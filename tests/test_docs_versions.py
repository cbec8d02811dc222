"""The versions the docs quote, each that of the tool it names: rp2040js as package.json pins it,
unicorn as pyproject.toml requires it, the Pico SDK 2.x as the generated CMakeLists requires it,
and the Pico SDK and arm-none-eabi-gcc the firmware's sizes were measured with, as installed
(skipped without PICO_SDK_PATH, like the SDK build test that measures those sizes), and that
SDK's heap and stack reservations. OpenCV's is tests/link/test_link_docs.py's."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: The committed runs (docs/results.md and docs/results/) record what they were measured with.
CURRENT = [d for d in DOCS if d.name != "results.md"]


def _quoted(pattern: str, docs=CURRENT) -> list[tuple[str, str]]:
    return [(d.name, m) for d in docs for m in re.findall(pattern, " ".join(d.read_text().split()))]


def test_rp2040js_is_the_version_package_json_pins():
    pinned = json.loads((ROOT / "package.json").read_text())["dependencies"]["rp2040js"]
    locked = json.loads((ROOT / "package-lock.json").read_text())["packages"]["node_modules/rp2040js"]["version"]
    assert pinned == locked
    quoted = _quoted(r"rp2040js (\d+\.\d+\.\d+)")
    assert quoted and {v for _, v in quoted} == {pinned}, quoted


def test_unicorn_is_the_version_pyproject_requires():
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    least = next(re.fullmatch(r"unicorn>=([\d.]+)", d).group(1) for d in deps if d.startswith("unicorn"))
    quoted = _quoted(r"unicorn (\d+\.\d+(?:\.\d+)?)")
    assert quoted and {v for _, v in quoted} == {least}, quoted


def test_the_sdk_major_version_is_the_one_the_project_requires():
    cmake = (ROOT / "tinydsm" / "codegen" / "templates" / "pico" / "CMakeLists.txt.j2").read_text()
    major = int(re.search(r"if\(PICO_SDK_VERSION_MAJOR LESS (\d+)\)", cmake).group(1))
    assert f"this project needs {major}.x" in cmake
    quoted = _quoted(r"Pico SDK (\d+)\.x", DOCS)
    assert len(quoted) >= 3 and {int(v) for _, v in quoted} == {major}, quoted


SDK = os.environ.get("PICO_SDK_PATH")


@pytest.mark.skipif(SDK is None, reason="PICO_SDK_PATH is not set: the SDK the firmware was measured with is not here")
def test_the_sdk_and_compiler_the_sizes_were_measured_with_are_these():
    """docs/generate.md, docs/target.md and docs/hil.md quote the SDK (and generate.md the
    compiler) of the builds whose sizes and runs they give: tests/codegen/test_generate_sdk.py
    and the HIL benches measure them with this SDK, so a quoted version must be it."""
    text = (Path(SDK) / "pico_sdk_version.cmake").read_text()
    version = ".".join(re.search(rf"set\(PICO_SDK_VERSION_{k} (\d+)\)", text).group(1)
                       for k in ("MAJOR", "MINOR", "REVISION"))
    quoted = _quoted(r"SDK (\d+\.\d+\.\d+)")
    assert len(quoted) >= 4 and {v for _, v in quoted} == {version}, f"PICO_SDK_PATH is {version}: {quoted}"
    if shutil.which("arm-none-eabi-gcc") is None:
        pytest.skip("no arm-none-eabi-gcc")
    gcc = subprocess.run(["arm-none-eabi-gcc", "-dumpversion"], capture_output=True, text=True, check=True).stdout
    quoted = _quoted(r"arm-none-eabi-gcc (\d+\.\d+)")
    assert quoted and {v for _, v in quoted} == {".".join(gcc.strip().split(".")[:2])}, (gcc, quoted)


@pytest.mark.skipif(SDK is None, reason="PICO_SDK_PATH is not set: the SDK's reservations cannot be read")
def test_the_sdk_s_heap_and_stack_are_the_ones_quoted():
    """docs/generate.md's "the 2 KiB heap and 2 KiB stack reservations" are the RP2040 platform's
    defaults in this SDK; the stack's is tinydsm.config.rp2040.STACK_BYTES too."""
    from tinydsm.config import rp2040

    platform = (Path(SDK) / "src" / "rp2040" / "pico_platform" / "include" / "pico" / "platform.h").read_text()
    size = {k: int(re.search(rf"#define PICO_{k}_SIZE _u\((0x[0-9a-fA-F]+)\)", platform).group(1), 16)
            for k in ("HEAP", "STACK")}
    assert size["STACK"] == rp2040.STACK_BYTES
    text = " ".join((ROOT / "docs" / "generate.md").read_text().split())
    assert (f"the {size['HEAP'] // 1024} KiB heap and {size['STACK'] // 1024} KiB stack reservations come on top"
            in text and f".bss` and the {size['HEAP'] // 1024} KiB heap in the RP2040's" in text)
