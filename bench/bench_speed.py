"""The speed targets, each measured in CPU time (and wall), optionally side by side with another checkout.

    python bench/bench_speed.py [--before DIR] [--repeat 3] [--parts loop,run,sweep,scale] [--json F]
    (the sweep and the 1,000-skill run once each unless --sweep-repeat / --scale-repeat say more)

Every figure is a fresh Python process run from a checkout (this one, and ``--before``, e.g.
a worktree of main); its CPU time is the user + system time of the process and its children
(resource.getrusage), which other loads on the machine inflate less than wall time. Pairs run
interleaved (before, after, before, after, ...), so both see the same load. Prints the min
and median of each and the targets:

* loop: the development loop of a 15-minute run (world and agent, in process, the build
  and imports excluded), as simulated time over CPU time: >= 3,000x real time;
* run: a whole ``tinydsm run`` of 15 minutes with its trace, summary and plot: <= 2.5 CPU-s;
* sweep: ``tinydsm sweep``, 6 configurations x 10 seeds x 30 minutes: <= 40 CPU-s;
* scale: ``tinydsm run --config F`` of the 1,000-skill robot (``tinydsm scale --skills 1000``),
  15 minutes with its plot: <= 10 CPU-s.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

#: (part, agent) -> (target, "min" if the figure must stay below it, else "max"), in CPU-s or x real time
TARGETS = {("loop", "python"): (3000.0, "x"), ("loop", "native"): (3000.0, "x"), ("run", "python"): (2.5, "s"),
           ("sweep", "python"): (40.0, "s"), ("scale", "python"): (10.0, "s"), ("scale", "native"): (10.0, "s")}

_LOOP = """
import json, resource, sys
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import Development
robot = load_robot()
dev = Development(robot, ExperimentConfig(minutes=15.0, seed=int(sys.argv[2])), sys.argv[1])
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
import time
c0, w0 = cpu(), time.perf_counter()
rows = list(dev.rows())
print(json.dumps({"cpu": cpu() - c0, "wall": time.perf_counter() - w0, "sim_s": rows[-1]["t_end_ms"] / 1000}))
"""


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _run(checkout: Path, argv: list[str]) -> tuple[float, float, str]:
    """(CPU s, wall s, stdout) of one process run in ``checkout`` with its own packages first."""
    env = dict(os.environ, PYTHONPATH=str(checkout))
    c0, w0 = _children_cpu(), time.perf_counter()
    out = subprocess.run([sys.executable, *argv], cwd=checkout, env=env, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - w0, _children_cpu() - c0
    if out.returncode:
        raise SystemExit(f"{checkout}: {' '.join(argv)} failed:\n{out.stderr[-2000:]}")
    return cpu, wall, out.stdout


def _measure(checkout: Path, part: str, agent: str, tmp: Path, scaled: Path) -> dict:
    if part == "loop":
        cpu, wall, out = _run(checkout, ["-c", _LOOP, agent, "1"])
        r = json.loads(out.strip().splitlines()[-1])
        return {"cpu": r["cpu"], "wall": r["wall"], "x_cpu": r["sim_s"] / r["cpu"], "x_wall": r["sim_s"] / r["wall"]}
    args = {"run": ["run", "--agent", agent],
            "sweep": ["sweep", "--agent", agent, "--workers", str(os.cpu_count() or 1)],
            "scale": ["run", "--config", str(scaled), "--agent", agent]}[part]
    cpu, wall, _ = _run(checkout, ["-m", "tinydsm", *args, "--out", str(tmp / f"{part}-{agent}")])
    return {"cpu": cpu, "wall": wall}


def _warm(checkout: Path, tmp: Path, scaled: Path, parts: set[str], agents: set[str]) -> None:
    """Build what a first use builds (the compiled drive, the native runtimes), untimed."""
    _run(checkout, ["-m", "tinydsm", "run", "--minutes", "0.2", "--out", str(tmp / "warm")])
    if "native" in agents:
        _run(checkout, ["-m", "tinydsm", "run", "--minutes", "0.2", "--agent", "native", "--out", str(tmp / "warm")])
        if "scale" in parts:
            _run(checkout, ["-m", "tinydsm", "run", "--minutes", "0.1", "--agent", "native", "--config", str(scaled),
                            "--out", str(tmp / "warm")])


def _summary(values: list[float]) -> str:
    return f"{min(values):8.2f} {statistics.median(values):8.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, help="another checkout to measure side by side (e.g. a worktree of main)")
    ap.add_argument("--repeat", type=int, default=3, help="measurements of each figure (default: 3)")
    ap.add_argument("--sweep-repeat", type=int, default=1, help="measurements of the sweep (default: 1)")
    ap.add_argument("--scale-repeat", type=int, default=1, help="measurements of the 1,000-skill run (default: 1)")
    ap.add_argument("--parts", default="loop,run,sweep,scale", help="of loop, run, sweep, scale (default: all)")
    ap.add_argument("--agents", default="python,native", help="of python, native (default: both)")
    ap.add_argument("--json", type=Path, help="also write the figures as JSON")
    args = ap.parse_args()
    parts, agents = args.parts.split(","), args.agents.split(",")
    checkouts = {"after": HERE} if args.before is None else {"before": args.before.resolve(), "after": HERE}
    cases = [(p, a) for p in parts for a in agents if (p, a) in TARGETS]
    results: dict[str, dict[str, list[dict]]] = {name: {} for name in checkouts}
    with tempfile.TemporaryDirectory(prefix="bench-speed-") as t:
        tmp = Path(t)
        scaled = tmp / "scaled.toml"
        _run(HERE, ["-m", "tinydsm", "scale", "--skills", "1000", "-o", str(scaled)])
        for name, checkout in checkouts.items():
            _warm(checkout, tmp / name, scaled, set(parts), set(agents))
        for part, agent in cases:
            n = {"sweep": args.sweep_repeat, "scale": args.scale_repeat}.get(part, args.repeat)
            for _ in range(n):
                for name, checkout in checkouts.items():
                    r = _measure(checkout, part, agent, tmp / name, scaled)
                    results[name].setdefault(f"{part}/{agent}", []).append(r)
                    print(f"  {name:6s} {part}/{agent}: {r['cpu']:.2f} CPU-s, {r['wall']:.2f} wall-s", file=sys.stderr)
    print(f"CPU time = user + system of the process and its children (resource.getrusage); "
          f"{os.cpu_count()} cores, shared")
    print(f"{'figure':16s} {'checkout':8s} {'CPU min':>8s} {'median':>8s} {'wall min':>8s} {'median':>8s}  target")
    for part, agent in cases:
        key = f"{part}/{agent}"
        target, unit = TARGETS[(part, agent)]
        for name in checkouts:
            rs = results[name][key]
            if part == "loop":  # as x real time: higher is better
                fig = [r["x_cpu"] for r in rs]
                ok = min(fig) >= target
                line = f"{_summary(fig)} {_summary([r['x_wall'] for r in rs])}  x real time; >= {target:,.0f}x"
            else:
                fig = [r["cpu"] for r in rs]
                ok = max(fig) <= target
                line = f"{_summary(fig)} {_summary([r['wall'] for r in rs])}  s; <= {target:g} CPU-s"
            print(f"{key:16s} {name:8s} {line} {'met' if ok else 'NOT met'}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
