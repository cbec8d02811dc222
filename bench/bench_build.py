"""How long the host build of the runtime takes (tinydsm/toolchain/native_build.py), in a fresh cache.

    python bench/bench_build.py [--repeats 1]

Three builds into an empty temporary cache, each timed: the built-in robot from nothing (every
runtime source compiled, and cffi's wrapper), the same robot again (the entry reused), and the
robot under the paper's policy (other rendered headers: a new entry, for which the wrapper and
every runtime object whose files read the same come from the object cache,
tinydsm/toolchain/object_cache.py). The last is what a changed config costs, as a user's tests
that draw configs pay it (docs/verify.md). Best of ``--repeats``
(the machine is shared).
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

from tinydsm.config.robot import load_robot
from tinydsm.toolchain import native_build


def _timed(robot, root: Path) -> tuple[float, native_build.NativeBuild]:
    t0 = time.perf_counter()
    built = native_build.build(robot, root=root)
    return time.perf_counter() - t0, built


def measure() -> dict[str, float]:
    """One pass in a fresh cache: the seconds of each build."""
    robot = load_robot()
    paper = dataclasses.replace(robot, memory=dataclasses.replace(robot.memory, policy="paper"))
    with tempfile.TemporaryDirectory() as d:
        cold, first = _timed(robot, Path(d))
        reused, again = _timed(robot, Path(d))
        changed, other = _timed(paper, Path(d))
        assert again == first and other.key != first.key, "the cache did not reuse or did not rebuild"
    return {"cold_s": cold, "reused_s": reused, "changed_config_s": changed}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    runs = [measure() for _ in range(args.repeats)]
    best = {k: min(r[k] for r in runs) for k in runs[0]}
    print(f"from nothing {best['cold_s']:.1f} s; reused {best['reused_s']:.2f} s; "
          f"a changed config (objects cached) {best['changed_config_s']:.1f} s")


if __name__ == "__main__":
    main()
