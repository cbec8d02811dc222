"""Cycles and flash of a skill's fitness on the Cortex-M0+: the kinds' switch, the fitness
language's interpreter and the generated straight-line code (the bare RP2040 test image in unicorn).

    python bench/bench_program.py [--calls 200] [--seed 1]

For each skill of the built-in robot: cycles per call, min / median / max (libgcc's
division, and the median with the SDK's divider), of ``dsm_fitness_vectors`` (the kinds'
``switch``, csrc/src/skills.cpp) and of ``dsm_program_fitness`` (its template's postfix
table through csrc/src/program.cpp) and of the skill's generated ``fitness_<skill>``
(dsm_skills.cpp, tinydsm/codegen/skill_code.py: what the agent calls) on the same drawn
motions; every result is checked against the model on every call. Then the flash of each
path's functions (ELF symbol sizes).
docs/skills.md quotes these figures.
"""

from __future__ import annotations

import argparse
import statistics
import struct

from tinydsm.config.robot import load_robot
from tinydsm.model.fixed import DEG_180
from tinydsm.model.params import LEARNER_KINDS, SKILL_KINDS
from tinydsm.model.reasoner import Motion
from tinydsm.model.rng import Rng
from tinydsm.model.skills import fitness_vectors
from tinydsm.toolchain import target_build as tb
from tinydsm.toolchain.structs import pack
from tinydsm.toolchain.target import Target

#: A step's motions are short: |dx|, |dy| up to 200 mm, any heading change (Q16.16).
_XY = 200 << 16


def _spec_bytes(s) -> bytearray:
    return pack("dsm_skill_spec", kind=list(SKILL_KINDS).index(s.kind), f_threshold=s.f_threshold,
                learner=0 if s.learner == "none" else 1 + LEARNER_KINDS.index(s.learner), tau_ms=s.tau_ms,
                min_distance=s.min_distance, psi_range=s.psi_range, min_angle=s.min_angle, xy_range=s.xy_range,
                distance=s.distance, angle=s.angle, tau_min_ms=s.tau_min_ms, tau_max_ms=s.tau_max_ms,
                repeat=s.repeat, range_mm=s.range_mm, monitor_steps=int(s.monitor_steps), base=0xFFFF)


def _stats(xs: list[int]) -> str:
    return f"{min(xs):,}/{statistics.median(xs):,.0f}/{max(xs):,}"


def _generated(t: Target) -> dict[str, str]:
    """Each skill's generated fitness function's symbol (tinydsm::config::fitness_<skill>), by
    skill name: a copy of a skill shares its original's (codegen/skill_code.py)."""
    from tinydsm.codegen.skill_code import skill_functions
    from tinydsm.config.naming import c_identifiers

    robot = load_robot()
    names = c_identifiers((f"skills[{i}].name", s.name) for i, s in enumerate(robot.skills))
    _, fns = skill_functions(robot, list(names))
    syms = {}
    for s, (fit, _) in zip(robot.skills, fns):
        mangled = f"{len(fit)}{fit}E"
        syms[s.name] = next(n for n in t.symbols if "6config" in n and mangled in n)
    return syms


def _straight(t: Target, symbol: str, m: Motion, n: int, want: tuple) -> int:
    """One call of the generated fitness ``symbol`` on ``m``, checked against ``want``: its cycles."""
    t.release_all()
    obs = t.alloc(12)
    t.write(obs, struct.pack("<3i", m.dx, m.dy, m.dpsi))
    vecs = [t.alloc(4 * n) for _ in range(3)]
    got_n, _ = t.call(symbol, obs, *vecs)
    assert got_n == n and tuple(list(struct.unpack(f"<{n}i", t.read(v, 4 * n))) for v in vecs) == want
    return t.last.cycles


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    robot = load_robot()
    built = tb.build(robot)
    targets = {d: Target(built.elf, divider=d) for d in ("libgcc", "sdk")}
    print(f"image {built.elf}; {args.calls} motions per skill, seed {args.seed}")
    print(f"{'skill':<5} {'kind':<15} {'ops':>4} {'switch min/med/max':>22} {'sdk med':>8} "
          f"{'program min/med/max':>22} {'sdk med':>8} {'straight min/med/max':>22} {'sdk med':>8}")
    generated = _generated(targets["libgcc"])
    for s in robot.skills:
        code, lens = s.program.fitness_table()
        n = len(s.program.t)
        ops = b"".join(struct.pack("<Bxxxi", op, arg) for op, arg in code)
        cyc: dict[tuple[str, str], list[int]] = {}
        for div, t in targets.items():
            r = Rng(args.seed)
            for _ in range(args.calls):
                m = Motion(r.below(2 * _XY + 1) - _XY, r.below(2 * _XY + 1) - _XY, r.below(2 * DEG_180) - DEG_180)
                want = tuple(fitness_vectors(s, m))
                vecs = [bytearray(4 * n) for _ in range(3)]
                got_n = t.lib.dsm_fitness_vectors(_spec_bytes(s), bytearray(struct.pack("<3i", m.dx, m.dy, m.dpsi)),
                                                  *vecs)
                assert got_n == n and tuple(list(struct.unpack(f"<{n}i", v)) for v in vecs) == want
                cyc.setdefault(("switch", div), []).append(t.last.cycles)
                vecs = [bytearray(4 * n) for _ in range(3)]
                got_n = t.lib.dsm_program_fitness(bytearray(ops), bytearray(lens), n,
                                                  bytearray(struct.pack("<3i", m.dx, m.dy, m.dpsi)), 3, *vecs)
                assert got_n == n and tuple(list(struct.unpack(f"<{n}i", v)) for v in vecs) == want
                cyc.setdefault(("program", div), []).append(t.last.cycles)
                cyc.setdefault(("straight", div), []).append(_straight(t, generated[s.name], m, n, want))
        sw, pr, sl = (cyc[(w, "libgcc")] for w in ("switch", "program", "straight"))
        sw_sdk, pr_sdk, sl_sdk = (statistics.median(cyc[(w, "sdk")]) for w in ("switch", "program", "straight"))
        print(f"{s.name:<5} {s.kind:<15} {len(code):>4} {_stats(sw):>22} {sw_sdk:>8,.0f} {_stats(pr):>22} "
              f"{pr_sdk:>8,.0f} {_stats(sl):>22} {sl_sdk:>8,.0f}")
    sizes = targets["libgcc"].sizes
    sw_fns = [n for n in sizes if "fitness_vectors" in n]
    pr_fns = [n for n in sizes if "program_eval" in n or "program_fitness" in n]
    sl_fns = [n for n in sizes if "6config" in n and ("fitness_" in n or "actions_" in n)]
    for label, fns in (("switch", sw_fns), ("program", pr_fns), ("straight (fitness and A)", sl_fns)):
        print(f"flash {label}: {sum(sizes[f] for f in fns):,} B (" + ", ".join(f"{f} {sizes[f]}" for f in sorted(fns)) + ")")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
