"""``tinydsm budget`` (tinydsm.commands.budget): report building, exit status, JSON, errors."""

from __future__ import annotations

import io
import json

import pytest

from tinydsm.cli import main
from tinydsm.commands.budget import budget_report, emit
from tinydsm.errors import BudgetError, UsageError
from tinydsm.layout import INT32, UINT8, Layout
from tinydsm.memory import MemoryConfig, Module, Request

BIG = Layout("Big", [("w", INT32, 100)])  # 400 B
SMALL = Layout("Small", [("b", UINT8, 16)])  # 16 B


def plan() -> list[Request]:
    out = [Request(Module.AGENT, BIG, "agent", "startup"),
           Request(Module.SAS, BIG, "sas", "startup")]
    for s in ("ML", "MA"):
        out.append(Request(Module.SKILLS, SMALL, f"skill:{s}", f"skill:{s}"))
        out.append(Request(Module.LEARNERS, SMALL, f"skill:{s}/sa", f"skill:{s}", releasable=True))
    return out


def test_a_plan_that_fits_prints_the_table_and_exits_0():
    report = budget_report(plan(), MemoryConfig())
    out = io.StringIO()
    assert emit(report, as_json=False, out=out) == 0
    text = out.getvalue()
    assert "Total" in text and "Headroom" in text and "Capacity" in text and "ML" in text


def test_over_budget_is_refused_with_exit_2_and_the_last_line_names_the_region():
    report = budget_report(plan(), MemoryConfig(), budget=900)
    out = io.StringIO()
    assert emit(report, as_json=False, out=out) == 2
    assert out.getvalue().splitlines()[-1].startswith("Does not fit: region ")


def test_json_stays_pure_and_the_overflow_line_goes_to_stderr():
    report = budget_report(plan(), MemoryConfig(policy="paper"), budget=1100)
    out, err = io.StringIO(), io.StringIO()
    assert emit(report, as_json=True, out=out, err=err) == 2
    data = json.loads(out.getvalue())
    assert data["fits"] is False and data["overflow_region"] is not None
    assert "does not fit: region" in err.getvalue()


def test_capacity_skill_selects_the_kind_and_an_unknown_one_is_a_usage_error():
    assert budget_report(plan(), MemoryConfig(), capacity_skill="MA").capacity.skill == "MA"
    with pytest.raises(UsageError) as info:
        budget_report(plan(), MemoryConfig(), capacity_skill="NOPE")
    assert info.value.key == "--capacity-skill"


@pytest.mark.parametrize("budget", [0, -5])
def test_a_budget_that_is_not_positive_is_a_budget_error(budget):
    with pytest.raises(BudgetError) as info:
        budget_report(plan(), MemoryConfig(), budget=budget)
    assert info.value.key == "--budget"


def test_a_budget_below_the_startup_is_reported_in_full_before_the_line_naming_it():
    report = budget_report(plan(), MemoryConfig(), budget=100)
    out = io.StringIO()
    assert emit(report, as_json=False, out=out) == 2
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("RAM budget") and any(x.startswith("Total") for x in lines)
    assert lines[-1].startswith("Does not fit: region Agent ")
    assert lines[-1].endswith(f"(the startup allocations alone need {report.startup_bytes:,} B)")


# --- end to end, through the CLI (needs tinydsm.config and tinydsm.agent) ------------------


def test_cli_budget_of_the_built_in_millirobot_fits(capsys):
    assert main(["budget"]) == 0
    out = capsys.readouterr().out
    assert "policy compact" in out and "Total" in out and "253,952" in out


def test_cli_budget_paper_policy_as_json(capsys):
    assert main(["budget", "--policy", "paper", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["policy"] == "paper"
    rows = {m["name"]: m for m in data["modules"]}
    assert rows["Learners"]["used_bytes"] >= rows["Learners"]["requested_bytes"]
    assert data["capacity"]["skill"] == "ML"


def test_cli_budget_too_small_for_the_config_exits_2_naming_the_region(capsys):
    assert main(["budget", "--json"]) == 0
    total = json.loads(capsys.readouterr().out)["total_bytes"]
    assert main(["budget", "--budget", str(total - 1)]) == 2
    assert capsys.readouterr().out.splitlines()[-1].startswith("Does not fit: region ")


def test_cli_a_budget_below_the_startup_prints_the_report_then_exits_2(capsys):
    assert main(["budget", "--budget", "10"]) == 2
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert lines[0].startswith("RAM budget of robot millirobot") and "Headroom" in captured.out
    assert lines[-1].startswith("Does not fit: region ") and "startup allocations" in lines[-1]
    assert captured.err == ""


def test_cli_bad_settings_exit_2_with_one_line(capsys):
    assert main(["budget", "--budget", "0"]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "--budget" in captured.err and captured.out == ""
    assert main(["budget", "--sdk-reserved", "300000"]) == 2
    assert main(["budget", "--capacity-skill", "NOPE"]) == 2


def test_run_refuses_a_robot_whose_plan_exceeds_its_own_memory_budget(tmp_path, capsys):
    from importlib import resources

    text = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(text.replace('[memory]\npolicy = "compact"', '[memory]\npolicy = "compact"\n'
                                'sram_bytes = 16896\nsdk_reserved_bytes = 16384'))
    assert main(["run", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "memory.sram_bytes" in err and "does not fit" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
