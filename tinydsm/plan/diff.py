"""The difference of two saved budget reports (``tinydsm budget --json`` files).

Between two configs, or one config under two policies: per module the requested and
used deltas, then the total, budget, headroom, persistent/releasable and capacity
deltas; every delta is B - A. Only reports of this ``SCHEMA_VERSION`` are compared:
a field whose meaning may have changed is never subtracted.
"""

from __future__ import annotations

from typing import Any, Mapping

from tinydsm.model.errors import shown
from tinydsm.model.kg import MAX_SKILLS
from tinydsm.model.memory.requests import POLICIES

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


#: Every byte count of a report is a uint32 of the target (addresses and sizes are 32-bit).
_UINT32_MAX = (1 << 32) - 1


def _bad(field: str, value: object, problem: str) -> NotAReport:
    return NotAReport(f"field {field!r} = {shown(value)}: {problem}")


def _bytes(data: Mapping[str, Any], key: str, where: str = "", *, lo: int = 0) -> int:
    """``data[key]``, an integer byte count in [lo, 2^32 - 1]; else NotAReport naming it."""
    field = f"{where}{key}"
    v = data.get(key)
    if not _is_int(v):
        raise NotAReport(f"field {field!r} is missing or not an integer")
    if not lo <= v <= _UINT32_MAX:
        raise _bad(field, v, f"must be in [{lo}, {_UINT32_MAX}] (bytes are uint32)")
    return v


def _modules(data: Mapping[str, Any]) -> int:
    """Check ``modules``; return the sum of its used bytes. O(modules)."""
    modules = data.get("modules")
    if not isinstance(modules, list) or not all(
            isinstance(m, dict) and isinstance(m.get("name"), str)
            and _is_int(m.get("requested_bytes")) and _is_int(m.get("used_bytes")) for m in modules):
        raise NotAReport("field 'modules' is not a list of {name, requested_bytes, used_bytes}")
    seen: set[str] = set()
    used = 0
    for i, m in enumerate(modules):
        where = f"modules[{i}]."
        if not m["name"]:
            raise _bad(where + "name", m["name"], "must not be empty")
        if m["name"] in seen:
            raise _bad(where + "name", m["name"], "is listed twice; a report lists each module once")
        seen.add(m["name"])
        req, use = _bytes(m, "requested_bytes", where), _bytes(m, "used_bytes", where)
        if req > use:
            raise _bad(where + "requested_bytes", req, f"exceeds used_bytes ({use}): what is used "
                                                       "includes what is requested")
        if "count" in m and not (_is_int(m["count"]) and m["count"] >= 0):
            raise _bad(where + "count", m["count"], "must be a whole number, at least 0")
        used += use
    return used


def check_report(data: Any) -> None:
    """Refuse anything but a budget report of SCHEMA_VERSION that agrees with itself. O(modules).

    Every byte count is a uint32; module names are unique and no module requests more
    than it uses; and the totals add up as docs/memory.md defines them: total =
    allocated + unallocated, allocated = the modules' used bytes = persistent +
    releasable, headroom = budget - total. Raises NotAReport with a one-line reason
    naming the field and its value.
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
        raise NotAReport(f"schema_version {shown(version)}; this tinydsm reads {SCHEMA_VERSION}")
    for key in _TOTALS:
        if not _is_int(data.get(key)):
            raise NotAReport(f"field {key!r} is missing or not an integer")
    policy = data.get("policy")
    if not isinstance(policy, str):
        raise NotAReport("field 'policy' is missing or not a string")
    if policy not in POLICIES:
        raise _bad("policy", policy, f"must be one of {', '.join(POLICIES)}")
    robot = data.get("robot")
    if robot is not None and not isinstance(robot, str):
        raise _bad("robot", robot, "must be a string or null")
    used = _modules(data)
    total, budget = _bytes(data, "total_bytes"), _bytes(data, "budget_bytes", lo=1)
    unallocated = _bytes(data, "unallocated_bytes") if "unallocated_bytes" in data else total - used
    if total != used + unallocated:
        raise _bad("total_bytes", total, f"is not the modules' used bytes ({used}) plus unallocated_bytes "
                                         f"({unallocated})")
    if "allocated_bytes" in data and data["allocated_bytes"] != used:
        raise _bad("allocated_bytes", data["allocated_bytes"], f"is not the modules' used bytes ({used})")
    persistent, releasable = _bytes(data, "persistent_bytes"), _bytes(data, "releasable_bytes")
    if persistent + releasable != used:
        raise _bad("persistent_bytes", persistent, f"plus releasable_bytes ({releasable}) is not the "
                                                   f"modules' used bytes ({used})")
    headroom = data["headroom_bytes"]
    if headroom != budget - total:
        raise _bad("headroom_bytes", headroom, f"is not budget_bytes - total_bytes ({budget - total})")
    if "fits" in data and data["fits"] is not (total <= budget):
        raise _bad("fits", data["fits"], f"contradicts total_bytes {total} against budget_bytes {budget}")
    cap = data.get("capacity")
    if cap is not None and not (isinstance(cap, dict) and isinstance(cap.get("skill"), str)
                                and _is_int(cap.get("count"))):
        raise NotAReport("field 'capacity' is neither null nor {skill, count, ...}")
    if cap is not None and not 0 <= cap["count"] <= MAX_SKILLS:
        raise _bad("capacity.count", cap["count"], f"must be in [0, {MAX_SKILLS}] (skill indices are uint16)")


def _triple(a: int, b: int) -> dict[str, int]:
    return {"a": a, "b": b, "delta": b - a}


def _unallocated(data: Mapping[str, Any]) -> int:
    """A checked report's unallocated bytes (a report without the field: total - the modules')."""
    if "unallocated_bytes" in data:
        return data["unallocated_bytes"]
    return data["total_bytes"] - sum(m["used_bytes"] for m in data["modules"])


def diff_reports(a: Mapping[str, Any], b: Mapping[str, Any], *, a_name: str = "A",
                 b_name: str = "B") -> dict[str, Any]:
    """B - A of two checked reports (``check_report``), as JSON-ready data. O(modules).

    Modules are A's in order, then any only B has; a module one report lacks counts 0.
    With the unallocated bytes, the modules' used bytes add up to the total on each side.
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
        "unallocated_bytes": _triple(_unallocated(a), _unallocated(b)),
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
    unallocated = d["unallocated_bytes"]
    if unallocated["a"] or unallocated["b"]:  # as the report shows it: the used column adds up to the total
        out.append(line(("(unallocated)", "-", "-", "-", *nums(unallocated))))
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
