"""Cross-check the cycle estimate against rp2040js's per-instruction Cortex-M0+ model.

    npm ci            # at the project's root: the rp2040js that package.json pins
    python bench/crosscheck_rp2040js.py     # RP2040JS=<package folder> for another install

Runs a set of C API calls on the bare test image in unicorn (tinydsm/toolchain/target.py) and
records, for each, the entry, the argument words and the SRAM it starts from; then replays
the same calls in rp2040js (Node.js; the image's segments written to its flash, registers
set directly, so no bootrom is needed) and compares the return value, the instruction
count and the cycles of each call. Prints one row per call and the largest deviation, then
the same with PUSH's LR cycle counted as rp2040js counts it (tinydsm.toolchain.cycles.PUSH_LR_CYCLES = 0),
which isolates the one entry where the two tables differ.
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

from elftools.elf.elffile import ELFFile

from tinydsm.toolchain import cycles
from tinydsm.toolchain.target import SENTINEL, Target
from tinydsm.config import rp2040
from tinydsm.toolchain import target_build as tb
from tinydsm.config.robot import load_robot
from tinydsm.model.rng import Rng

# The driver: for each job, SRAM as recorded, the registers as unicorn had them, then
# one instruction at a time until the PC reaches the sentinel.
DRIVER = r"""
const { RP2040 } = require(process.env.RP2040JS);
const job = JSON.parse(require('fs').readFileSync(process.argv[2], 'utf8'));
const mcu = new RP2040();
for (const [addr, hex] of job.flash) mcu.flash.set(Buffer.from(hex, 'hex'), addr - 0x10000000);
const out = [];
for (const c of job.calls) {
  mcu.sram.set(Buffer.from(c.sram, 'hex'), 0);
  for (const [addr, word] of c.stack) mcu.writeUint32(addr, word);
  const core = mcu.core;
  for (let i = 0; i < 4; i++) core.registers[i] = c.regs[i] >>> 0;
  core.SP = c.sp; core.LR = job.sentinel | 1; core.PC = c.entry;
  const start = core.cycles; let n = 0;
  while (core.PC !== job.sentinel && n < 10000000) { mcu.step(); n++; }
  out.push({ r0: core.registers[0] >>> 0, instructions: n, cycles: core.cycles - start });
}
console.log(JSON.stringify(out));
"""


class Recording(Target):
    """A Target that records the starting state of every call."""

    def __init__(self, *a, **k) -> None:
        self.calls: list[dict] = []
        super().__init__(*a, **k)

    def call(self, name: str, *words: int):
        top = (getattr(self, "_scratch_top", rp2040.SRAM_BASE) + 255) & ~255
        sram = self.read(rp2040.SRAM_BASE, top - rp2040.SRAM_BASE)
        stacked = [w & 0xFFFFFFFF for w in words[4:]]
        sp = (rp2040.STACK_TOP - 4 * len(stacked)) & ~7
        r0, r1 = super().call(name, *words)
        regs = [w & 0xFFFFFFFF for w in words[:4]] + [0] * (4 - len(words[:4]))
        self.calls.append(dict(name=name, entry=self.symbols[name], regs=regs, sp=sp, sram=sram.hex(),
                               stack=[[sp + 4 * i, w] for i, w in enumerate(stacked)], r0=r0,
                               instructions=self.last.instructions, cycles=self.last.cycles))
        return r0, r1


def run_calls(t: Target) -> None:
    """The calls compared: the PRNG, the allocators on an image in scratch SRAM, the
    fixed-point units of a step's hot path (both CORDIC paths, the 64/32 division, log2,
    the square root), then whole DSM steps of the built-in robot on its static image."""
    state = bytearray(struct.pack("<4I", *Rng(5).s))
    t.lib.dsm_rng_seed(state, 0xDEADBEEF12345678, 1)
    for n in (1, 7, 1000, (1 << 31) + 1):
        t.lib.dsm_rng_below(state, n)
    t.lib.dsm_rng_next_u32(state)
    t.lib.dsm_rng_q16_range(state, -(3 << 16), 5 << 16)
    spec = bytearray(struct.pack("<4I", 0, 0, 2048, 8))
    image = t.alloc(16)
    t.lib.dsm_arena_init(image, 16, spec)
    for n in (12, 100, 7):
        t.lib.dsm_arena_alloc(image, 16, spec, n, bytearray(4))
    t.lib.dsm_arena_check(image, 16, spec)
    heap, heap_bytes = 64, 2048
    size = heap + heap_bytes
    bspec = bytearray(struct.pack("<5I", 0, heap, heap_bytes, 64, 8))
    bimage = t.alloc(size)
    t.lib.dsm_buddy_init(bimage, size, bspec)
    out = bytearray(4)
    offsets = []
    for n in (100, 64, 300, 20):
        t.lib.dsm_buddy_alloc(bimage, size, bspec, n, out)
        offsets.append(struct.unpack("<I", out)[0])
    for off in offsets[::-1]:
        t.lib.dsm_buddy_free(bimage, size, bspec, off)
    t.lib.dsm_buddy_check(bimage, size, bspec)
    t.release_all()
    ox, oy = bytearray(4), bytearray(4)
    t.lib.dsm_q16_rotate_deg(31 << 16, -12 << 16, 37 << 16, ox, oy)  # |x|, |y| < 2^23: int32
    t.lib.dsm_q16_rotate_deg(300 << 16, 90 << 16, -123 << 16, ox, oy)  # the int64 path
    t.lib.dsm_div_round_away(123_456_789_012, 987_654)
    t.lib.dsm_div_round_away(-(1 << 40) - 5, 70_001)
    t.lib.dsm_q16_log2(3 << 16)
    t.lib.dsm_isqrt64((1 << 40) + 12_345)
    run_steps(t)


def run_steps(t: Target, steps: int = 12, seed: int = 3) -> None:
    """Whole steps: the model develops in the world, the target replays each step's packets."""
    from tinydsm.toolchain.target_agent import TargetAgent
    from tinydsm.sim.world import World
    from tinydsm.model.agent import Agent

    robot = load_robot()
    agent, world, target = Agent(robot, seed), World(robot.world, seed), TargetAgent(robot, seed, target=t)
    for _ in range(steps):
        res = agent.step(world)
        world.reset_if_near_wall()
        target.replay(res.poses)


def compare(built, lib: str) -> list[dict]:
    """Every call recorded in unicorn and replayed in rp2040js: its name, instruction count, and
    both cycle counts (``cycles``, ``js``). Raises AssertionError where a result or an
    instruction count differs (then the cycles compare nothing)."""
    t = Recording(built.elf)
    t.calls.clear()  # the startup's call is not compared
    run_calls(t)
    with open(built.elf, "rb") as fh:
        flash = [[seg["p_paddr"], seg.data().hex()] for seg in ELFFile(fh).iter_segments()
                 if seg["p_type"] == "PT_LOAD" and seg.data() and seg["p_paddr"] >= rp2040.FLASH_BASE]
    with tempfile.TemporaryDirectory() as tmp:
        job, driver = Path(tmp, "job.json"), Path(tmp, "driver.js")
        job.write_text(json.dumps(dict(flash=flash, sentinel=SENTINEL, calls=t.calls)))
        driver.write_text(DRIVER)
        js = json.loads(subprocess.run(["node", str(driver), str(job)], capture_output=True, text=True, check=True,
                                       env={**os.environ, "RP2040JS": str(Path(lib).resolve())}).stdout)
    rows = []
    for c, j in zip(t.calls, js):
        assert j["r0"] == c["r0"], (c["name"], j, c["r0"])
        assert j["instructions"] == c["instructions"], (c["name"], j, c["instructions"])
        rows.append({"name": c["name"], "instructions": c["instructions"], "cycles": c["cycles"], "js": j["cycles"]})
    return rows


def deviation(row: dict) -> float:
    """How far unicorn's estimate is from rp2040js's, in % of rp2040js's."""
    return 100.0 * (row["cycles"] - row["js"]) / row["js"]


def summary(rows: list[dict]) -> str:
    total_u, total_js = sum(r["cycles"] for r in rows), sum(r["js"] for r in rows)
    return (f"PUSH_LR_CYCLES = {cycles.PUSH_LR_CYCLES}: {len(rows)} calls, same results and instruction counts; "
            f"cycles {total_u} vs {total_js} in all ({100.0 * (total_u - total_js) / total_js:+.2f} %); largest "
            f"deviation {max(abs(deviation(r)) for r in rows):.2f} %")


def main() -> None:
    from tinydsm.hil.bridge import rp2040js_path

    lib = os.environ.get("RP2040JS") or (str(rp2040js_path()) if rp2040js_path() else None)
    if not lib or not Path(lib, "package.json").exists():
        sys.exit("no rp2040js: run npm ci at the project's root (scripts/setup does), or set RP2040JS")
    built = tb.build(load_robot())
    rows = compare(built, lib)
    print(f"{'call':<22} {'instr':>6} {'js':>6} {'cycles':>7} {'js':>7} {'dev %':>6}")
    for r in rows:
        print(f"{r['name']:<22} {r['instructions']:>6} {r['instructions']:>6} {r['cycles']:>7} {r['js']:>7} "
              f"{deviation(r):>6.2f}")
    print(summary(rows))
    cycles.PUSH_LR_CYCLES = 0
    print(summary(compare(built, lib)))


if __name__ == "__main__":
    main()
