"""Cycles, stack and flash of the runtime on the Cortex-M0+ (the bare RP2040 test image in unicorn).

    python bench/bench_target.py [--calls 200] [--seed 1]

For each C API function measured: cycles per call as min / median / max (the estimate of
tinydsm/toolchain/cycles.py, libgcc's division as the bare image runs it), the median with the Pico
SDK's hardware divider charged instead (``sdk÷``), the median instruction count, the stack high-water mark and the
static bound of tinydsm.toolchain.stack_bound, and the median time at the firmware's 125 MHz (with the SDK
divider, as on the device). The PRNG's and the allocators' functions have set-ups below; any
function of csrc/include/tinydsm.h that takes only integers (the fixed-point units, as they land)
is measured on drawn arguments with no change here. Then the image's flash and static RAM
from the ELF. Inputs come from tinydsm's own PRNG, so a run is repeatable.
"""

from __future__ import annotations

import argparse
import statistics
import struct
import time
from typing import Callable

from tinydsm.toolchain.target import Target
from tinydsm.config import rp2040
from tinydsm.toolchain import target_build as tb
from tinydsm.toolchain.c_api import functions
from tinydsm.codegen.pico import RUNTIME_CALLS
from tinydsm.config.robot import load_robot
from tinydsm.toolchain.elf import elf_sizes, elf_symbols
from tinydsm.model.memory import ARENA_HEADER, BuddyAllocator
from tinydsm.model.rng import Rng
from tinydsm.toolchain.stack_bound import stack_graph

Probe = Callable[[Target, Rng], None]


def _state(r: Rng) -> bytearray:
    return bytearray(struct.pack("<4I", *Rng(r.next_u32()).s))


def _rng_probe(name: str, *args: Callable[[Rng], int]) -> Probe:
    def probe(t: Target, r: Rng) -> None:
        getattr(t.lib, name)(_state(r), *(a(r) for a in args))
    return probe


def _arena_alloc(t: Target, r: Rng) -> None:
    size = 4096
    image = ARENA_HEADER.size
    spec = bytearray(struct.pack("<4I", 0, 0, size, 8))
    addr = t.alloc(image)
    t.lib.dsm_arena_init(addr, image, spec)
    for _ in range(r.below(8)):  # a partly used arena
        t.lib.dsm_arena_alloc(addr, image, spec, 1 + r.below(64), bytearray(4))
    t.lib.dsm_arena_alloc(addr, image, spec, 1 + r.below(256), bytearray(4))
    t.release_all()


def _buddy(free: bool) -> Probe:
    heap_bytes, min_block = 4096, 64
    meta = BuddyAllocator.layout_for(heap_bytes, min_block, 8).size
    heap = (meta + 7) & ~7
    size = heap + heap_bytes

    def probe(t: Target, r: Rng) -> None:
        spec = bytearray(struct.pack("<5I", 0, heap, heap_bytes, min_block, 8))
        addr = t.alloc(size)
        t.lib.dsm_buddy_init(addr, size, spec)
        live = []
        for _ in range(r.below(6)):  # a heap with some blocks out
            out = bytearray(4)
            if t.lib.dsm_buddy_alloc(addr, size, spec, 1 + r.below(512), out) == 0:
                live.append(struct.unpack("<I", out)[0])
        out = bytearray(4)
        code = t.lib.dsm_buddy_alloc(addr, size, spec, 1 + r.below(512), out)
        if free:
            if code == 0:
                live.append(struct.unpack("<I", out)[0])
            t.lib.dsm_buddy_free(addr, size, spec, live[r.below(len(live))])
        t.release_all()
    return probe


#: The measured call is the last one each probe makes.
PROBES: dict[str, Probe] = {
    "dsm_rng_next_u32": _rng_probe("dsm_rng_next_u32"),
    "dsm_rng_below": _rng_probe("dsm_rng_below", lambda r: 1 + r.below(1000)),
    "dsm_rng_q16_unit": _rng_probe("dsm_rng_q16_unit"),
    "dsm_rng_seed": lambda t, r: t.lib.dsm_rng_seed(bytearray(16), r.next_u32() << 32 | r.next_u32(), 1),
    "dsm_arena_alloc": _arena_alloc,
    "dsm_buddy_alloc": _buddy(free=False),
    "dsm_buddy_free": _buddy(free=True),
    # 3^k - 1 by k multiplications: a k drawn over uint32 would run for minutes; the skills' k is 1 or 2
    "dsm_q_n_actions": lambda t, r: t.lib.dsm_q_n_actions(1 + r.below(2)),
}


def _scalar_probe(fn) -> Probe:
    """Drawn arguments over each parameter's whole range (the API's functions are total)."""
    def draw(r: Rng, bits: int, signed: bool) -> int:
        v = r.next_u32() if bits <= 32 else r.next_u32() << 32 | r.next_u32()
        v &= (1 << bits) - 1
        return v - (1 << bits) if signed and v >> (bits - 1) else v

    def probe(t: Target, r: Rng) -> None:
        getattr(t.lib, fn.name)(*(draw(r, p.bits, p.signed) for p in fn.params))
    return probe


def measure(t: Target, name: str, probe: Probe, calls: int, seed: int) -> dict[str, float]:
    r = Rng(seed)
    cycles, instructions, stack = [], [], []
    for _ in range(calls):
        probe(t, r)
        assert t.last is not None and t.last.function == name, (name, t.last)
        cycles.append(t.last.cycles)
        instructions.append(t.last.instructions)
        stack.append(t.last.stack_bytes)
    return dict(min=min(cycles), median=statistics.median(cycles), max=max(cycles),
                instructions=statistics.median(instructions), stack=max(stack))


def probes_for(t: Target) -> tuple[dict[str, Probe], list[str]]:
    """Every function the bench measures on ``t``'s image, with its probe: the set-ups above,
    and every other function of integers only on drawn arguments (their names, the second)."""
    probes = {n: p for n, p in PROBES.items() if hasattr(t.lib, n)}
    drawn = [fn.name for fn in functions() if fn.name not in probes and fn.params and hasattr(t.lib, fn.name)
             and all(p.kind == "int" for p in fn.params)]
    probes |= {name: _scalar_probe(next(f for f in functions() if f.name == name)) for name in drawn}
    return probes, drawn


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    built = tb.build(load_robot())
    t = Target(built.elf)
    t_sdk = Target(built.elf, divider="sdk")
    probes, drawn = probes_for(t)
    print(f"image {built.elf}; {args.calls} calls each, seed {args.seed}")
    graph = stack_graph(built.elf)
    print(f"{'function':<24} {'min':>7} {'median':>7} {'max':>7} {'sdk÷':>7} {'instr':>7} {'stack B':>7} "
          f"{'bound B':>7} {'us@125MHz':>9}")
    for name, probe in probes.items():
        m = measure(t, name, probe, args.calls, args.seed)
        sdk = measure(t_sdk, name, probe, args.calls, args.seed)["median"]
        us = sdk / rp2040.SDK_CLOCK_HZ * 1e6
        bound = graph.bound(name)
        print(f"{name + ('*' if name in drawn else ''):<24} {m['min']:>7} {m['median']:>7g} {m['max']:>7} {sdk:>7g} {m['instructions']:>7g} {m['stack']:>7} "
              f"{'?' if bound is None else bound:>7} {us:>9.2f}")
    if drawn:
        print("* arguments drawn uniformly over each parameter's whole range")
    sizes = elf_sizes(built.elf)
    startup = sum(s.size for n, s in elf_symbols(built.elf).items()
                  if n in ("tdsm_crt_init", "tdsm_halt", "Reset_Handler", "tdsm_vectors"))
    print(f"flash {sizes.flash} B (text {sizes.text}, rodata {sizes.rodata}, data {sizes.data}; "
          f"startup {startup} of it); static RAM {sizes.static_ram} B (data {sizes.data}, bss {sizes.bss})")
    core = elf_sizes(tb.build(load_robot(), unit_hooks=False, api=RUNTIME_CALLS).elf)
    print(f"the DSM core, as the firmware links the runtime (no unit-test hook, the C API it calls): flash "
          f"{core.flash} B (text {core.text}, rodata {core.rodata}); by file: bench/bench_core_flash.py")
    per_call, per_instruction = emulator_cost(t)
    print(f"the emulator's own cost (wall time, this machine, median): {per_call:.0f} us a call (stack paint and "
          f"mark included) + {per_instruction:.3f} us an instruction (the block hook's cycle count included)")


def emulator_cost(t: Target, repeats: int = 30) -> tuple[float, float]:
    """unicorn's cost in wall µs: a call of 2 instructions (dsm_runtime_abi), and each instruction
    more (dsm_crc32 over 8 KiB against 64 B: its instructions grow with the bytes)."""
    def median_us(call: Callable[[], object]) -> tuple[float, int]:
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            call()
            times.append(time.perf_counter() - t0)
        return statistics.median(times) * 1e6, t.last.instructions

    call_us, _ = median_us(t.lib.dsm_runtime_abi)
    small, big = bytearray(64), bytearray(8192)
    short_us, short_n = median_us(lambda: t.lib.dsm_crc32(small, len(small), 0))
    long_us, long_n = median_us(lambda: t.lib.dsm_crc32(big, len(big), 0))
    return call_us, (long_us - short_us) / (long_n - short_n)


if __name__ == "__main__":
    main()
