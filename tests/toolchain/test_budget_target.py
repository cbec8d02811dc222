"""``tinydsm budget --target``: the target image's flash and static RAM from its ELF, the DSM
image's static array equal to the memory model's total (default robot under both policies,
the 1,000-skill robot), cycles per step per selected skill and the stack from a replayed
run, in the table and in JSON whose every field is documented in docs/memory.md."""

from __future__ import annotations

import dataclasses
import json
import shutil

import pytest

from tests.plan.test_report import documented_fields, paths
from tinydsm.cli import main
from tinydsm.cli.commands.budget import budget_report
from tinydsm.config.robot import load_robot
from tinydsm.toolchain.elf import elf_sizes, elf_symbol_size
from tinydsm.plan.scale import with_copies

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="g++ is not installed (scripts/toolchain)")


def _with_policy(robot, policy):
    return dataclasses.replace(robot, memory=dataclasses.replace(robot.memory, policy=policy))


@pytest.mark.parametrize("robot", [_with_policy(load_robot(), "compact"), _with_policy(load_robot(), "paper"),
                                   with_copies(load_robot(), "ML", 995)], ids=["compact", "paper", "1000-skills"])
def test_the_dsm_image_in_the_elf_is_the_reports_total(target_build, robot):
    from tinydsm.toolchain import target_build as tb

    built = tb.build(robot)
    total = budget_report(robot, robot.memory).total_bytes
    assert elf_symbol_size(built.elf, "dsm_image") == total
    assert elf_sizes(built.elf).bss >= total


def test_budget_target_json_is_complete_and_documented(target_build, capsys):
    assert main(["budget", "--target", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    t = data["target"]
    assert t["dsm_image_bytes"] == data["total_bytes"] and t["dsm_image_equals_total"]
    assert t["flash_bytes"] == t["text_bytes"] + t["rodata_bytes"] > 10_000
    assert t["static_ram_bytes"] >= t["dsm_image_bytes"]
    assert 0 < t["stack_bytes"] <= t["stack_bound_bytes"]
    assert t["steps"] == sum(s["steps"] for s in t["skills"]) > 50
    for s in t["skills"]:
        assert s["cycles_min"] <= s["cycles_median"] <= s["cycles_max"]
        assert s["median_us"] == round(s["cycles_median"] / 125, 2)
    assert {s["skill"] for s in t["skills"]} <= {s.name for s in load_robot().skills}
    assert paths(t) == documented_fields("JSON target")


def test_budget_target_table(target_build, capsys):
    assert main(["budget", "--target", "--policy", "paper"]) == 0
    out = capsys.readouterr().out
    assert "Cortex-M0+ target image" in out and "= the report's total" in out and "cycles per step" in out


def test_without_target_the_report_says_null(capsys):
    assert main(["budget", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["target"] is None


def test_over_budget_with_target_is_refused_before_building(monkeypatch, capsys):
    from tinydsm.toolchain import target_build as tb

    monkeypatch.setattr(tb, "build", lambda *a, **k: pytest.fail("built an image over budget"))
    assert main(["budget", "--target", "--budget", "100"]) == 2


def test_target_is_refused_with_diff_and_without_the_compiler(monkeypatch, capsys, tmp_path):
    from tinydsm.toolchain import target_build as tb

    a = tmp_path / "a.json"
    a.write_text("{}")
    assert main(["budget", "--diff", str(a), str(a), "--target"]) == 2
    assert "--target" in capsys.readouterr().err
    monkeypatch.setattr(tb, "available", lambda: False)
    assert main(["budget", "--target"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--target" in err[0]
