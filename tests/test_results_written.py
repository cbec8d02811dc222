"""docs/skills.md's quotes of `bench/bench_verify_written.py`: drawn written (and lighting) robots in
lockstep, Python against the host C++, as the runs of docs/results/written/ hold them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / "docs" / "results" / "written"


def quote(data: dict) -> str:
    """The line the bench prints for the run, without its wall time."""
    last = data["first_seed"] + data["configs"] - 1
    verdict = "identical" if data["diverged"] == 0 else f"{data['diverged']} diverged"
    return (f"{verdict}: {data['configs']} drawn {data['draw']} configs (seeds {data['first_seed']}..{last}), "
            f"{data['steps']} steps in all, {data['minutes']:g} min each")


def test_each_quoted_run_is_its_json():
    text = " ".join((ROOT / "docs" / "skills.md").read_text().split())
    for name, flags in (("written_200", "--configs 200"), ("lighting_60", "--draw lighting --configs 60")):
        data = json.loads((RUNS / f"{name}.json").read_text())
        assert len(data["runs"]) == data["configs"] and sum(r["steps"] for r in data["runs"].values()) == data["steps"]
        assert data["diverged"] == sum(not r["identical"] for r in data["runs"].values())
        assert f"`python bench/bench_verify_written.py {flags}`" in text, name
        assert f'"{quote(data)}"' in text, name


@pytest.mark.slow
def test_the_first_config_of_each_run_runs_as_the_json_says():
    """Config 1 of each draw, run again in lockstep: its steps are the run's, so a change that moves
    the drawn robots' runs fails here until the runs are made again."""
    from tests.csrc.written_configs import draw_lighting, draw_written, world_of
    from tinydsm.toolchain.verify import lockstep

    for name, draw in (("written_200", draw_written), ("lighting_60", draw_lighting)):
        data = json.loads((RUNS / f"{name}.json").read_text())
        seed = data["first_seed"]
        robot = draw(seed)
        run = lockstep(robot, 1, data["minutes"], world=world_of(robot, 1))
        assert run.divergence is None and run.steps == data["runs"][str(seed)]["steps"], name
