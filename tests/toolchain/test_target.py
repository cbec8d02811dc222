"""The target and its checks: the bare RP2040 image links and keeps the whole C API; the
ARMv6-M and no-heap checks pass on it and fail on code that breaks them; the ELF sizes and
symbol sizes are the linker's; unicorn runs the image as the RP2040 would (startup, AAPCS,
faults, runaways); the cycle table weighs the M0+'s instructions; the stack is measured."""

from __future__ import annotations

import shutil
import struct
import subprocess

import pytest

from tinydsm.codegen.abi import RUNTIME_ABI
from tinydsm.toolchain.cycles import SDK_DIVIDE_CYCLES, block_cost, instruction_cycles
from tinydsm.toolchain.target import Target, TargetFault
from tinydsm.config import rp2040
from tinydsm.toolchain import target_build as tb
from tinydsm.toolchain.armv6m import ArchError, check_armv6m, foreign_instructions
from tinydsm.toolchain.c_api import functions
from tinydsm.config.robot import load_robot
from tinydsm.toolchain.elf import (
    HeapError,
    check_no_heap,
    elf_sizes,
    elf_symbol_address,
    elf_symbol_size,
    elf_symbols,
)
from tinydsm.model.rng import Rng
from tinydsm.toolchain.stack_bound import StackGraph, stack_graph

# -- the cycle table ------------------------------------------------------------------------


@pytest.mark.parametrize("hw, cycles", [
    (0x1840, 1),  # adds r0, r0, r1
    (0x4348, 1),  # muls r0, r1 (the RP2040's single-cycle multiplier)
    (0x6808, 2),  # ldr r0, [r1]
    (0x9001, 2),  # str r0, [sp, #4]
    (0x4a02, 2),  # ldr r2, [pc, #8]
    (0xb510, 3),  # push {r4, lr}
    (0xbcf0, 5),  # pop {r4-r7}
    (0xbd10, 4),  # pop {r4, pc}
    (0xc80e, 4),  # ldmia r0!, {r1, r2, r3}
    (0x4770, 2),  # bx lr
    (0x4798, 2),  # blx r3
    (0x4687, 2),  # mov pc, r0
    (0x4687 & ~0x80, 1),  # mov r7, r0
    (0xe7fe, 2),  # b .
    (0xd0fe, 1),  # beq . (not taken; taken is the next block's business)
])
def test_the_cycle_table(hw, cycles):
    assert instruction_cycles(hw) == cycles


def test_a_block_costs_its_instructions_and_names_its_branch_target():
    # movs r0, #0; bl <+0>; beq <back 4>
    code = struct.pack("<HHHH", 0x2000, 0xF000, 0xF800, 0xD0FC)
    cost = block_cost(code, 0x1000_0000)
    assert (cost.instructions, cost.cycles) == (3, 1 + 3 + 1)
    assert cost.branch_target == 0x1000_0006 + 4 - 8
    assert block_cost(struct.pack("<H", 0x4770), 0).branch_target is None


def test_a_taken_branch_costs_one_cycle_more(target):
    # r1 = 0; do { r1 += 1 } while (r1 != r0); return r1  -- hand-assembled, run from SRAM
    code = struct.pack("<6H", 0x2100, 0x3101, 0x4281, 0xD1FC, 0x0008, 0x4770)
    addr = target.alloc(len(code))
    target.write(addr, code)
    target.symbols["count_to"] = addr
    try:
        for n in (1, 3, 10):
            assert target.call("count_to", n)[0] == n
            # movs; n x (adds, cmp, bne), n - 1 of them taken; movs; bx lr
            assert (target.last.instructions, target.last.cycles) == (3 + 3 * n, 1 + 3 * n + (n - 1) + 1 + 2)
    finally:
        del target.symbols["count_to"]
        target.release_all()
    assert target.lib.dsm_runtime_abi() == RUNTIME_ABI
    assert (target.last.instructions, target.last.cycles) == (2, 3)  # movs r0, #RUNTIME_ABI; bx lr


# -- the image ------------------------------------------------------------------------------


def test_the_image_keeps_every_c_api_function(target_build):
    symbols = elf_symbols(target_build.elf)
    for fn in functions():
        assert symbols[fn.name].defined and symbols[fn.name].kind == "STT_FUNC", fn.name
        assert symbols[fn.name].address & 1  # Thumb


def test_the_image_is_cached_by_its_inputs(target_build, tmp_path):
    assert tb.build(load_robot()).key == target_build.key
    probe = tmp_path / "probe.cpp"
    probe.write_text('extern "C" int probe_k(void) { return 7; }\n')
    other = tb.build(load_robot(), extra_sources=(probe,), keep=("probe_k",))
    assert other.key != target_build.key
    assert Target(other.elf).call("probe_k")[0] == 7


def test_the_image_is_armv6m_only_and_has_no_heap(target_build):
    assert foreign_instructions(target_build.elf) == []
    check_armv6m(target_build.elf)
    check_no_heap(target_build.elf)


def _compile(tmp_path, source: str, *flags: str):
    if not tb.available():
        pytest.skip(f"{tb.CXX} is not installed (scripts/toolchain installs it)")
    src = tmp_path / "x.cpp"
    src.write_text(source)
    obj = tmp_path / "x.o"
    subprocess.run([tb.CXX, "-mthumb", "-Os", *flags, "-c", str(src), "-o", str(obj)], check=True)
    return obj


V7 = """extern "C" unsigned f(unsigned a, unsigned b) { return a / b + (a ? __builtin_clz(a) : 0); }
extern "C" unsigned long long g(unsigned a, unsigned b) { return (unsigned long long)a * b; }
extern "C" int h(int a) { return a ? a : 3; }
"""


def test_the_armv6m_check_fails_on_v7m_code(tmp_path):
    obj = _compile(tmp_path, V7, "-mcpu=cortex-m3")
    found = {i.text.split()[0] for i in foreign_instructions(obj)}
    assert {"udiv", "clz", "umull"} <= found
    with pytest.raises(ArchError, match="udiv"):
        check_armv6m(obj)
    check_armv6m(_compile(tmp_path, V7, "-mcpu=cortex-m0plus"))  # the same code for the M0+ passes


MIXED = """.syntax unified
.cpu cortex-m0plus
.thumb
.global f
.thumb_func
f:
  .inst.w 0xfbb0f1f1
  .inst.n 0xb108
  bx lr
"""


def test_the_armv6m_check_reads_encodings_not_build_attributes(tmp_path):
    if not tb.available():
        pytest.skip(f"{tb.CXX} is not installed (scripts/toolchain installs it)")
    (tmp_path / "m.s").write_text(MIXED)  # tagged v6-M, holding udiv and cbz
    subprocess.run([tb.CXX, "-c", str(tmp_path / "m.s"), "-o", str(tmp_path / "m.o")], check=True)
    assert [i.text.split()[0] for i in foreign_instructions(tmp_path / "m.o")] == ["udiv", "cbz"]


MALLOC = '#include <stdlib.h>\nextern "C" void* leak(unsigned n) { return malloc(n); }\n'
NEW = 'extern "C" int* leak(void) { return new int(3); }\n'


@pytest.mark.parametrize("source, name", [(MALLOC, "malloc"), (NEW, "_Znwj")])
def test_the_heap_check_fails_on_an_allocating_object(tmp_path, source, name):
    obj = _compile(tmp_path, source, "-mcpu=cortex-m0plus", "-fno-exceptions")
    with pytest.raises(HeapError, match=name):
        check_no_heap(obj)


def _own_cache(tmp_path, target_build):
    """A build cache of the test's own, holding the session image's runtime objects
    (object_cache): a build there compiles only its rendered and extra sources."""
    root, objects = tmp_path / "b", target_build.dir.parent / "objects"
    if objects.is_dir():
        shutil.copytree(objects, root / "objects")
    return root


@pytest.mark.parametrize("source, name", [(MALLOC, "malloc"), (NEW, "_Znwj")])
def test_an_allocating_image_fails_to_link(tmp_path, target_build, source, name):
    (tmp_path / "leak.cpp").write_text(source)
    root = _own_cache(tmp_path, target_build)
    with pytest.raises(HeapError, match=name) as err:
        tb.build(load_robot(), extra_sources=(tmp_path / "leak.cpp",), keep=("leak",), root=root)
    assert name in err.value.names
    assert not list(root.glob("*/image.elf"))  # nothing half-built in the cache


def test_a_static_constructor_fails_the_link(tmp_path, target_build):
    src = tmp_path / "ctor.cpp"
    src.write_text('extern "C" unsigned probe_seed(void);\nunsigned g = probe_seed();\n'
                   'extern "C" unsigned probe_seed(void) { return g + 1; }\n')
    with pytest.raises(subprocess.CalledProcessError) as err:
        tb.build(load_robot(), extra_sources=(src,), keep=("probe_seed", "g"), root=_own_cache(tmp_path, target_build))
    assert "static constructor" in err.value.stderr


PROBE = """#include <stdint.h>
extern "C" {
uint32_t probe_data[3] = {0x12345678u, 2u, 3u};
uint32_t probe_bss[5];
uint32_t probe_read(uint32_t i) { return probe_data[i % 3] + probe_bss[i % 5]; }
}
"""


@pytest.fixture(scope="module")
def probe_build(tmp_path_factory):
    if not tb.available():
        pytest.skip(f"{tb.CXX} is not installed (scripts/toolchain installs it)")
    src = tmp_path_factory.mktemp("probe") / "probe.cpp"
    src.write_text(PROBE)
    return tb.build(load_robot(), extra_sources=(src,), keep=("probe_read", "probe_data", "probe_bss"))


def test_the_sizes_are_the_linkers(probe_build, target_build):
    sizes, plain = elf_sizes(probe_build.elf), elf_sizes(target_build.elf)
    assert (sizes.data - plain.data, sizes.bss - plain.bss) == (12, 20)
    assert elf_symbol_size(probe_build.elf, "probe_bss") == 20
    assert elf_symbol_size(probe_build.elf, "probe_data") == 12
    assert sizes.flash == sizes.text + sizes.rodata + sizes.data > plain.flash
    assert sizes.static_ram == sizes.data + sizes.bss
    out = subprocess.run(["arm-none-eabi-size", "-A", str(probe_build.elf)], capture_output=True, text=True,
                         check=True).stdout
    table = {ln.split()[0]: int(ln.split()[1]) for ln in out.splitlines() if ln.startswith(".")}
    assert table[".data"] == sizes.data and table[".bss"] == sizes.bss
    assert table[".text"] + table.get(".ARM.exidx", 0) == sizes.text and table.get(".rodata", 0) == sizes.rodata


DIVIDE = 'extern "C" unsigned probe_div(unsigned a, unsigned b) { return a / b + 1; }\n'


def test_the_sdk_divider_model_charges_a_division_its_cost(tmp_path_factory):
    if not tb.available():
        pytest.skip(f"{tb.CXX} is not installed (scripts/toolchain installs it)")
    src = tmp_path_factory.mktemp("div") / "div.cpp"
    src.write_text(DIVIDE)
    elf = tb.build(load_robot(), extra_sources=(src,), keep=("probe_div",)).elf
    libgcc, sdk = Target(elf), Target(elf, divider="sdk")
    charged = set()
    for a, b in [(7, 2), (0xFFFF_FFFF, 3), (1000, 1000), (5, 0x8000_0001)]:
        assert libgcc.call("probe_div", a, b)[0] == sdk.call("probe_div", a, b)[0] == a // b + 1
        assert sdk.last.instructions == libgcc.last.instructions  # the same code ran
        libgcc.call("__aeabi_uidiv", a, b)
        inside = libgcc.last.cycles  # the division alone, its return included
        libgcc.call("probe_div", a, b)
        sdk.call("probe_div", a, b)
        assert sdk.last.cycles == libgcc.last.cycles - 3 - inside + SDK_DIVIDE_CYCLES  # the BL, the loop, the model
        charged.add(sdk.last.cycles)
    assert len(charged) == 1  # whatever the operands
    with pytest.raises(ValueError, match="divider"):
        Target(elf, divider="hardware")


def test_the_startup_copies_data_and_zeroes_bss(probe_build):
    t = Target(probe_build.elf)  # SRAM starts filled with 0xCD
    assert [t.call("probe_read", i)[0] for i in range(3)] == [0x12345678, 2, 3]
    bss = elf_symbol_address(probe_build.elf, "probe_bss")
    assert rp2040.SRAM_BASE <= bss < rp2040.SCRATCH_X_BASE and t.read(bss, 20) == bytes(20)
    vectors = t.read(rp2040.FLASH_BASE, 8)
    assert struct.unpack("<2I", vectors) == (rp2040.STACK_TOP, t.symbols["Reset_Handler"] | 1)


# -- calls ----------------------------------------------------------------------------------


def test_64_bit_and_stacked_arguments_follow_aapcs(target):
    r = bytearray(16)
    target.lib.dsm_rng_seed(r, 0x0123_4567_89AB_CDEF, 7)  # r0, r2:r3, then the stack
    assert struct.unpack("<4I", r) == tuple(Rng(0x0123_4567_89AB_CDEF, 7).s)
    target.lib.dsm_rng_from_splitmix(r, 0x1111_2222_3333_4444, 0x5555_6666_7777_8888)  # r0, r2:r3, stack pair
    assert struct.unpack("<4I", r) == (0x3333_4444, 0x1111_2222, 0x7777_8888, 0x5555_6666)
    state = bytearray(struct.pack("<Q", 99))
    assert target.lib.dsm_splitmix64(state) == 4824385676517010403  # a 64-bit return in r1:r0


def test_returns_take_their_c_type(target):
    r = bytearray(struct.pack("<4I", *Rng(1).s))
    assert target.lib.dsm_rng_q16_range(r, -5 << 16, -1 << 16) < 0  # int32_t, sign kept
    assert 0 <= target.lib.dsm_buddy_validate(0, bytearray(20)) < 256  # uint8_t


def test_bad_arguments_are_refused_before_the_call(target):
    with pytest.raises(TypeError):
        target.lib.dsm_rng_below(bytearray(16))
    with pytest.raises(OverflowError):
        target.lib.dsm_rng_below(bytearray(16), 1 << 32)
    with pytest.raises(AttributeError):
        target.lib.dsm_no_such_function  # noqa: B018
    assert not hasattr(target.lib, "dsm_q16_no_such") and hasattr(target.lib, "dsm_rng_below")


def test_a_fault_and_a_runaway_are_reported(target_build):
    t = Target(target_build.elf, max_instructions=50)
    with pytest.raises(TargetFault, match="pc="):
        t.lib.dsm_rng_next_u32(0x4000_0000)  # an unmapped peripheral address
    r = bytearray(16)
    with pytest.raises(TargetFault, match="more than 50"):
        t.lib.dsm_rng_fill_u32(r, bytearray(4 * 64), 64)
    t.lib.dsm_runtime_abi()  # the target is usable after a fault


def test_the_stack_high_water_mark_is_measured(target, target_build):
    frames = tb.stack_usage(target_build)
    r = bytearray(struct.pack("<4I", *Rng(1).s))
    target.lib.dsm_rng_next_u32(r)
    assert target.last.stack_bytes >= frames["dsm_rng_next_u32"] > 0
    target.lib.dsm_runtime_abi()
    assert target.last.stack_bytes == 0  # a leaf that touches no stack
    out = bytearray(4)
    spec = bytearray(struct.pack("<4I", 8, 0, 64, 8))
    image = target.alloc(32)
    assert target.lib.dsm_arena_init(image, 32, spec) == 0
    assert target.lib.dsm_arena_alloc(image, 32, spec, 8, out) == 0  # five arguments: one stacked
    assert frames["dsm_arena_alloc"] <= target.last.stack_bytes <= rp2040.STACK_BYTES
    target.release_all()


def test_stack_usage_reads_every_frame(target_build):
    frames = tb.stack_usage(target_build)
    assert {f.name for f in functions()} <= set(frames)


# -- the static stack bound -----------------------------------------------------------------


def test_the_disassembled_frames_are_gccs(target_build):
    graph, frames = stack_graph(target_build.elf), tb.stack_usage(target_build)
    for fn in functions():
        assert graph.frames[fn.name] == frames[fn.name], fn.name


def test_the_measured_stack_never_exceeds_the_static_bound(target):
    graph = stack_graph(target.elf)
    r = bytearray(struct.pack("<4I", *Rng(2).s))
    for name, args in [("dsm_rng_next_u32", (r,)), ("dsm_rng_below", (r, 1000)), ("dsm_rng_seed", (r, 5, 1)),
                       ("dsm_buddy_meta_bytes", (4096, 64, 8))]:
        getattr(target.lib, name)(*args)
        bound = graph.bound(name)
        assert bound is not None and 0 < target.last.stack_bytes <= bound <= rp2040.STACK_BYTES, name


def test_recursion_and_indirect_calls_have_no_bound():
    graph = StackGraph(frames={"a": 8, "b": 16, "c": 4, "d": 4}, calls={"a": frozenset({"b"}),
                       "b": frozenset({"a"}), "c": frozenset({"d"})}, unknown=frozenset({"d"}))
    assert graph.bound("a") is None and graph.bound("c") is None and graph.bound("d") is None
    assert StackGraph(frames={"a": 8, "b": 16}, calls={"a": frozenset({"b"})}, unknown=frozenset()).bound("a") == 24


def test_the_profile_charges_every_cycle_to_a_function(target_build):
    """The self-cost profile adds up to the calls' totals, with either division model, and
    names the functions the call ran."""
    from tinydsm.toolchain.target_agent import TargetAgent
    from tinydsm.sim.world import World
    from tinydsm.model.agent import Agent

    robot = load_robot()
    for divider in ("libgcc", "sdk"):
        t = Target(target_build.elf, divider=divider)
        agent, world = TargetAgent(robot, 5, target=t), World(robot.world, 5)
        py = Agent(robot, 5)
        t.profile = {}
        instructions = cycles = 0
        for _ in range(5):
            res = py.step(world)
            agent.replay(res.poses)
            instructions, cycles = instructions + t.last.instructions, cycles + t.last.cycles
        assert sum(i for i, _ in t.profile.values()) == instructions
        assert sum(c for _, c in t.profile.values()) == cycles
        assert "dsm_replay_step" in t.profile and "?" not in t.profile


def test_a_step_stays_within_its_static_stack_bound(target_build):
    from tinydsm.toolchain.step_costs import step_stack_bound
    from tinydsm.toolchain.target_agent import TargetAgent
    from tinydsm.sim.world import World
    from tinydsm.model.agent import Agent

    robot = load_robot()
    bound = step_stack_bound(target_build.elf)
    assert bound is not None and bound >= tb.stack_usage(target_build)["tinydsm::agent_step"]
    t = Target(target_build.elf)
    agent, world, py = TargetAgent(robot, 6, target=t), World(robot.world, 6), Agent(robot, 6)
    for _ in range(20):
        agent.replay(py.step(world).poses)
        assert 0 < t.last.stack_bytes <= bound


def test_the_flash_docs_target_md_quotes_is_the_images(target_build):
    """docs/target.md's flash figures are the built-in robot's images as built now: the core's
    row the image without the unit-test hooks keeping the C API the firmware calls (as the
    firmware links the runtime), beside it the image with every tinydsm.h function, and the
    test image's line the image the emulator tests run, hooks and all. docs/skills.md's table
    quotes the core as measured now too."""
    import re
    from pathlib import Path

    from tinydsm.codegen.pico import RUNTIME_CALLS

    core = elf_sizes(tb.build(load_robot(), unit_hooks=False, api=RUNTIME_CALLS).elf)
    every = elf_sizes(tb.build(load_robot(), unit_hooks=False).elf)
    sizes = elf_sizes(target_build.elf)
    docs = Path(__file__).resolve().parents[2] / "docs"
    doc = (docs / "target.md").read_text()
    row = re.search(r"\| DSM core flash \| [^|]+ \| ([\d,]+) B \(text ([\d,]+) \+ rodata ([\d,]+);", doc)
    assert row is not None, "docs/target.md has no DSM core flash row"
    assert [int(g.replace(",", "")) for g in row.groups()] == [core.flash, core.text, core.rodata]
    assert f"With every `tinydsm.h` function kept {every.flash:,} B" in doc
    assert f"image: {sizes.flash:,} B of flash and {sizes.bss:,} B of .bss" in doc
    assert f"without them {every.flash:,} B,\nand keeping only the C API functions the firmware calls {core.flash:,} B" in doc
    skills = (docs / "skills.md").read_text()
    assert f"`persist::Store` (now) | {core.flash:,} B |" in skills
    assert f"28,000 and {every.flash:,} B: the difference" in skills.replace("\n", " ")
    assert f"≤ 25,942 B met, +{(core.flash / 23_584 - 1) * 100:.1f} %" in doc
    assert f"Now that is +{(core.flash / 23_584 - 1) * 100:.1f} % over" in skills
    assert f"{24 * 1024 - core.flash} B under 24 KB" in doc
    # the by-file shares the row names: bench/bench_core_flash.py's split of the same image
    by_object = tb.flash_by_object(tb.build(load_robot(), unit_hooks=False, api=RUNTIME_CALLS))
    assert (f"the full image check (`dsm_check_image`, {by_object['src_image_check.cpp.o']:,} B), the flash "
            f"snapshots (`dsm_persist_*` and `persist::Store`, {by_object['src_persist.cpp.o']:,} B), the "
            f"`[assessment]` options and the skills' generated fitness and A ({by_object['dsm_skills.cpp.o']:,} B)"
            ) in doc


def test_the_core_s_flash_by_object_adds_up_to_the_image_s():
    """bench/bench_core_flash.py's split: every byte of flash is some object's but the linker's
    padding between sections, and the files a reader knows are there."""
    from tinydsm.codegen.pico import RUNTIME_CALLS

    built = tb.build(load_robot(), unit_hooks=False, api=RUNTIME_CALLS)
    by_object = tb.flash_by_object(built)
    flash = elf_sizes(built.elf).flash
    assert 0 <= flash - sum(by_object.values()) < 64
    assert {"src_agent.cpp.o", "src_memory_buddy.cpp.o", "dsm_config.cpp.o", "api_agent.cpp.o"} <= set(by_object)
    assert "api_codes.cpp.o" not in by_object  # dsm_strerror: no firmware calls it
