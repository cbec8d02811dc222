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
from tinydsm.codegen.render import configs_context, layouts_context, render, write_all
from tinydsm.config.robot import load_robot
from tinydsm.model.assessment import CANDIDATE_EXECUTIONS, MASTERY_WINDOW_MAX, RECHECK_AFTER_MAX
from tinydsm.model.layout import INT64, UINT8, UINT16, UINT32, Layout
from tinydsm.model.sas import POSE_SAMPLES
from tinydsm.toolchain.native_build import CSRC, INCLUDE_DIRS, STRICT_FLAGS, TARGET_FLAGS

COMPILERS = {"host": ("g++", STRICT_FLAGS), "arm": ("arm-none-eabi-g++", TARGET_FLAGS)}
SOURCES = sorted(CSRC.rglob("*.cpp"))
RUNTIME_INCLUDE = [CSRC / d for d in INCLUDE_DIRS]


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
    result = compile_cpp(which, source, [*RUNTIME_INCLUDE, tmp_path], tmp_path / "x.o")
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("which", COMPILERS)
@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_the_generated_layouts_compile_and_their_asserts_hold(tmp_path, which, policy):
    write_all(robot(policy), tmp_path)
    tu = tmp_path / "tu.cpp"
    tu.write_text('#include "dsm_layouts.hpp"\n#include "tinydsm_test.h"\n')
    result = compile_cpp(which, tu, [*RUNTIME_INCLUDE, tmp_path], tmp_path / "tu.o")
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("which", COMPILERS)
@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_the_generated_config_compiles_without_a_warning(tmp_path, which, policy):
    write_all(robot(policy), tmp_path)
    result = compile_cpp(which, tmp_path / "dsm_config.cpp", [*RUNTIME_INCLUDE, tmp_path], tmp_path / "config.o")
    assert result.returncode == 0, result.stderr


def _with_config_fields(config: Path, fields: dict[str, int]) -> None:
    """Set the rendered dsm_config.cpp's scalar config fields (c.<name> = <value>u;)."""
    text = config.read_text()
    for name, value in fields.items():
        line = re.search(rf"c\.{re.escape(name)} = \d+u;", text)
        assert line, f"the rendered config sets {name}"
        text = text.replace(line.group(0), f"c.{name} = {value}u;")
    config.write_text(text)


@pytest.mark.parametrize("edge", [dict(pose_samples=max(POSE_SAMPLES)),
                                  dict(candidate_executions=max(CANDIDATE_EXECUTIONS), mastery_passes=MASTERY_WINDOW_MAX,
                                       mastery_window=MASTERY_WINDOW_MAX, recheck_base_after=RECHECK_AFTER_MAX),
                                  dict(mastery_passes=1, mastery_window=MASTERY_WINDOW_MAX),
                                  dict(mastery_passes=2, mastery_window=2)], ids=str)
def test_a_config_at_the_edges_the_model_allows_builds(tmp_path, edge):
    """The step's config check (check_config, a static_assert of dsm_config.cpp) takes every
    pose_samples and [assessment] the model's config takes, up to each bound."""
    base = load_robot()
    rule = {k: v for k, v in edge.items() if k != "pose_samples"}
    robot = dataclasses.replace(base, pose_samples=edge.get("pose_samples", base.pose_samples),
                                assessment=dataclasses.replace(base.assessment, **rule))
    write_all(robot, tmp_path)
    cmd = [*compiler("host"), "-fsyntax-only", *(f"-I{d}" for d in [*RUNTIME_INCLUDE, tmp_path]),
           str(tmp_path / "dsm_config.cpp")]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("fields", [{"pose_samples": 0}, {"pose_samples": 2}, {"pose_samples": max(POSE_SAMPLES) + 2},
                                    {"assessment.candidate_executions": 0}, {"assessment.candidate_executions": 2},
                                    {"assessment.candidate_executions": max(CANDIDATE_EXECUTIONS) + 2},
                                    {"assessment.mastery_window": 0, "assessment.mastery_passes": 0},
                                    {"assessment.mastery_passes": 0},
                                    {"assessment.mastery_passes": 2},  # m > n = 1
                                    {"assessment.mastery_window": MASTERY_WINDOW_MAX + 1}], ids=str)
def test_a_sampling_or_assessment_the_model_refuses_fails_the_build(tmp_path, fields):
    """The same check refuses each value one past what the model allows (a generator bug)."""
    write_all(load_robot(), tmp_path)
    config = tmp_path / "dsm_config.cpp"
    _with_config_fields(config, fields)
    cmd = [*compiler("host"), "-fsyntax-only", *(f"-I{d}" for d in [*RUNTIME_INCLUDE, tmp_path]), str(config)]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode != 0
    assert "static assertion failed" in result.stderr and "check_config" in result.stderr


@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_a_plan_that_does_not_fit_its_image_fails_the_build(tmp_path, policy):
    """The step binds without checking the plan: the config's static_assert is that check."""
    write_all(robot(policy), tmp_path)
    config = tmp_path / "dsm_config.cpp"
    text = config.read_text()
    stats = re.search(r"c\.regions\.stats = (\d+)u;", text)
    assert stats, "the rendered config sets MemoryStats' offset"
    config.write_text(text.replace(stats.group(0), f"c.regions.stats = {int(stats.group(1)) + 1_000_000}u;"))
    result = compile_cpp("host", config, [*RUNTIME_INCLUDE, tmp_path], tmp_path / "config.o")
    assert result.returncode != 0
    assert "the region plan does not fit the image" in result.stderr


def test_a_row_struct_in_another_member_order_fails_the_build(tmp_path):
    """The plan's rows are aggregates: the order static_assert is what catches two members of
    one type swapped (slot and skill are both uint16), which would compile silently."""
    csrc = tmp_path / "csrc"
    shutil.copytree(CSRC, csrc)
    regions = csrc / "src" / "memory" / "regions.hpp"
    text = regions.read_text()
    slot = re.search(r"^    uint16_t slot; .*$", text, re.M).group(0)
    skill = re.search(r"^    uint16_t skill; .*$", text, re.M).group(0)
    regions.write_text(text.replace(slot, "@").replace(skill, slot).replace("@", skill))
    gen = tmp_path / "gen"
    write_all(robot("compact"), gen)
    result = compile_cpp("host", gen / "dsm_config.cpp", [*(csrc / d for d in INCLUDE_DIRS), gen], tmp_path / "config.o")
    assert result.returncode != 0
    assert "PlannedRecord's members in the order its rows name them" in result.stderr


@pytest.mark.parametrize("which", COMPILERS)
def test_a_code_left_unread_fails_the_build(tmp_path, which):
    """Every code type is [[nodiscard]]; TINYDSM_TRY is the way to pass one up."""
    tu = tmp_path / "tu.cpp"
    body = ('#include "result.hpp"\n'
            "tinydsm::StepError step();\n"
            "tinydsm::StepError twice() { TINYDSM_TRY(step()); return step(); }\n")
    tu.write_text(body)
    assert compile_cpp(which, tu, RUNTIME_INCLUDE, tmp_path / "tu.o").returncode == 0
    tu.write_text(body + "void ignored() { step(); }\n")
    result = compile_cpp(which, tu, RUNTIME_INCLUDE, tmp_path / "tu.o")
    assert result.returncode != 0 and "nodiscard" in result.stderr


def _compile_context(tmp_path: Path, context: dict) -> subprocess.CompletedProcess:
    (tmp_path / "dsm_layouts.hpp").write_text(render("dsm_layouts.hpp", context))
    tu = tmp_path / "tu.cpp"
    tu.write_text('#include "dsm_layouts.hpp"\n')
    return compile_cpp("arm", tu, [*RUNTIME_INCLUDE, tmp_path], tmp_path / "tu.o")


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


def _assert_failed(result: subprocess.CompletedProcess, message: str) -> bool:
    """The compile failed on the static_assert whose message is ``message`` (whole)."""
    return re.search(rf"static assertion failed: {re.escape(message)}$", result.stderr, re.M) is not None


def _renamed(struct, a: str, b: str):
    """``struct`` with fields ``a`` and ``b`` (of one type) trading names: a layout the compiler
    agrees with, whose members the runtime would read at each other's offsets."""
    names = {a: b, b: a}
    return dataclasses.replace(struct, fields=tuple(dataclasses.replace(f, name=names.get(f.name, f.name))
                                                    for f in struct.fields))


@pytest.mark.parametrize("struct, a, b, messages", [
    ("ArenaAllocator", "base", "size", ("arena base", "arena size")),
    ("ArenaAllocator", "top", "high_water", ("arena top", "arena high_water")),
    ("BuddyAllocator", "heap", "heap_bytes", ("buddy heap", "buddy heap_bytes")),
    ("BuddyAllocator", "min_shift", "top_order", ("buddy min_shift", "buddy top_order")),
    ("BuddyFreeLink", "next", "prev", ("free link next", "free link prev"))], ids=lambda v: str(v))
def test_an_allocator_header_the_runtime_reads_elsewhere_fails_the_build(tmp_path, struct, a, b, messages):
    """dsm_layouts.hpp pins the allocators' headers, which the runtime reads by its own offsets
    (memory/arena.hpp, buddy.hpp), to the model's layouts: two members trading places fail."""
    context = layouts_context(robot("paper"))
    context["structs"] = tuple(_renamed(s, a, b) if s.name == struct else s for s in context["structs"])
    result = _compile_context(tmp_path, context)
    assert result.returncode != 0
    for message in messages:
        assert _assert_failed(result, message), message


@pytest.mark.parametrize("change", ["size", "align", "arena header", "buddy order"])
def test_a_struct_or_header_size_that_disagrees_fails_the_build(tmp_path, change):
    """The size and alignment of every struct, the arena header's size and the buddy header's
    shape (its tree's place and its size, from top_order) are each pinned."""
    context = layouts_context(robot("paper"))
    structs = list(context["structs"])
    if change in ("size", "align"):
        first = structs[0]
        structs[0] = dataclasses.replace(first, **({"size": first.size + 4} if change == "size" else
                                                   {"align": first.align * 2}))
        messages = (f"{'sizeof' if change == 'size' else 'alignof'} {first.name}",)
    elif change == "arena header":
        at = next(j for j, s in enumerate(structs) if s.name == "ArenaAllocator")
        arena = structs[at]
        extra = dataclasses.replace(arena.fields[-1], name="spare", offset=arena.size)
        structs[at] = dataclasses.replace(arena, size=arena.size + 4, fields=(*arena.fields, extra))
        messages = ("arena header",)
    else:
        context["buddy_top_order"] += 1
        messages = ("buddy header", "buddy tree")
    context["structs"] = tuple(structs)
    result = _compile_context(tmp_path, context)
    assert result.returncode != 0
    for message in messages:
        assert _assert_failed(result, message), message


@pytest.mark.parametrize("change, message", [
    (dict(max_actuators=5), "the runtime's limits are the model's (program.RUNTIME_LIMITS)"),
    (dict(max_params=3), "the runtime's limits are the model's (program.RUNTIME_LIMITS)"),
    (dict(max_observations=4), "the runtime's limits are the model's (program.RUNTIME_LIMITS)"),
    (dict(n_actuators=5), "the runtime's limits are the model's (program.RUNTIME_LIMITS)"),
    (dict(candidate_executions_max=11), "the runtime's assessment and pose-sample bounds are the model's"),
    (dict(mastery_window_max=31), "the runtime's assessment and pose-sample bounds are the model's"),
    (dict(pose_samples_max=7), "the runtime's assessment and pose-sample bounds are the model's"),
    (dict(recheck_after_max=254), "the runtime's assessment and pose-sample bounds are the model's"),
    (dict(image_magic=0x4D53_4454 ^ 1), "image magic"),
    (dict(n_skills=6), "skill table"),
    ("stats swapped", "memory stats"), ("stats peak moved", "memory stats")], ids=str)
def test_a_config_header_whose_numbers_are_not_the_runtime_s_fails_the_build(tmp_path, change, message):
    """dsm_config.hpp holds the runtime's own limits, magic and record shapes equal to the
    model's (program.RUNTIME_LIMITS, the assessment bounds, AgentState, MemoryStats): a
    generator or runtime on its own side of any of them fails the build, naming it."""
    r = robot("paper")
    write_all(r, tmp_path)
    context = configs_context(r)
    if isinstance(change, str):  # MemoryStats' two words trade places, or peak alone moves (a u16 at 6)
        layouts = layouts_context(r)

        def moved(s):
            in_use, peak = s.fields
            spare = dataclasses.replace(peak, name="spare", ctype="uint16_t", offset=4)
            return dataclasses.replace(s, fields=(in_use, spare, dataclasses.replace(peak, ctype="uint16_t", offset=6)))

        layouts["structs"] = tuple(s if s.name != "MemoryStats" else _renamed(s, "in_use", "peak")
                                   if change == "stats swapped" else moved(s) for s in layouts["structs"])
        (tmp_path / "dsm_layouts.hpp").write_text(render("dsm_layouts.hpp", layouts))
    else:
        assert all(context[k] != v for k, v in change.items()), "each change is a change"
        context.update(change)
    (tmp_path / "dsm_config.hpp").write_text(render("dsm_config.hpp", context))
    tu = tmp_path / "tu.cpp"
    tu.write_text('#include "dsm_config.hpp"\n')
    cmd = [*compiler("host"), "-fsyntax-only", *(f"-I{d}" for d in [*RUNTIME_INCLUDE, tmp_path]), str(tu)]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode != 0
    assert _assert_failed(result, message), result.stderr[-2000:]


def test_a_header_for_another_runtime_abi_asks_to_be_regenerated(tmp_path):
    result = _compile_context(tmp_path, layouts_context(robot("paper"), abi=999))
    assert result.returncode != 0 and "regenerate" in result.stderr


def test_a_config_header_for_another_runtime_abi_asks_to_be_regenerated_beside_current_layouts(tmp_path):
    """dsm_config.hpp has its own guard: a stale one beside a regenerated dsm_layouts.hpp fails too."""
    r = robot("paper")
    write_all(r, tmp_path)
    (tmp_path / "dsm_config.hpp").write_text(render("dsm_config.hpp", configs_context(r, abi=999)))
    tu = tmp_path / "tu.cpp"
    tu.write_text('#include "dsm_config.hpp"\n')
    cmd = [*compiler("host"), "-fsyntax-only", *(f"-I{d}" for d in [*RUNTIME_INCLUDE, tmp_path]), str(tu)]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode != 0
    assert "regenerate: dsm_config.hpp was generated for runtime ABI 999" in result.stderr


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
        if path.suffix == ".h":
            # C has no fixed underlying type: a C header's enum names constants only, and no
            # struct field, parameter or return has its type (the codes cross as uint8_t)
            name = re.fullmatch(r"enum\s+(\w+)\s*", enum.group(0))
            assert name and len(re.findall(rf"\benum\s+{name[1]}\b", code)) == 1, enum.group(0)
            continue
        assert re.fullmatch(r"enum\s+(class\s+)?(\[\[nodiscard\]\]\s+)?\w+\s*:\s*u?int\d+_t\s*", enum.group(0)), enum.group(0)


# --- the C API's headers are C headers ------------------------------------------------------

C_COMPILERS = {"host": "gcc", "arm": "arm-none-eabi-gcc"}
C_FLAGS = ("-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic")
HEADERS = ("tinydsm.h", "tinydsm_test.h")


@pytest.mark.parametrize("which", C_COMPILERS)
@pytest.mark.parametrize("header", HEADERS)
def test_a_c_file_includes_the_api_header_without_a_warning(tmp_path, which, header):
    """A C11 translation unit (not C++) includes the header twice (the guard) and uses its
    names: the types, a code and a prototype."""
    cc = C_COMPILERS[which]
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} is not installed (scripts/toolchain installs it)")
    tu = tmp_path / "user.c"
    tu.write_text(f'#include "{header}"\n#include "{header}"\n\n'
                  "int user(uint8_t *image, const dsm_io *io, dsm_step_info *info);\n"
                  "int user(uint8_t *image, const dsm_io *io, dsm_step_info *info) {\n"
                  "    uint8_t e = dsm_step(image, dsm_image_bytes(), io, info);\n"
                  "    return e == DSM_OK ? 0 : (int)dsm_strerror(e)[0];\n"
                  "}\n")
    result = subprocess.run([cc, *C_FLAGS, f"-I{CSRC / 'include'}", "-c", str(tu), "-o", str(tmp_path / "user.o")],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""


def test_the_api_header_is_guarded_and_c_linkage_under_cplusplus():
    for name in HEADERS:
        lines = [ln.strip() for ln in (CSRC / "include" / name).read_text().splitlines()]
        directives = [ln for ln in lines if ln.startswith("#")]
        guard = name.upper().replace(".", "_")
        assert directives[:2] == [f"#ifndef {guard}", f"#define {guard}"], name
        assert directives[-1] == f"#endif /* {guard} */", name
        assert "#include <stdint.h>" in directives and '#ifdef __cplusplus' in directives, name
        assert lines.count('extern "C" {') == 1, name
