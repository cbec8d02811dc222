"""The DSM core's flash on the RP2040: what the firmware links of the runtime, module by module.

    python bench/bench_core_flash.py [--config C] [--against REV] [--json OUT]

The core is the bare image (tinydsm/toolchain/target_build.py) without the unit-test hooks,
keeping only the C API functions the generated firmware calls (codegen.pico.RUNTIME_CALLS),
so the linker drops what no firmware links (dsm_strerror's messages, the size queries). It is
printed against its budget (the specialised core's 23,584 B plus 10 %), beside the image that
keeps every tinydsm.h function, and split by object from the linker map. ``--against REV``
measures the same on another revision of this repository (``git archive``: e.g. the tree
before the skill language), for a like-for-like difference.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from tinydsm.codegen.pico import RUNTIME_CALLS
from tinydsm.config.robot import load_robot
from tinydsm.toolchain import target_build as tb
from tinydsm.toolchain.elf import elf_sizes

#: The DSM core's flash with the five kinds' own code, and the budget's headroom over it.
SPECIALISED_CORE, HEADROOM = 23_584, 0.10
BUDGET = int(SPECIALISED_CORE * (1 + HEADROOM))

#: Run inside another revision's tree: its core as the firmware links it. A tree older than
#: target_build's ``api`` keeps the C API its ``functions`` lists, narrowed here to the calls.
_AT_REVISION = """
import json, sys
from tinydsm.config.robot import load_robot
from tinydsm.toolchain import target_build as tb
from tinydsm.toolchain.elf import elf_sizes
calls = tuple(sys.argv[1].split(","))
listed = tb.functions
tb.functions = lambda *a, **k: tuple(f for f in listed(*a, **k) if f.name in calls)
s = elf_sizes(tb.build(load_robot(), unit_hooks=False).elf)
print(json.dumps({"flash": s.flash, "text": s.text, "rodata": s.rodata}))
"""


def _module(obj: str) -> str:
    """An object of the map as the file a reader knows: csrc/src/memory/buddy.cpp, libgcc (_udivsi3)."""
    sources = {p.relative_to(tb.CSRC).as_posix().replace("/", "_") + ".o": f"csrc/{p.relative_to(tb.CSRC).as_posix()}"
               for p in tb.CSRC.rglob("*.cpp")}  # target_build names an object so
    if obj in sources:
        return sources[obj]
    if ".a(" in obj:
        return obj.split(".a(")[0] + " (" + obj.split("(")[1].rstrip(")").removesuffix(".o") + ")"
    return f"generated {obj.removesuffix('.o')}"


def at_revision(rev: str, calls: tuple[str, ...]) -> dict[str, int]:
    """The core's flash at ``rev`` (a commit of this repository), built from its own tree."""
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory(prefix="tinydsm-rev-") as tmp:
        archive = subprocess.run(["git", "-C", str(root), "archive", rev], capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        out = subprocess.run([sys.executable, "-c", _AT_REVISION, ",".join(calls)], cwd=tmp, capture_output=True,
                             text=True, env={"PYTHONPATH": tmp, "PATH": "/usr/bin:/bin"})
        if out.returncode != 0:
            raise SystemExit(f"--against {rev}: its build failed:\n{out.stderr.strip()}")
        return json.loads(out.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=None, help="a robot config (default: the built-in millirobot)")
    ap.add_argument("--against", default=None, metavar="REV", help="also measure this revision's core")
    ap.add_argument("--json", type=Path, default=None, help="write the figures as JSON here")
    args = ap.parse_args()
    robot = load_robot(args.config)
    core_build = tb.build(robot, unit_hooks=False, api=RUNTIME_CALLS)
    core, every = elf_sizes(core_build.elf), elf_sizes(tb.build(robot, unit_hooks=False).elf)
    verdict = "met" if core.flash <= BUDGET else f"MISSED by {core.flash - BUDGET:,} B"
    print(f"DSM core as the firmware links it ({', '.join(RUNTIME_CALLS)}; the image's mailbox too): "
          f"{core.flash:,} B (text {core.text:,} + rodata {core.rodata:,}), "
          f"{core.flash / SPECIALISED_CORE - 1:+.1%} over {SPECIALISED_CORE:,} B: "
          f"<= {BUDGET:,} B: {verdict}")
    print(f"every tinydsm.h function kept: {every.flash:,} B (text {every.text:,} + rodata {every.rodata:,}); "
          f"the functions no firmware calls add {every.flash - core.flash:,} B")
    figures = {"robot": robot.name, "calls": list(RUNTIME_CALLS), "core": core.flash, "core_text": core.text,
               "core_rodata": core.rodata, "every_function": every.flash, "budget": BUDGET}
    if args.against:
        then = at_revision(args.against, RUNTIME_CALLS)
        print(f"at {args.against}, the same measure: {then['flash']:,} B (text {then['text']:,} + rodata "
              f"{then['rodata']:,}); now {core.flash - then['flash']:+,} B ({core.flash / then['flash'] - 1:+.1%})")
        figures["against"] = {"rev": args.against, **then}
    by_object = tb.flash_by_object(core_build)
    print(f"\n{'bytes':>6}  {'share':>6}  object (the linker map's; {core.flash - sum(by_object.values())} B padding)")
    for obj, size in sorted(by_object.items(), key=lambda kv: -kv[1]):
        print(f"{size:>6,}  {size / core.flash:>6.1%}  {_module(obj)}")
    figures["by_object"] = by_object
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
