"""``tinydsm budget`` (tinydsm.cli.commands.budget): report building, exit status, JSON, errors."""

from __future__ import annotations

import io
import json
import os

import pytest

from tinydsm.cli import main
from tinydsm.cli.commands.budget import budget_report, emit
from tinydsm.model.errors import BudgetError, UsageError
from tinydsm.config.robot import load_robot
from tinydsm.model.memory import MemoryConfig

def robot():
    """The built-in millirobot: 832 B under compact (376 B at startup), 1,320 B under paper."""
    return load_robot()


def test_a_plan_that_fits_prints_the_table_and_exits_0():
    report = budget_report(robot(), MemoryConfig())
    out = io.StringIO()
    assert emit(report, as_json=False, out=out) == 0
    text = out.getvalue()
    assert "Total" in text and "Headroom" in text and "Capacity" in text and "ML" in text


def test_over_budget_is_refused_with_exit_2_and_one_line_on_stderr_names_the_region():
    report = budget_report(robot(), MemoryConfig(), budget=800)
    out, err = io.StringIO(), io.StringIO()
    assert emit(report, as_json=False, out=out, err=err) == 2
    assert "Total" in out.getvalue() and "does not fit" not in out.getvalue().lower()
    assert err.getvalue().startswith("tinydsm budget: error: does not fit: region ")
    assert err.getvalue().count("\n") == 1


def test_json_stays_pure_and_the_overflow_line_goes_to_stderr():
    report = budget_report(robot(), MemoryConfig(policy="paper"), budget=1100)
    out, err = io.StringIO(), io.StringIO()
    assert emit(report, as_json=True, out=out, err=err) == 2
    data = json.loads(out.getvalue())
    assert data["fits"] is False and data["overflow_region"] is not None
    assert "does not fit: region" in err.getvalue()


@pytest.mark.parametrize("name", ["NOPE", ""])
def test_capacity_skill_selects_the_kind_and_an_unknown_one_is_a_usage_error(name):
    """An empty name is no skill either: refused, not taken for the default ML."""
    assert budget_report(robot(), MemoryConfig(), capacity_skill="MA").capacity.skill == "MA"
    with pytest.raises(UsageError) as info:
        budget_report(robot(), MemoryConfig(), capacity_skill=name)
    assert (info.value.key, info.value.value) == ("--capacity-skill", name)


@pytest.mark.parametrize("budget", [0, -5, 1 << 32, 10**20])
def test_a_budget_that_is_not_positive_or_over_uint32_is_a_budget_error(budget):
    with pytest.raises(BudgetError) as info:
        budget_report(robot(), MemoryConfig(), budget=budget)
    assert info.value.key == "--budget"


def test_a_budget_below_the_startup_is_reported_in_full_and_the_line_naming_it_goes_to_stderr():
    report = budget_report(robot(), MemoryConfig(), budget=200)
    out, err = io.StringIO(), io.StringIO()
    assert emit(report, as_json=False, out=out, err=err) == 2
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("RAM budget") and any(x.startswith("Total") for x in lines)
    assert err.getvalue().startswith("tinydsm budget: error: does not fit: region Agent ")
    assert err.getvalue().endswith(f"(the startup allocations alone need {report.startup_bytes:,} B)\n")


# --- end to end, through the CLI (needs tinydsm.config.robot and tinydsm.model.agent) ------------------


def test_cli_the_largest_budget_gives_a_report_that_diff_reads(tmp_path, capsys):
    """Its capacity is the representation's, as it is at a budget only the API takes (10^30):
    the plan of MAX_SKILLS skills fits both, and is placed once (a search reuses the plans the
    last one placed, tinydsm/plan/capacity.py): one test, as placing it takes seconds."""
    from tinydsm.model.kg import MAX_SKILLS
    from tinydsm.plan.capacity import skill_capacity

    assert main(["budget", "--json", "--budget", str((1 << 32) - 1)]) == 0
    (tmp_path / "a.json").write_text(capsys.readouterr().out)
    assert main(["budget", "--diff", str(tmp_path / "a.json"), str(tmp_path / "a.json")]) == 0
    assert "Budget" in capsys.readouterr().out
    assert main(["budget", "--json", "--budget", str(1 << 32)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == ("tinydsm budget: error: --budget = 4294967296: must be a positive number of bytes, "
                                 "at most 4294967295 (sizes and addresses are uint32)\n")
    robot = load_robot()
    capacity = json.loads((tmp_path / "a.json").read_text())["capacity"]
    assert capacity["count"] == MAX_SKILLS - len(robot.skills) and capacity["limited_by"].startswith("representation")
    cap = skill_capacity(robot, "ML", MemoryConfig(), 10 ** 30)
    assert cap.count == MAX_SKILLS - len(robot.skills)
    assert cap.limited_by.startswith("representation")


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
    assert capsys.readouterr().err.startswith(f"tinydsm budget: error: --budget = {total - 1}: does not fit: region ")


@pytest.mark.parametrize("budget", [800, 616, 100])
def test_cli_the_refusal_says_how_far_the_whole_image_is_over_when_regions_follow_the_one_named(capsys, budget):
    """The first region past the budget may be far from the end: a plan of 840 B in 616 B has its
    Scheduler region end 128 B past, but must lose 224 B; the line says both, as the headroom does."""
    assert main(["budget", "--json", "--budget", str(budget)]) == 2
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    region = next(r for r in data["regions"] if r["name"] == data["overflow_region"])
    past = region["base"] + region["size"] - budget
    assert f"ends {past:,} B past the {budget:,} B budget" in captured.err
    whole = f"; the whole image of {data['total_bytes']:,} B is {-data['headroom_bytes']:,} B over"
    assert (whole in captured.err) == (region["name"] != "MM")  # MM, the last region, ends where the image does
    assert past == data["overflow_bytes"] and (past < -data["headroom_bytes"]) == (region["name"] != "MM")


def test_cli_a_budget_below_the_startup_prints_the_report_then_exits_2(capsys):
    assert main(["budget", "--budget", "10"]) == 2
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert lines[0].startswith("RAM budget of robot millirobot") and "Headroom" in captured.out
    assert "does not fit" not in captured.out.lower()  # the report on stdout, the refusal on stderr
    assert captured.err.startswith("tinydsm budget: error: --budget = 10: does not fit: region ")
    assert "startup allocations" in captured.err and captured.err.count("\n") == 1


def test_cli_budget_100_refuses_on_stderr_in_table_and_json_alike(capsys):
    for argv in (["budget", "--budget", "100"], ["budget", "--budget", "100", "--json"]):
        assert main(argv) == 2
        captured = capsys.readouterr()
        assert captured.err.splitlines() == [captured.err.strip()] and "does not fit: region" in captured.err
        assert captured.err.startswith("tinydsm budget: error: --budget = 100: does not fit: region ")
        assert "100 B budget" in captured.err and "does not fit" not in captured.out.lower()


def test_cli_a_config_over_its_own_budget_is_refused_naming_its_memory_as_run_does(tmp_path, capsys):
    from importlib import resources

    text = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(text.replace('[memory]\npolicy = "compact"', '[memory]\npolicy = "compact"\n'
                                'sram_bytes = 16896\nsdk_reserved_bytes = 16384'))
    assert main(["budget", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tinydsm budget: error: memory.sram_bytes = 16896: does not fit: region ")
    assert main(["budget", "--config", str(cfg), "--sdk-reserved", "16300"]) == 2
    assert capsys.readouterr().err.startswith("tinydsm budget: error: --sdk-reserved = 16300: does not fit: ")


def test_cli_target_of_a_robot_with_no_masterable_skill_is_one_line_exit_2(capsys):
    # refused before the image is built (no toolchain needed): no step to measure cycles on
    assert main(["budget", "--target", "--config", "examples/no-motors.toml"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert "--target" in captured.err and "no masterable skills" in captured.err


def test_cli_bad_settings_exit_2_with_one_line(capsys):
    assert main(["budget", "--budget", "0"]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "--budget" in captured.err and captured.out == ""
    assert main(["budget", "--sdk-reserved", "300000"]) == 2
    assert main(["budget", "--capacity-skill", "NOPE"]) == 2


def test_the_budget_and_the_sdk_reservation_together_are_refused(capsys):
    """--budget gives the budget itself, so an --sdk-reserved beside it would be ignored."""
    assert main(["budget", "--budget", "5000", "--sdk-reserved", "5"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == (
        "tinydsm budget: error: --sdk-reserved = 5: does not apply with --budget, which gives the budget itself "
        "(the SRAM less the reservation otherwise)\n")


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


# --- --detail, persistent/releasable, schema -----------------------------------------------


def budget_json(capsys, *argv: str) -> dict:
    assert main(["budget", "--json", *argv]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("policy", ["compact", "paper"])
def test_cli_detail_lists_every_record_in_address_order_in_table_and_json(capsys, policy):
    data = budget_json(capsys, "--policy", policy, "--detail")
    records = data["records"]
    assert len(records) == sum(m["count"] for m in data["modules"])
    assert [r["address"] for r in records] == sorted(r["address"] for r in records)
    for r, nxt in zip(records, records[1:]):
        assert r["address"] + r["allocated_bytes"] <= nxt["address"]  # no overlap
    assert all(r["padding_bytes"] == r["allocated_bytes"] - r["requested_bytes"] >= 0
               for r in records)
    assert sum(r["allocated_bytes"] for r in records) == data["allocated_bytes"]
    assert {r["module"] for r in records} == {m["name"] for m in data["modules"]}
    assert main(["budget", "--policy", policy, "--detail"]) == 0
    table = capsys.readouterr().out.splitlines()
    start = table.index(f"Records in address order ({len(records)})")
    lines = table[start + 3:start + 3 + len(records)]
    for line, r in zip(lines, records):
        cells = line.split()
        assert cells[0] == f"{r['address']:#07x}" and r["tag"] in cells and r["module"] in cells
        assert cells[-3:] == [f"{r['requested_bytes']:,}", f"{r['allocated_bytes']:,}",
                              f"{r['padding_bytes']:,}"]


def test_cli_json_has_no_records_without_detail_and_a_schema_version(capsys):
    data = budget_json(capsys)
    assert "records" not in data
    assert data["schema_version"] == 1 and data["kind"] == "tinydsm.budget"
    assert data["robot"] == "millirobot"
    assert all(m["share"] == round(m["share"], 1) for m in data["modules"])
    assert data["capacity"]["limited_by"] == "memory"


@pytest.mark.parametrize("policy", ["compact", "paper"])
def test_cli_persistent_and_releasable_split_the_allocated_bytes(capsys, policy):
    data = budget_json(capsys, "--policy", policy, "--detail")
    learners = sum(r["allocated_bytes"] for r in data["records"] if r["releasable"])
    assert learners > 0 and data["releasable_bytes"] == learners
    assert data["persistent_bytes"] + data["releasable_bytes"] == data["allocated_bytes"]
    assert main(["budget", "--policy", policy]) == 0
    lines = {x.split()[0]: x.split() for x in capsys.readouterr().out.splitlines() if x}
    assert lines["Releasable"][1] == f"{learners:,}"
    assert lines["Persistent"][1] == f"{data['persistent_bytes']:,}"


def write_variant(tmp_path, name: str, old: str, new: str):
    from importlib import resources

    text = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


def test_cli_without_resource_balancing_nothing_is_releasable(tmp_path, capsys):
    cfg = write_variant(tmp_path, "held.toml", '[memory]\n', '[memory]\nresource_balancing = false\n')
    data = budget_json(capsys, "--config", str(cfg))
    assert data["releasable_bytes"] == 0 and data["persistent_bytes"] == data["allocated_bytes"]
    assert main(["budget", "--config", str(cfg)]) == 0
    assert "resource balancing off" in capsys.readouterr().out


def test_cli_capacity_line_says_what_limits_it(capsys):
    assert main(["budget"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("Capacity"))
    assert " more ML skills (limited by memory; " in line


# --- never developable -------------------------------------------------------------------


def test_cli_the_robot_with_no_motors_is_billed_but_its_skills_are_named_undevelopable(capsys):
    assert main(["budget", "--config", "examples/no-motors.toml"]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("Undevelopable"))
    assert "AML, AMA:" in line and "never develop" in line
    data = budget_json(capsys, "--config", "examples/no-motors.toml")
    assert data["never_developable"] == ["AML", "AMA"]
    assert {m["name"]: m["count"] for m in data["modules"]}["Skills"] == 4  # still billed
    assert budget_json(capsys)["never_developable"] == []


def test_a_skill_whose_prerequisite_is_never_developable_is_never_developable(tmp_path):
    from tinydsm.cli.commands.budget import never_developable
    from tinydsm.config.robot import load_robot

    # AML drives a motor the body lacks: ML (needs AML) and MS (needs ML) follow it
    cfg = write_variant(tmp_path, "m3.toml", 'm2 = "motor"\n', 'm2 = "motor"\nm3 = "motor"\n')
    text = cfg.read_text()
    aml = text.index('name = "AML"')
    cfg.write_text(text[:aml] + text[aml:].replace('actuators = ["m1", "m2"]',
                                                   'actuators = ["m1", "m3"]', 1))
    assert never_developable(load_robot(str(cfg))) == ("AML", "ML", "MS")
    assert never_developable(load_robot(None)) == ()


# --- --trace -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def traced_run(tmp_path_factory):
    """A short `tinydsm run` of the built-in millirobot: (trace path, its rows)."""
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "--minutes", "4", "--out", str(out)]) == 0
    path = out / "trace.jsonl"
    return path, [json.loads(x) for x in path.read_text().splitlines()]


def test_cli_a_run_with_another_learner_is_budgeted_with_the_same_learner(tmp_path, capsys):
    out = tmp_path / "q"
    assert main(["run", "--minutes", "1", "--learner", "q", "--out", str(out)]) == 0
    capsys.readouterr()
    trace = str(out / "trace.jsonl")
    refused(capsys, ["budget", "--trace", trace], "summary.json has learner q, the config sa",
            "budget it with --learner q")
    data = budget_json(capsys, "--trace", trace, "--learner", "q")
    assert data["run"]["peak_bytes"] <= data["total_bytes"]
    q_total = budget_json(capsys, "--learner", "q")["total_bytes"]
    assert data["total_bytes"] == q_total != budget_json(capsys)["total_bytes"]  # the q learner's records differ
    refused(capsys, ["budget", "--learner", "ga"], "--learner = 'ga': unknown learner")


@pytest.mark.parametrize("how", [["--resume", "{image}"], ["--power-cuts", "1"]], ids=["resumed", "power cuts"])
def test_cli_a_trace_of_this_config_not_from_its_start_is_refused_for_what_it_is(tmp_path, capsys, traced_run, how):
    image = traced_run[0].with_name("image.bin")
    out = tmp_path / "o"
    assert main(["run", "--minutes", "0.5", "--seed", "2", *[w.format(image=image) for w in how],
                 "--out", str(out)]) == 0
    capsys.readouterr()
    err = refused(capsys, ["budget", "--trace", str(out / "trace.jsonl")], "--trace")
    assert ("a resumed run" if how[0] == "--resume" else "the agent rebooted") in err
    assert "another robot config" not in err


def test_cli_trace_sets_the_runs_peak_and_final_beside_the_worst_case(capsys, traced_run):
    path, rows = traced_run
    data = budget_json(capsys, "--trace", str(path))
    run = data["run"]
    samples = [r["mem_in_use"] for r in rows]
    assert run["steps"] == len(rows) and run["policy"] == "compact"
    assert run["recorded_peak_bytes"] == max(samples) and run["recorded_final_bytes"] == samples[-1]
    assert run["final_bytes"] == samples[-1]  # same policy: the replay is the recording
    assert max(samples) <= run["peak_bytes"] <= data["allocated_bytes"]
    assert main(["budget", "--trace", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    peak = next(x for x in lines if x.startswith("Run peak"))
    assert f"{run['peak_bytes']:,}" in peak and str(path) in peak
    assert f"of the worst case {data['allocated_bytes']:,} B" in peak
    assert any(x.startswith("Run final") and f"{samples[-1]:,}" in x for x in lines)


def test_cli_trace_under_another_policy_replays_the_run_under_it(capsys, traced_run):
    path, rows = traced_run
    compact = budget_json(capsys, "--trace", str(path))["run"]
    paper = budget_json(capsys, "--trace", str(path), "--policy", "paper")
    run = paper["run"]
    assert run["policy"] == "compact"  # what the run allocated with
    assert run["recorded_peak_bytes"] == compact["recorded_peak_bytes"]
    assert compact["peak_bytes"] < run["peak_bytes"] <= paper["allocated_bytes"]  # 64 B blocks
    assert main(["budget", "--trace", str(path), "--policy", "paper"]) == 0
    assert "replayed under policy paper; the run allocated under compact" in capsys.readouterr().out


def refused(capsys, argv: list[str], *words: str) -> str:
    """Run argv; it must exit 2 with one line on stderr naming words, and print nothing else."""
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1, captured
    for w in words:
        assert w in captured.err, captured.err
    return captured.err


def test_cli_a_trace_of_another_robot_is_refused(capsys, traced_run):
    path, _ = traced_run
    err = refused(capsys, ["budget", "--config", "examples/no-motors.toml", "--trace", str(path)],
                  "--trace", str(path), "another robot config")
    assert "robot millirobot" in err  # the summary.json beside the trace says so


def test_cli_a_trace_of_another_robot_is_refused_by_its_skills_without_a_summary(
        tmp_path, capsys, traced_run):
    path, _ = traced_run
    alone = tmp_path / "trace.jsonl"
    alone.write_text(path.read_text())
    refused(capsys, ["budget", "--config", "examples/no-motors.toml", "--trace", str(alone)],
            "--trace", "skills", "not in the config")


def test_cli_a_trace_of_the_same_skills_under_another_plan_is_refused_by_its_bytes(
        tmp_path, capsys):
    # the same robot and skills, allocated under paper: only the replay can tell
    cfg = write_variant(tmp_path, "paper.toml", 'policy = "compact"', 'policy = "paper"')
    assert main(["run", "--config", str(cfg), "--minutes", "1", "--out", str(tmp_path / "o")]) == 0
    capsys.readouterr()
    trace = tmp_path / "o" / "trace.jsonl"
    assert main(["budget", "--config", str(cfg), "--trace", str(trace)]) == 0
    capsys.readouterr()
    refused(capsys, ["budget", "--trace", str(trace)], "--trace", "step 0 holds", "B, the plan")


def test_cli_a_tampered_trace_is_refused_at_the_first_row_that_disagrees(
        tmp_path, capsys, traced_run):
    path, rows = traced_run
    bad = [dict(r) for r in rows]
    bad[2]["mem_in_use"] += 8
    trace = tmp_path / "trace.jsonl"
    trace.write_text("".join(json.dumps(r) + "\n" for r in bad))
    refused(capsys, ["budget", "--trace", str(trace)], "--trace", f"step {bad[2]['step']} holds")


@pytest.mark.parametrize("content, words", [
    (None, "cannot be read"),
    ("", "has no rows"),
    ("{not json\n", "line 1 is not JSON"),
    ('{"step": 0}\n', "line 1 is not a `tinydsm run` trace row"),
    ('[1, 2]\n', "is not a `tinydsm run` trace row"),
    ('{"step": 0, "mem_in_use": 8, "events": [1], "selected": "AML", "pool": [], "skills": {}}\n',
     "no 'events' that is a list of strings"),
])
def test_cli_a_bad_trace_file_is_refused_with_one_line(tmp_path, capsys, content, words):
    trace = tmp_path / "trace.jsonl"
    if content is not None:
        trace.write_text(content)
    refused(capsys, ["budget", "--trace", str(trace)], "--trace", str(trace), words)
    refused(capsys, ["budget", "--trace", str(tmp_path)], "--trace", "is a folder")


# --- --diff ------------------------------------------------------------------------------


def save_report(capsys, path, *argv: str):
    assert main(["budget", "--json", *argv]) == 0
    path.write_text(capsys.readouterr().out)
    return json.loads(path.read_text())


def test_cli_diff_of_two_policies(tmp_path, capsys):
    a = save_report(capsys, tmp_path / "a.json")
    b = save_report(capsys, tmp_path / "b.json", "--policy", "paper")
    assert main(["budget", "--diff", str(tmp_path / "a.json"), str(tmp_path / "b.json"),
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["kind"] == "tinydsm.budget-diff" and d["schema_version"] == 1
    assert (d["a"]["policy"], d["b"]["policy"]) == ("compact", "paper")
    rows_a = {m["name"]: m for m in a["modules"]}
    rows_b = {m["name"]: m for m in b["modules"]}
    assert [m["name"] for m in d["modules"]] == list(rows_a)
    for m in d["modules"]:
        n = m["name"]
        assert m["used"]["delta"] == rows_b[n]["used_bytes"] - rows_a[n]["used_bytes"]
        assert m["requested"]["delta"] == rows_b[n]["requested_bytes"] - rows_a[n]["requested_bytes"]
    for key in ("total_bytes", "headroom_bytes", "budget_bytes", "persistent_bytes",
                "releasable_bytes"):
        assert d[key] == {"a": a[key], "b": b[key], "delta": b[key] - a[key]}
    assert d["total_bytes"]["delta"] > 0 and d["headroom_bytes"]["delta"] == -d["total_bytes"]["delta"]
    assert d["capacity"]["delta"] == b["capacity"]["count"] - a["capacity"]["count"] < 0
    assert main(["budget", "--diff", str(tmp_path / "a.json"), str(tmp_path / "b.json")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("RAM budget diff: A = ") and "policy paper" in lines[0]
    learners = next(x.split() for x in lines if x.startswith("Learners"))
    m = next(m for m in d["modules"] if m["name"] == "Learners")
    assert learners[1:] == [f"{m['requested']['a']:,}", f"{m['requested']['b']:,}",
                            f"{m['requested']['delta']:+,}", f"{m['used']['a']:,}",
                            f"{m['used']['b']:,}", f"{m['used']['delta']:+,}"]
    cap = next(x for x in lines if x.startswith("Capacity"))
    assert f"({d['capacity']['delta']:+,})" in cap


def test_cli_diff_of_a_report_with_itself_is_all_zero(tmp_path, capsys):
    save_report(capsys, tmp_path / "a.json", "--detail", "--config", "examples/no-motors.toml")
    assert main(["budget", "--diff", str(tmp_path / "a.json"), str(tmp_path / "a.json"),
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert all(m["used"]["delta"] == m["requested"]["delta"] == 0 for m in d["modules"])
    assert d["total_bytes"]["delta"] == 0 and d["capacity"]["delta"] is None  # no ML skill


def test_cli_diff_refuses_what_is_not_a_budget_report_of_this_schema(tmp_path, capsys, traced_run):
    good = tmp_path / "good.json"
    report = save_report(capsys, good)
    cases = {
        "missing.json": (None, "cannot be read"),
        "text.json": ("not json", "not JSON"),
        "summary.json": (traced_run[0].with_name("summary.json").read_text(), "not a budget report"),
        "list.json": ("[1, 2]", "not a budget report"),
        "v2.json": (json.dumps(dict(report, schema_version=2)), "schema_version 2; this tinydsm reads 1"),
        "v0.json": (json.dumps({k: v for k, v in report.items() if k != "schema_version"}),
                    "schema_version None"),
        "broken.json": (json.dumps(dict(report, total_bytes="648")), "'total_bytes'"),
        "modules.json": (json.dumps(dict(report, modules=[{"name": "Agent"}])), "'modules'"),
    }
    for name, (content, words) in cases.items():
        path = tmp_path / name
        if content is not None:
            path.write_text(content)
        refused(capsys, ["budget", "--diff", str(good), str(path)], "--diff", str(path), words)
        refused(capsys, ["budget", "--diff", str(path), str(good), "--json"], "--diff", words)
    assert main(["budget", "--diff", str(good), str(good), "--json"]) == 0
    (tmp_path / "d.json").write_text(capsys.readouterr().out)
    refused(capsys, ["budget", "--diff", str(good), str(tmp_path / "d.json")],
            "a budget diff, not a budget report")
    refused(capsys, ["budget", "--diff", str(good), str(tmp_path)], "is a folder")


def test_cli_diff_refuses_the_options_of_a_single_report(tmp_path, capsys):
    good = tmp_path / "good.json"
    save_report(capsys, good)
    refused(capsys, ["budget", "--diff", str(good), str(good), "--policy", "paper"],
            "--policy = 'paper': does not apply with --diff")
    refused(capsys, ["budget", "--diff", str(good), str(good), "--detail", "--budget", "9"],
            "--budget = 9: does not apply with --diff, which compares two saved reports")
    with pytest.raises(SystemExit) as info:  # argparse wants two files
        main(["budget", "--diff", str(good)])
    assert info.value.code == 2 and "--diff: expected 2 arguments" in capsys.readouterr().err


def test_each_command_line_is_parsed_afresh(capsys):
    """main keeps one parser per command for the process (tinydsm/cli/__init__.py): what one
    command line gave is not the next one's default."""
    from pathlib import Path

    led = Path(__file__).resolve().parents[2] / "examples" / "led-robot.toml"
    assert main(["budget", "--config", str(led)]) == 0
    first = capsys.readouterr().out
    assert main(["budget"]) == 0
    second = capsys.readouterr().out
    assert "led_robot" in first and "led_robot" not in second and "millirobot" in second


def test_cli_the_firmware_line_says_what_the_generated_firmware_leaves_of_main_sram(capsys):
    from tests.plan.test_report import documented_fields, paths
    from tinydsm.codegen.pico import FIRMWARE_RAM_BYTES
    from tinydsm.config import rp2040

    assert main(["budget", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    f = data["firmware"]
    assert paths(f) == documented_fields("JSON firmware")
    assert f == {"log": "usb", "own_ram_bytes": FIRMWARE_RAM_BYTES["usb"], "main_sram_bytes": rp2040.RAM_BYTES,
                 "spare_bytes": rp2040.RAM_BYTES - FIRMWARE_RAM_BYTES["usb"] - data["total_bytes"], "fits": True,
                 "capacity": 2_423}
    assert main(["budget"]) == 0
    lines = capsys.readouterr().out.splitlines()
    at = next(i for i, x in enumerate(lines) if x.startswith("Firmware"))
    assert lines[at - 1].startswith("Headroom") and lines[at].split()[1] == f"{f['spare_bytes']:,}"
    assert lines[at].endswith(f"spare in the 262,144 B main SRAM beside the firmware's own 12,288 B "
                              f"([firmware] log = 'usb')")


@pytest.fixture(scope="module")
def s2464(tmp_path_factory):
    """`tinydsm scale --skills 2464`: the robot whose image the firmware cannot hold, written once
    for the tests that budget it (its 2,468 skills take a second to scale)."""
    path = tmp_path_factory.mktemp("scaled") / "s2464.toml"
    assert main(["scale", "--skills", "2464", "-o", str(path)]) == 0
    return path


def test_cli_a_plan_within_its_budget_that_the_firmware_cannot_hold_is_refused_as_generate_refuses_it(
        tmp_path, capsys, s2464):
    """docs/memory.md: the robot with 2,464 ML skills fits its budget with 40 B to spare, but its image
    and the USB log's firmware need more than the main SRAM: budget says so before generate is run,
    with generate's own line; with the link's log (6,144 B) the same image links."""
    from tinydsm.codegen.pico import render_project

    config = s2464
    capsys.readouterr()
    assert main(["budget", "--config", str(config), "--json"]) == 2
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["fits"] and data["headroom_bytes"] == 40
    assert data["firmware"]["spare_bytes"] == -4_056 and data["firmware"]["fits"] is False
    with pytest.raises(BudgetError) as refused:
        render_project(load_robot(config))
    assert captured.err == f"tinydsm budget: error: {refused.value}\n"
    assert main(["budget", "--config", str(config)]) == 2
    captured = capsys.readouterr()
    firmware = next(x for x in captured.out.splitlines() if x.startswith("Firmware"))
    assert firmware.split()[1] == "-4,056" and firmware.endswith(": tinydsm generate refuses the image")
    assert captured.err.startswith("tinydsm budget: error: memory.sdk_reserved_bytes = 16384: leaves the "
                                   "firmware too little RAM") and captured.err.count("\n") == 1
    assert main(["budget", "--config", str(config), "--sdk-reserved", "10000"]) == 2
    assert capsys.readouterr().err.startswith("tinydsm budget: error: --sdk-reserved = 10000: leaves the firmware")
    linked = tmp_path / "link.toml"
    linked.write_text(config.read_text() + '\n[firmware]\nlog = "link"\n')  # scale's [persist] holds two snapshots
    assert main(["budget", "--config", str(linked), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["firmware"]["spare_bytes"] == 262_144 - 6_144 - 253_912
    # the figures docs/memory.md quotes are these
    from pathlib import Path

    from tinydsm.codegen.pico import FIRMWARE_RAM_BYTES

    doc = " ".join((Path(__file__).resolve().parents[2] / "docs" / "memory.md").read_text().split())
    assert (f"at most {FIRMWARE_RAM_BYTES['usb']:,} B with `[firmware] log = \"usb\"`, "
            f"{FIRMWARE_RAM_BYTES['link']:,} B with the link's or none") in doc
    assert f"(The first is {-data['firmware']['spare_bytes']:,} B short of the USB-logged firmware's RAM" in doc
    within = data["budget_bytes"] - (data["firmware"]["main_sram_bytes"] - FIRMWARE_RAM_BYTES["usb"])
    assert f"so with the USB log an image within {within:,} B of the default budget is short here" in doc


def test_cli_the_capacity_beside_the_firmware_is_what_generate_builds(tmp_path, capsys):
    """docs/memory.md: under the Capacity line, the count that fits beside the USB-logged
    firmware: the robot with 2,424 ML skills is budgeted and generated, the one with 2,425 is
    refused by both; with the link's log, or under paper's heap, the budget binds: no such line."""
    from pathlib import Path

    from tinydsm.codegen.pico import render_project

    assert main(["budget"]) == 0
    lines = capsys.readouterr().out.splitlines()
    at = next(i for i, x in enumerate(lines) if x.startswith("Capacity"))
    assert lines[at + 1] == (f"{'':<13} 2,423 more ML skills beside the generated firmware (its own 12,288 B "
                             "of the main SRAM with [firmware] log = 'usb')")
    for n, status in ((2424, 0), (2425, 2)):
        config = tmp_path / f"s{n}.toml"
        assert main(["scale", "--skills", str(n), "-o", str(config)]) == 0
        assert main(["budget", "--config", str(config)]) == status
        capsys.readouterr()
        if status == 0:
            render_project(load_robot(config))
        else:
            with pytest.raises(BudgetError):
                render_project(load_robot(config))
    linked = tmp_path / "link.toml"
    builtin = Path(__file__).resolve().parents[2] / "tinydsm" / "configs" / "millirobot.toml"
    linked.write_text(builtin.read_text() + '\n[firmware]\nlog = "link"\n')
    for argv in (["--config", str(linked)], ["--policy", "paper"]):
        assert main(["budget", "--json", *argv]) == 0
        assert json.loads(capsys.readouterr().out)["firmware"]["capacity"] is None
    doc = " ".join((Path(__file__).resolve().parents[2] / "docs" / "memory.md").read_text().split())
    assert "2,423 more ML skills with the USB log, so the robot with 2,424 ML skills is the largest" in doc


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full to write to")
@pytest.mark.parametrize("argv", [["--json", "--detail"], []], ids=["json", "table"])
@pytest.mark.parametrize("unbuffered", ["1", ""], ids=["unbuffered", "buffered"])
def test_a_report_that_finds_no_room_is_one_line_and_exit_2(argv, unbuffered):
    """`tinydsm budget --json > report.json` on a full disk: one line, no traceback, whether the write
    fails in the command (unbuffered) or at its last flush (a block-buffered stdout)."""
    import subprocess
    import sys

    env = dict(os.environ, PYTHONUNBUFFERED=unbuffered)
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "tinydsm", "budget", *argv], stdout=full,
                              stderr=subprocess.PIPE, text=True, env=env, timeout=120)
    assert (done.returncode, done.stderr) == (2, "tinydsm budget: error: cannot write its output "
                                                 "(No space left on device)\n")


def test_cli_target_of_an_image_the_firmware_cannot_hold_is_refused_before_building(monkeypatch, capsys, s2464):
    from tinydsm.toolchain import target_build as tb

    monkeypatch.setattr(tb, "build", lambda *a, **k: pytest.fail("built an image the firmware cannot hold"))
    capsys.readouterr()
    assert main(["budget", "--config", str(s2464), "--target"]) == 2
    captured = capsys.readouterr()
    assert "Cortex-M0+" not in captured.out and "leaves the firmware too little RAM" in captured.err


def test_cli_an_experiment_given_as_the_config_is_told_which_commands_take_one(capsys):
    """budget has no --experiment: the refusal says which commands take the file it holds."""
    assert main(["budget", "--config", "examples/payload-experiment.toml"]) == 2
    assert capsys.readouterr().err.endswith(": give it as --experiment (of run or verify, the commands that "
                                            "take one)\n")
    for name, takes in (("run", True), ("verify", True), ("budget", False)):
        with pytest.raises(SystemExit):
            main([name, "--help"])
        assert ("--experiment" in capsys.readouterr().out) == takes, name


def test_cli_the_flash_store_line_and_a_store_too_small_refused_as_generate_refuses_it(tmp_path, capsys):
    """The Flash store line gives the slots [persist] holds for the image's snapshot (the
    built-in robot's 16 of 1,024 B, docs/persistence.md); a store that cannot hold two
    snapshots is refused with generate's line, before the firmware is ever generated."""
    from tinydsm.model import persist

    assert main(["budget"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("Flash store"))
    assert line.split()[2:9] == ["16", "slots", "of", "1,024", "B", "for", "the"] and "sectors = 4" in line
    cfg = tmp_path / "s50.toml"
    assert main(["scale", "--skills", "50", "-o", str(cfg)]) == 0
    cfg.write_text(cfg.read_text() + "\n[persist]\nsectors = 2\n")  # a snapshot over a sector: one group
    capsys.readouterr()
    assert main(["budget", "--config", str(cfg), "--json"]) == 2
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["fits"] and data["store"] is None
    snapshot = persist.SNAPSHOT_HEADER.size + data["total_bytes"]
    assert captured.err == ("tinydsm budget: error: persist.sectors = 2: 2 sectors hold 1 erase group of 2 "
                            f"sectors; a {snapshot}-byte snapshot needs two: set [persist] sectors = 4 or more\n")
    assert main(["generate", "--config", str(cfg), "-o", str(tmp_path / "fw")]) == 2
    assert captured.err.split("error: ")[1] in capsys.readouterr().err and not (tmp_path / "fw").exists()
