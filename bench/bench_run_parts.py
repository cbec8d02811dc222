"""Where the CPU time of one whole ``tinydsm run`` goes, part by part, in one fresh process.

    python bench/bench_run_parts.py [--config F] [--agent python|native] [--minutes 15]

The parts are those of ``tinydsm run`` in its order: importing the command, building the
agent and world, the development loop (and within it the agent's steps and the world's
physics), writing the trace and the summary, importing matplotlib, and drawing and writing
development.png. CPU time (resource.getrusage), as other loads inflate wall time. Run a
native agent once before, so that its build is cached and not counted.
"""

from __future__ import annotations

import argparse
import resource
import sys
import tempfile
from pathlib import Path


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main() -> None:
    start = _cpu()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config")
    ap.add_argument("--agent", default="python")
    ap.add_argument("--minutes", type=float, default=15.0)
    args = ap.parse_args()
    parts: list[tuple[str, float]] = []
    mark = [_cpu()]

    def done(name: str) -> None:
        now = _cpu()
        parts.append((name, now - mark[0]))
        mark[0] = now

    import tinydsm.cli.commands.run  # noqa: F401  (what `tinydsm run` imports)
    from tinydsm.sim.world import World
    from tinydsm.cli.commands.common import write_json, write_jsonl
    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.config.robot import load_robot
    from tinydsm.experiments.development import Development
    from tinydsm.model.fixed import q16_to_float
    from tinydsm.experiments.summary import summarise
    done("import the command")
    robot = load_robot(args.config)
    dev = Development(robot, ExperimentConfig(minutes=args.minutes, seed=1), args.agent)
    done("robot, agent and world")
    spans = {"step": 0.0, "world": 0.0}

    def timed(key: str, f):  # noqa: ANN001, ANN202
        def wrapper(*a, **k):  # noqa: ANN002, ANN003, ANN202
            c0 = _cpu()
            try:
                return f(*a, **k)
            finally:
                spans[key] += _cpu() - c0
        return wrapper

    dev.agent.step = timed("step", dev.agent.step)  # type: ignore[method-assign]
    World._advance = timed("world", World._advance)  # type: ignore[method-assign]
    rows = list(dev.rows())
    done("development loop")
    parts += [("  of which agent steps (world included)", spans["step"]), ("  of which physics", spans["world"])]
    with tempfile.TemporaryDirectory() as t:
        out = Path(t)
        write_jsonl(out / "trace.jsonl", rows)
        done("write the trace")
        summary = summarise(robot, rows, seed=1, minutes=args.minutes, health=dev.experiment.health)
        write_json(out / "summary.json", summary.to_json())
        done("summary")
        from tinydsm.experiments.plots import plot_development, pyplot
        pyplot()
        done("import matplotlib")
        plot_development(rows, [s.name for s in robot.skills], out / "development.png", "bench",
                         q16_to_float(robot.im.f_threshold))
        done("development.png")
    total = _cpu() - start
    print(f"{len(rows)} steps, {args.agent} agent, {len(robot.skills)} skills; CPU-s by part "
          f"(interpreter start-up not included):")
    for name, s in parts:
        print(f"  {name:42s} {s:6.3f}")
    print(f"  {'total':42s} {total:6.3f}")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
