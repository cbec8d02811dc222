"""``tinydsm verify``: the lockstep check of Python against C++, and that it can fail.

The mutant test builds a runtime whose q16_mul rounds one unit (2^-16) high and
checks that verify names the step, record, field and values where the model
with the same mutation first leaves the specification's image.
"""

from __future__ import annotations

import json
import shutil
import sys

import pytest

import tinydsm.model.fixed
from tinydsm.sim.world import World
from tinydsm.model.agent import Agent
from tinydsm.cli import main
from tinydsm.config.robot import load_robot
from tinydsm.toolchain.native_build import CSRC, build, load_path
from tinydsm.experiments.replay import replay_step
from tinydsm.toolchain.verify import field_value, locate, lockstep

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="g++ is not installed (scripts/toolchain)")

ROUNDING = "return q16_sat(shift_round_half_up(smul32_wide(a, b)));"
MUTANT = "return q16_sat(shift_round_half_up(smul32_wide(a, b)) + 1);"


def test_verify_is_identical_on_the_built_in_robot(capsys, tmp_path):
    assert main(["verify", "--minutes", "3", "--out", str(tmp_path / "v")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("identical: ") and "-byte image" in out
    report = json.loads((tmp_path / "v" / "report.json").read_text())
    assert report["identical"] and report["steps"] > 50
    assert report["target_cycles"] is None  # no target, no cycles


def test_verify_writes_sizes_and_counts_with_thousands_separators(capsys):
    """As the rest of the tool writes them: millirobot-led's image is 1,360 bytes."""
    assert main(["verify", "--config", "examples/millirobot-led.toml", "--minutes", "0.3"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("identical: ") and out.split(" steps, ", 1)[1].startswith("1,360-byte image ("), out


@pytest.mark.parametrize("args, key", [(["--im-config", "nope"], "--im-config"), (["--minutes", "inf"], "--minutes"),
                                       (["--seeds", "0"], "--seeds")])
def test_bad_arguments_exit_2_with_one_line(args, key, capsys, tmp_path):
    assert main(["verify", *args, "--out", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]
    assert not (tmp_path / "v").exists()


def _python_mutant(monkeypatch) -> None:
    """The same mutation in the model: every module's q16_mul rounds one unit high."""
    original = tinydsm.model.fixed.q16_mul

    def mutant(a: int, b: int) -> int:
        return tinydsm.model.fixed.q16_sat(original(a, b) + 1) if abs(a * b) < 1 << 62 else original(a, b)

    for name, mod in list(sys.modules.items()):
        if name.startswith("tinydsm") and getattr(mod, "q16_mul", None) is original:
            monkeypatch.setattr(mod, "q16_mul", mutant)


def test_a_mutant_runtime_is_caught_at_the_record_and_field_the_model_predicts(tmp_path, monkeypatch):
    robot = load_robot()
    src = tmp_path / "csrc"
    shutil.copytree(CSRC, src)
    fixed = src / "src" / "fixed.cpp"
    text = fixed.read_text()
    assert text.count(ROUNDING) == 1
    fixed.write_text(text.replace(ROUNDING, MUTANT))
    b = build(robot, csrc=src, root=tmp_path / "build")
    mutant = load_path(b.path, b.module)

    run = lockstep(robot, 1, 3.0, module=mutant)
    d = run.divergence
    assert d is not None and d.what == "image" and d.where is not None

    # where the model with the same mutation first leaves the specification, on the same packets
    spec, world = Agent(robot, 1), World(robot.world, 1)
    packets = []
    for _ in range(d.step + 1):
        packets.append(spec.step(world).poses)
        world.reset_if_near_wall()
    _python_mutant(monkeypatch)
    model, ref = Agent(robot, 1), Agent(robot, 1)
    monkeypatch.undo()
    for t, p in enumerate(packets):
        _python_mutant(monkeypatch)
        replay_step(model, p)
        monkeypatch.undo()
        replay_step(ref, p)
        a, m = bytes(ref.memory.sram), bytes(model.memory.sram)
        if a != m:
            off = next(i for i in range(len(a)) if a[i] != m[i])
            break
    else:
        pytest.fail("the model's mutant never diverged")
    assert (t, off) == (d.step, d.offset)
    assert locate(ref.memory, off) == d.where
    assert (d.python, d.native) == (field_value(a, d.where), field_value(m, d.where))  # C++ = the model's mutant
    assert d.line().startswith(f"diverged at step {t}: image byte")


def test_the_experiment_is_read_as_run_reads_it_minutes_overridden_by_the_command_line(capsys, tmp_path):
    """An event past the file's (default) 15 minutes is within a run that --minutes makes longer;
    without --minutes the file's minutes are the run's."""
    exp = tmp_path / "late.toml"
    exp.write_text('[[events]]\nkind = "payload"\nat_min = 0.4\ngrams = 100\n')
    short = tmp_path / "short.toml"
    short.write_text("minutes = 0.5\n" + exp.read_text())
    assert main(["verify", "--experiment", str(short), "--out", str(tmp_path / "v")]) == 0
    assert "1 seed x 0.5 min" in capsys.readouterr().out
    assert json.loads((tmp_path / "v" / "report.json").read_text())["minutes"] == 0.5
    late = tmp_path / "later.toml"
    late.write_text('[[events]]\nkind = "payload"\nat_min = 16\ngrams = 100\n')
    assert main(["verify", "--experiment", str(late), "--minutes", "16.5", "--out", str(tmp_path / "w")]) == 0
    assert "1 seed x 16.5 min" in capsys.readouterr().out
    assert main(["verify", "--experiment", str(late), "--minutes", "1", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "events[0].at_min = 16" in err[0] and "(1.0 min)" in err[0]
    assert not (tmp_path / "x").exists()


def test_an_out_it_cannot_write_in_is_refused_before_the_runs(monkeypatch, capsys):
    """--out under /proc passes the up-front check (its parent is a folder) but no folder can
    be made there: refused when the staging folder is made, before the first seed runs, not
    after every one of them."""
    def no_run(*_args, **_kwargs):
        raise AssertionError("a seed ran before --out was refused")

    monkeypatch.setattr("tinydsm.cli.commands.verify.lockstep", no_run)
    assert main(["verify", "--minutes", "0.05", "--out", "/proc/tinydsm-verify-out"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tinydsm verify: error: --out = '/proc/tinydsm-verify-out': cannot write in /proc") and \
        err.count("\n") == 1, err
