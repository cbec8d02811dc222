"""The difference of two saved budget reports (``tinydsm budget --json`` files).

Between two configs, or one config under two policies: per module the requested and
used deltas, then the total, budget, headroom, persistent/releasable and capacity
deltas; every delta is B - A. Only reports of this ``SCHEMA_VERSION`` are compared:
a field whose meaning may have changed is never subtracted.
"""

from __future__ import annotations

from typing import Any, Mapping

from .report import REPORT_KIND, SCHEMA_VERSION

__all__ = ["NotAReport", "DIFF_KIND", "MAX_REPORT_BYTES", "check_report", "diff_reports", "format_diff"]

#: The largest report file read. A ``--detail`` report holds about 1.2 KiB per skill; a robot
#: config of at most config.MAX_CONFIG_BYTES has fewer than 25,000 skills (a [[skills]] entry
#: takes at least some 45 bytes), whose report is under 32 MiB.
MAX_REPORT_BYTES = 64 << 20

#: The ``kind`` of a JSON budget diff.
DIFF_KIND = "tinydsm.budget-diff"

#: Top-level integer fields that are compared, in table order.
_TOTALS = ("total_bytes", "budget_bytes", "headroom_bytes", "persistent_bytes", "releasable_bytes")


class NotAReport(ValueError):
    """The data is not a budget report this version can compare; the message says why."""


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def check_report(data: Any) -> None:
    """Refuse anything but a budget report of SCHEMA_VERSION. O(modules).

    Raises NotAReport with a one-line reason.
    """
    if not isinstance(data, dict):
        raise NotAReport(f"not a budget report (a JSON {type(data).__name__}, not an object)")
    kind = data.get("kind")
    if kind == DIFF_KIND:
        raise NotAReport("a budget diff, not a budget report")
    if kind != REPORT_KIND:
        raise NotAReport(f'not a budget report (no "kind": "{REPORT_KIND}")')
    version = data.get("schema_version")
    if not _is_int(version) or version != SCHEMA_VERSION:
        raise NotAReport(f"schema_version {version!r}; this tinydsm reads {SCHEMA_VERSION}")
    for key in _TOTALS:
        if not _is_int(data.get(key)):
            raise NotAReport(f"field {key!r} is missing or not an integer")
    if not isinstance(data.get("policy"), str):
        raise NotAReport("field 'policy' is missing or not a string")
    modules = data.get("modules")
    if not isinstance(modules, list) or not all(
            isinstance(m, dict) and isinstance(m.get("name"), str)
            and _is_int(m.get("requested_bytes")) and _is_int(m.get("used_bytes"))
            for m in modules):
        raise NotAReport("field 'modules' is not a list of {name, requested_bytes, used_bytes}")
    cap = data.get("capacity")
    if cap is not None and not (isinstance(cap, dict) and isinstance(cap.get("skill"), str)
                                and _is_int(cap.get("count"))):
        raise NotAReport("field 'capacity' is neither null nor {skill, count, ...}")


def _triple(a: int, b: int) -> dict[str, int]:
    return {"a": a, "b": b, "delta": b - a}


def diff_reports(a: Mapping[str, Any], b: Mapping[str, Any], *, a_name: str = "A",
                 b_name: str = "B") -> dict[str, Any]:
    """B - A of two checked reports (``check_report``), as JSON-ready data. O(modules).

    Modules are A's in order, then any only B has; a module one report lacks counts 0.
    The capacity delta is null unless both count the same skill kind.
    """
    rows_a = {m["name"]: m for m in a["modules"]}
    rows_b = {m["name"]: m for m in b["modules"]}
    names = list(rows_a) + [n for n in rows_b if n not in rows_a]
    zero = {"requested_bytes": 0, "used_bytes": 0}
    modules = []
    for n in names:
        ma, mb = rows_a.get(n, zero), rows_b.get(n, zero)
        modules.append({"name": n,
                        "requested": _triple(ma["requested_bytes"], mb["requested_bytes"]),
                        "used": _triple(ma["used_bytes"], mb["used_bytes"])})
    ca, cb = a.get("capacity"), b.get("capacity")
    same = ca is not None and cb is not None and ca["skill"] == cb["skill"]
    capacity = {"skill_a": None if ca is None else ca["skill"],
                "skill_b": None if cb is None else cb["skill"],
                "a": None if ca is None else ca["count"], "b": None if cb is None else cb["count"],
                "delta": cb["count"] - ca["count"] if same else None}  # type: ignore[index]
    out: dict[str, Any] = {
        "kind": DIFF_KIND,
        "schema_version": SCHEMA_VERSION,
        "a": {"file": a_name, "robot": a.get("robot"), "policy": a["policy"]},
        "b": {"file": b_name, "robot": b.get("robot"), "policy": b["policy"]},
        "modules": modules,
        "requested_bytes": _triple(sum(m["requested"]["a"] for m in modules),
                                   sum(m["requested"]["b"] for m in modules)),
    }
    out.update({key: _triple(a[key], b[key]) for key in _TOTALS})
    out["capacity"] = capacity
    return out


def _side(d: Mapping[str, Any]) -> str:
    robot = f"robot {d['robot']}, " if d.get("robot") else ""
    return f"{d['file']} ({robot}policy {d['policy']})"


def format_diff(d: Mapping[str, Any]) -> str:
    """The diff as an aligned text table: A, B and B - A per module, then the totals."""
    head = ("Module", "Req A", "Req B", "Req B-A", "Used A", "Used B", "Used B-A")

    def line(cells: tuple[str, ...]) -> str:
        return (f"{cells[0]:<13}" + "".join(f" {c:>10}" for c in cells[1:])).rstrip()

    def nums(t: Mapping[str, int]) -> tuple[str, str, str]:
        return f"{t['a']:,}", f"{t['b']:,}", f"{t['delta']:+,}"

    rule = line(("-" * 13,) + ("-" * 10,) * 6)
    out = [f"RAM budget diff: A = {_side(d['a'])}, B = {_side(d['b'])}", line(head), rule]
    for m in d["modules"]:
        out.append(line((m["name"], *nums(m["requested"]), *nums(m["used"]))))
    out.append(rule)
    out.append(line(("Total", *nums(d["requested_bytes"]), *nums(d["total_bytes"]))))
    for key, label in (("budget_bytes", "Budget"), ("headroom_bytes", "Headroom"),
                       ("persistent_bytes", "Persistent"), ("releasable_bytes", "Releasable")):
        out.append(line((label, "", "", "", *nums(d[key]))))
    c = d["capacity"]
    if c["a"] is None and c["b"] is None:
        words = "not counted in either report"
    elif c["delta"] is None:
        def one(skill: str | None, n: int | None) -> str:
            return "not counted" if skill is None else f"{n:,} more {skill}"
        words = (f"A {one(c['skill_a'], c['a'])}, B {one(c['skill_b'], c['b'])} "
                 f"(different kinds: no delta)")
    else:
        words = f"{c['a']:,} -> {c['b']:,} more {c['skill_a']} skills ({c['delta']:+,})"
    out.append(f"{'Capacity':<13} {words}")
    return "\n".join(out) + "\n"
