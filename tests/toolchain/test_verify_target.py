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


def test_verify_target_prints_and_writes_each_skill_s_cycles_per_step(target_build, capsys, tmp_path):
    """docs/verify.md: with --target, each skill's median and max cycles per step (the SDK's
    divider charged, as the firmware divides) and their ms at the firmware's 125 MHz, printed
    beside the paper's 10 to 30 ms and written to report.json; measured here again from the
    same run's lockstep."""
    import statistics

    from tinydsm.toolchain.target_agent import target_for

    assert main(["verify", "--target", "--minutes", "1", "--first-seed", "2", "--out", str(tmp_path / "v")]) == 0
    out = capsys.readouterr().out.splitlines()
    cycles = json.loads((tmp_path / "v" / "report.json").read_text())["target_cycles"]
    robot = load_robot()
    run = lockstep(robot, 2, 1.0, target=target_for(robot, divider="sdk"))
    by_skill: dict[str, list[int]] = {}
    for c in run.costs:
        by_skill.setdefault(c.skill, []).append(c.cycles)
    assert cycles["divider"] == "sdk" and cycles["clock_hz"] == 125_000_000 and cycles["paper_step_ms"] == [10, 30]
    assert [s["skill"] for s in cycles["skills"]] == [s.name for s in robot.skills if s.name in by_skill]
    assert out[1] == ("cycles per step on the Cortex-M0+ (sdk divider), ms at 125 MHz against the paper's 10 to 30 ms "
                      "a learning step:")
    assert len(out) == 2 + len(by_skill)
    for s, line in zip(cycles["skills"], out[2:]):
        got = sorted(by_skill[s["skill"]])
        median = statistics.median_low(got)
        assert (s["steps"], s["cycles_min"], s["cycles_median"], s["cycles_max"]) == (len(got), got[0], median, got[-1])
        assert s["ms_median"] == pytest.approx(median / 125_000)
        assert s["ms_max"] == pytest.approx(got[-1] / 125_000)
        assert line.split() == [s["skill"], str(len(got)), "steps:", "median", f"{median:,}",
                                f"({median / 125_000:.3f}", "ms),", "max", f"{got[-1]:,}", f"({got[-1] / 125_000:.3f}",
                                "ms)"]


def test_after_a_divergence_no_cycles_are_printed_or_written(target_build, capsys, tmp_path, monkeypatch):
    """docs/verify.md: a cost is the target's only where it decided as the model did."""
    from tinydsm.toolchain.target_agent import TargetAgent, TargetStepError

    real, calls = TargetAgent.replay, []

    def refuses(self, poses, scalars=()):
        calls.append(1)
        if len(calls) == 4:  # step 3
            raise TargetStepError(7, "dsm_replay_step")
        return real(self, poses, scalars)

    monkeypatch.setattr(TargetAgent, "replay", refuses)
    assert main(["verify", "--target", "--minutes", "1", "--out", str(tmp_path / "v")]) == 1
    captured = capsys.readouterr()
    assert captured.out == "" and "diverged at step 3: result the Cortex-M0+ step failed" in captured.err
    report = json.loads((tmp_path / "v" / "report.json").read_text())
    assert not report["identical"] and report["target_cycles"] is None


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


@pytest.mark.slow
def test_the_built_in_and_the_written_millirobot_are_identical_on_the_image_as_docs_skills_md_says(capsys, tmp_path):
    """docs/skills.md: `verify --target` of the built-in robot and of examples/millirobot-written.toml,
    1 seed x 15 min (the defaults), identical on the image, with the step count it quotes."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    text = " ".join((root / "docs" / "skills.md").read_text().split())
    quoted = "`tinydsm verify --target` and `tinydsm verify --config examples/millirobot-written.toml --target` " \
             "are identical on the image too ("
    assert quoted in text
    steps, rest = text.split(quoted, 1)[1].split(" steps each, ", 1)
    assert rest.startswith("1 seed x 15 min)")
    for config in ([], ["--config", str(root / "examples" / "millirobot-written.toml")]):
        assert main(["verify", "--target", *config, "--out", str(tmp_path / "v")]) == 0
        out = capsys.readouterr().out
        assert out.startswith(f"identical: {steps} steps, ") and "(Python and C++ and Cortex-M0+; 1 seed x 15 min" in out
