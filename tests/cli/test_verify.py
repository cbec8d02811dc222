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
