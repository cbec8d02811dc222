"""The runtime and the generated headers compile without a warning under both compilers:
the host g++ (the cffi build's flags) and arm-none-eabi-g++ for the Cortex-M0+; the
static_asserts of dsm_layouts.hpp hold on the target for both memory policies, and fail
when a layout or the ABI disagrees. The runtime's sources keep the constraints of the
device: no float, no exceptions, no RTTI, no heap, fixed-size enums."""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from tinydsm.codegen.layouts import structs_of
from tinydsm.codegen.render import layouts_context, render, write_all
from tinydsm.config.robot import load_robot
from tinydsm.model.layout import INT64, UINT8, UINT16, UINT32, Layout
from tinydsm.toolchain.native_build import CSRC, STRICT_FLAGS, TARGET_FLAGS

COMPILERS = {"host": ("g++", STRICT_FLAGS), "arm": ("arm-none-eabi-g++", TARGET_FLAGS)}
SOURCES = sorted(CSRC.rglob("*.cpp"))


def compiler(which: str) -> list[str]:
    cc, flags = COMPILERS[which]
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} is not installed (scripts/toolchain installs it)")
    return [cc, *flags]


def compile_cpp(which: str, source: Path, include: list[Path], out: Path) -> subprocess.CompletedProcess:
    cmd = [*compiler(which), *(f"-I{d}" for d in include), "-c", str(source), "-o", str(out)]
    return subprocess.run(cmd, capture_output=True, text=True)


def robot(policy: str):
    r = load_robot()
    return dataclasses.replace(r, memory=dataclasses.replace(r.memory, policy=policy))


@pytest.mark.parametrize("which", COMPILERS)
@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.relative_to(CSRC).as_posix())
def test_every_runtime_source_compiles_without_a_warning(tmp_path, which, source):
    write_all(load_robot(), tmp_path)  # the learners read their records' offsets from dsm_layouts.hpp
    result = compile_cpp(which, source, [CSRC, tmp_path], tmp_path / "x.o")
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("which", COMPILERS)
@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_the_generated_layouts_compile_and_their_asserts_hold(tmp_path, which, policy):
    write_all(robot(policy), tmp_path)
    tu = tmp_path / "tu.cpp"
    tu.write_text('#include "dsm_layouts.hpp"\n#include "dsm_api.hpp"\n')
    result = compile_cpp(which, tu, [CSRC, tmp_path], tmp_path / "tu.o")
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("which", COMPILERS)
@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_the_generated_config_compiles_without_a_warning(tmp_path, which, policy):
    write_all(robot(policy), tmp_path)
    result = compile_cpp(which, tmp_path / "dsm_config.cpp", [CSRC, tmp_path], tmp_path / "config.o")
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_a_plan_that_does_not_fit_its_image_fails_the_build(tmp_path, policy):
    """The step binds without checking the plan: the config's static_assert is that check."""
    write_all(robot(policy), tmp_path)
    config = tmp_path / "dsm_config.cpp"
    text = config.read_text()
    stats = re.search(r"c\.regions\.stats = (\d+)u;", text)
    assert stats, "the rendered config sets MemoryStats' offset"
    config.write_text(text.replace(stats.group(0), f"c.regions.stats = {int(stats.group(1)) + 1_000_000}u;"))
    result = compile_cpp("host", config, [CSRC, tmp_path], tmp_path / "config.o")
    assert result.returncode != 0
    assert "the region plan does not fit the image" in result.stderr


def _compile_context(tmp_path: Path, context: dict) -> subprocess.CompletedProcess:
    (tmp_path / "dsm_layouts.hpp").write_text(render("dsm_layouts.hpp", context))
    tu = tmp_path / "tu.cpp"
    tu.write_text('#include "dsm_layouts.hpp"\n')
    return compile_cpp("arm", tu, [CSRC, tmp_path], tmp_path / "tu.o")


def test_nested_structs_and_arrays_match_the_target_compiler(tmp_path):
    inner = Layout("Inner", [("a", UINT8), ("b", UINT16, 3)])
    outer = Layout("Outer", [("flag", UINT8), ("pair", inner, 2), ("wide", INT64), ("tail", UINT8), ("w", UINT32)])
    context = layouts_context(robot("compact"))
    context.update(structs=structs_of((inner, outer)), names=["Inner", "Outer"], buddy_top_order=None)
    result = _compile_context(tmp_path, context)
    assert result.returncode == 0, result.stderr
    assert (outer.offset("pair"), outer.offset("wide"), outer.size, outer.align) == (2, 24, 40, 8)


def test_a_layout_that_disagrees_with_the_compiler_fails_the_build(tmp_path):
    context = layouts_context(robot("compact"))
    first = context["structs"][0]
    moved = dataclasses.replace(first.fields[1], offset=first.fields[1].offset + 4)
    context["structs"] = (dataclasses.replace(first, fields=(first.fields[0], moved, *first.fields[2:])),
                          *context["structs"][1:])
    result = _compile_context(tmp_path, context)
    assert result.returncode != 0
    assert f"offsetof {first.name}.{first.fields[1].name}" in result.stderr


def test_a_header_for_another_runtime_abi_asks_to_be_regenerated(tmp_path):
    result = _compile_context(tmp_path, layouts_context(robot("paper"), abi=999))
    assert result.returncode != 0 and "regenerate" in result.stderr


# --- the device's constraints, in the sources ----------------------------------------------

RUNTIME_FILES = sorted(p for p in CSRC.rglob("*") if p.suffix in (".h", ".hpp", ".cpp"))
FORBIDDEN = re.compile(r"\b(float|double|throw|try|catch|dynamic_cast|typeid|new|delete|malloc|calloc|realloc"
                       r"|__int128)\b")


def code_only(text: str) -> str:
    """The source without comments and string literals."""
    return re.sub(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\])*"', " ", text, flags=re.S)


@pytest.mark.parametrize("path", RUNTIME_FILES, ids=lambda p: p.relative_to(CSRC).as_posix())
def test_the_runtime_uses_no_float_exception_rtti_or_heap(path):
    code = code_only(path.read_text())
    assert not FORBIDDEN.findall(code)
    for enum in re.finditer(r"\benum\b[^;{]*", code):
        assert re.fullmatch(r"enum\s+(class\s+)?\w+\s*:\s*u?int\d+_t\s*", enum.group(0)), enum.group(0)


def test_the_api_header_has_no_preprocessor_lines():
    assert not [ln for ln in (CSRC / "dsm_api.h").read_text().splitlines() if ln.lstrip().startswith("#")]
