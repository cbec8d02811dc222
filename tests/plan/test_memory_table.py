"""docs/results.md, "Memory (Sec. V-D, Table memory-usage)": the table and its capacity line are
the budget reports of the built-in robot under both policies, beside the paper's figures."""

from __future__ import annotations

import json
from pathlib import Path

from tinydsm.cli import main
from tinydsm.experiments.paper import figures
from tests.results_doc import section_text, tables


def report(capsys, *args: str) -> dict:
    assert main(["budget", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_memory_table_is_the_budget_reports(capsys):
    paper, compact, quoted = report(capsys, "--policy", "paper"), report(capsys), figures()["memory"]
    (rows,) = tables("## Memory (Sec. V-D, Table memory-usage)", "\n## ")
    by_name = lambda r: {m["name"]: m for m in r["modules"]}  # noqa: E731
    p, c = by_name(paper), by_name(compact)
    want = []
    for name in ("Agent", "Skills", "Learners", "SAS", "Scheduler", "MM"):
        used = f"{p[name]['used_bytes']:,}"
        if p[name]["requested_bytes"] * 2 < p[name]["used_bytes"]:  # the buddy's rounding named where it dominates
            used += f" ({p[name]['requested_bytes']} requested)"
        want.append([name, f"{quoted[name]:,}", used, f"{c[name]['used_bytes']:,}"])
    want.append(["(unallocated heap)", "—", f"{paper['unallocated_bytes']:,}", "—"])
    want.append(["total", f"{quoted['total']:,}", f"{paper['total_bytes']:,}", f"{compact['total_bytes']:,}"])
    assert rows == want
    text = section_text("## Memory (Sec. V-D, Table memory-usage)", "\n## ")
    total, ratio = compact["total_bytes"], compact["total_bytes"] / quoted["total"]
    assert (f"The compact total of {total:,} B is {ratio:.1%} of the paper's {quoted['total']:,} B, under the ⅛ "
            f"({quoted['total'] // 8:,} B) aimed for").replace("%", " %") in text and ratio < 1 / 8
    assert (f"The capacity is {compact['capacity']['count']:,} more ML skills with their learners in the "
            f"{compact['budget_bytes'] // 1024} KiB budget under `compact`, and {paper['capacity']['count']:,} under "
            f"`paper`. The paper reports {quoted['ml_instances_that_fit']}.") in text
