"""docs/skills.md's table of a skill's fitness cycles and its flash figures ("Why straight-line
code, not an interpreter: measured") are what `bench/bench_program.py --calls 100` prints now."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _functions(out: str, label: str) -> tuple[int, dict[str, int]]:
    """A ``flash <label>: N B (symbol size, ...)`` line of the bench: N and each symbol's bytes."""
    line = next(ln for ln in out.splitlines() if ln.startswith(f"flash {label}"))
    total, inner = re.match(r"[^:]*: ([\d,]+) B \((.*)\)$", line).groups()
    return int(total.replace(",", "")), {n: int(v) for n, v in re.findall(r"(\w+) (\d+)(?:, |$)", inner)}


def test_the_fitness_cycles_and_flash_are_the_bench_s(target_build):
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "bench_program.py"), "--calls", "100"],
                         capture_output=True, text=True, check=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}).stdout
    measured = {}
    for line in out.splitlines():
        w = line.split()
        if len(w) == 9 and w[2].isdigit():  # skill, kind, ops, then each path's min/med/max and sdk median
            measured[w[0]] = [w[1], w[2], w[4], w[6], w[8]]
    section = (ROOT / "docs" / "skills.md").read_text().split("## Why straight-line code", 1)[1].split("The whole step", 1)[0]
    rows = {r[0]: r[1:] for r in ([c.strip() for c in ln.strip("|").split("|")] for ln in section.splitlines()
                                   if ln.startswith("| ") and not ln.startswith("| skill"))}
    assert rows == measured
    prose = " ".join(section.split())
    switch, _ = _functions(out, "switch")
    program, parts = _functions(out, "program")
    straight, fns = _functions(out, "straight")
    api = sum(v for n, v in parts.items() if n.startswith("dsm_"))
    own = {n: v for n, v in parts.items() if not n.startswith("dsm_")}  # the C++ functions, mangled
    evaluate = next(v for n, v in own.items() if "program_eval" in n)
    fitness = next(v for n, v in own.items() if "program_fitness" in n)
    assert (f"the `switch` is {switch:,} B; the interpreter {program:,} B (`program_eval` {evaluate}, "
            f"`program_fitness` {fitness} with its own inlined copy, {api} B of C API)") in prose
    n_fit, n_act = sum("fitness_" in n for n in fns), sum("actions_" in n for n in fns)
    assert (f"five skills is {straight:,} B, fitness and A together ({n_fit} fitness and {n_act} actions "
            f"functions, {min(fns.values())} to {max(fns.values())} B each)") in prose
    from tinydsm.config.robot import load_robot

    tables = sum(8 * int(r[1]) + 3 * len(s.program.t) for r, s in zip(rows.values(), load_robot().skills))
    assert f"(8 B an operation and 1 B a term: {tables} B for the built-in robot)" in prose


def test_the_ranges_table_and_a_copys_fitness_are_the_sizes_docs_skills_md_gives(target_build):
    """docs/skills.md: "plus the 24-byte `RANGES`" of the built-in robot, and the copies of ML that
    `tinydsm scale` makes share ML's A, each with "its own 22-byte fitness" (its own distance);
    measured on the bare image of the built-in robot and of one with three copies of ML."""
    from tinydsm.config.robot import load_robot
    from tinydsm.plan.scale import with_copies
    from tinydsm.toolchain import target_build as tb
    from tinydsm.toolchain.target import Target

    def generated(elf) -> dict[str, int]:
        """The sizes of tinydsm::config's symbols by their own names (the mangled name's
        length-prefixed last part: _ZN7tinydsm6config[12_GLOBAL__N_1L]<n><name>E...)."""
        out = {}
        for n, size in Target(elf).sizes.items():
            m = re.match(r"_ZN7tinydsm6config(?:12_GLOBAL__N_1L)?(\d+)", n)
            if m:
                out[n[m.end():m.end() + int(m.group(1))]] = size
        return out

    builtin = generated(target_build.elf)
    copies = generated(tb.build(with_copies(load_robot(), "ML", 3)).elf)
    text = " ".join((ROOT / "docs" / "skills.md").read_text().split())
    assert f"plus the {builtin['RANGES']}-byte `RANGES`" in text
    fits = {n: s for n, s in copies.items() if n.startswith("fitness_ML")}
    assert len(fits) == 4 and len(set(fits.values())) == 1  # ML and ML_1..ML_3, each its own
    assert not any(n.startswith("actions_ML_") for n in copies)  # the copies share ML's A
    assert f"each has its own {builtin['fitness_ML']}-byte fitness" in text and builtin["fitness_ML"] in fits.values()
