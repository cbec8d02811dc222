"""``tinydsm verify --target``: Python, the host build and the Cortex-M0+ image in lockstep,
identical over short whole runs for SA and Q; a mutant target image is caught and named as
the target's divergence, while the host build still agrees."""

from __future__ import annotations

import json
import shutil

import pytest

from tinydsm.cli import main
from tinydsm.config.robot import load_robot
from tinydsm.toolchain.native_build import CSRC
from tinydsm.toolchain.verify import HOST, TARGET, lockstep

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="g++ is not installed (scripts/toolchain)")

ROUNDING = "return q16_sat(shift_round_half_up(smul32_wide(a, b)));"
MUTANT = "return q16_sat(shift_round_half_up(smul32_wide(a, b)) + 1);"


@pytest.mark.parametrize("learner", ["sa", "q"])
def test_a_short_run_is_identical_three_ways(target_build, learner, capsys, tmp_path):
    assert main(["verify", "--target", "--minutes", "2", "--learner", learner, "--out", str(tmp_path / "v")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("identical: ") and "Python and C++ and Cortex-M0+" in out
    report = json.loads((tmp_path / "v" / "report.json").read_text())
    assert report["identical"] and report["sides"] == ["Python", HOST, TARGET] and report["steps"] > 50
    assert report["runs"][0]["sides"] == [HOST, TARGET]


def test_the_costs_of_every_target_step_are_kept(target, target_build):
    run = lockstep(load_robot(), 2, 0.5, target=target)
    assert run.divergence is None and len(run.costs) == run.steps > 10
    assert all(c.instructions > 1000 and c.cycles > c.instructions and c.stack_bytes > 0 for c in run.costs)


def test_a_mutant_target_image_is_named_as_the_target_s_divergence(target_build, tmp_path):
    from tinydsm.toolchain.target import Target
    from tinydsm.toolchain import target_build as tb

    src = tmp_path / "csrc"
    shutil.copytree(CSRC, src)
    fixed = src / "src" / "fixed.cpp"
    text = fixed.read_text()
    assert text.count(ROUNDING) == 1
    fixed.write_text(text.replace(ROUNDING, MUTANT))
    robot = load_robot()
    mutant = Target(tb.build(robot, csrc=src, root=tmp_path / "build").elf)
    run = lockstep(robot, 1, 3.0, target=mutant)
    d = run.divergence
    assert d is not None and d.side == TARGET, "the host build is the specification's; only the target differs"
    assert d.what == "image" and d.where is not None and d.python != d.native
    assert f", {TARGET} {d.native}" in d.line() and d.line().startswith(f"diverged at step {d.step}: image byte")
    assert run.as_json()["divergence"]["side"] == TARGET


def test_without_the_arm_compiler_target_is_refused_in_one_line(monkeypatch, capsys, tmp_path):
    from tinydsm.toolchain import target_build as tb

    monkeypatch.setattr(tb, "available", lambda: False)
    assert main(["verify", "--target", "--minutes", "1", "--out", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--target" in err[0]
    assert not (tmp_path / "v").exists()


@pytest.mark.parametrize("name", ["led-robot", "millirobot-led"])
def test_a_lighting_robot_is_identical_three_ways(name):
    """Scalar packets and the LED's commands through the Cortex-M0+ image's mailbox, in the test
    double of an LED (tests/led_world.py)."""
    from pathlib import Path

    from tests.led_world import LedWorld

    robot = load_robot(Path(__file__).resolve().parents[2] / "examples" / f"{name}.toml")
    run = lockstep(robot, 1, 1.0, world=LedWorld(robot, 1), target=True)
    assert run.divergence is None, run.divergence
    assert run.sides == (HOST, TARGET) and run.steps > 30
