"""A recorded run's memory, replayed: the in-use bytes of ``tinydsm run``'s trace, event by event.

The agent allocates only when a skill is created (trace event ``discovered:<skill>``),
releases a learner record at the threshold (``released:<skill>``) and reacquires it on
regression (``reacquired:<skill>``), Sec. V-D; each trace row lists the step's events in
the order they happened and ``mem_in_use`` at the end of the step. Replaying the events
over the plan's placed records therefore gives the bytes in use after every allocation:

- checked against ``mem_in_use`` under the policy the run used, it tells a trace of
  this plan from one of another robot, learner or policy (they disagree by the first row);
- its maximum is the run's true peak, moments inside a step included (a creation
  before a release), which the end-of-step samples can miss;
- over another policy's records it gives what the same run would hold under that policy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from .report import PlacedRecord

__all__ = ["TraceMismatch", "PartialTrace", "Replay", "check_whole", "replay", "trace_skills"]


class TraceMismatch(ValueError):
    """The trace is not a run of this plan; the message says where, in one line."""


class PartialTrace(ValueError):
    """The trace does not hold the run from its start: it resumed from an image (``run --resume``),
    or the agent rebooted in it (``run --power-cuts``). What the agent held before is not in it,
    so its memory cannot be replayed; the message says which, in one line."""


def check_whole(rows: Sequence[Mapping[str, Any]]) -> None:
    """Raise PartialTrace unless the rows start at step 0 and their steps only grow. O(rows)."""
    if rows and rows[0]["step"] != 0:
        raise PartialTrace(f"starts at step {rows[0]['step']:,}: a resumed run (--resume), whose memory "
                           "before then is not in its trace; budget the trace of a run from its start")
    for a, b in zip(rows, rows[1:]):
        if b["step"] <= a["step"]:  # a boot starts again from the step of the image it restored
            raise PartialTrace(f"step {a['step']:,} is followed by step {b['step']:,}: the agent rebooted "
                               "(a run with --power-cuts), and what it held after the reboot is not in its "
                               "trace; budget a run without power cuts")


@dataclass(frozen=True)
class Replay:
    """In-use bytes of a run over one policy's records."""

    peak_bytes: int  #: the highest in-use bytes after any allocation
    final_bytes: int  #: in use after the last row
    recorded_peak_bytes: int  #: the highest ``mem_in_use`` of the rows
    recorded_final_bytes: int  #: the last row's ``mem_in_use``


def trace_skills(rows: Sequence[Mapping[str, Any]]) -> set[str]:
    """Every skill name a trace mentions (selected, pool, per-skill state, events). O(rows)."""
    names: set[str] = set()
    for row in rows:
        names.add(row["selected"])
        names.update(row["pool"])
        names.update(row["skills"])
        names.update(ev.split(":", 1)[1] for ev in row["events"]
                     if ev.split(":", 1)[0] in ("discovered", "released", "reacquired"))
    return names


def replay(records: Sequence[PlacedRecord], rows: Sequence[Mapping[str, Any]], *,
           balancing: bool, check: bool) -> Replay:
    """Replay the rows' memory events over ``records`` (one policy's placed plan).

    ``check`` compares every row's ``mem_in_use`` with the replay (use it with the
    records of the policy the run used). O(records + rows). Raises TraceMismatch
    naming the first step that disagrees with the plan, PartialTrace for rows that do not
    start at step 0 or skip back (check_whole).
    """
    check_whole(rows)
    created: dict[str, int] = {}
    learner: dict[str, int] = {}
    in_use = 0
    for r in records:
        if r.phase == "startup":
            in_use += r.allocated_bytes
        else:
            skill = r.phase.split(":", 1)[1]
            created[skill] = created.get(skill, 0) + r.allocated_bytes
            if r.releasable:
                learner[skill] = learner.get(skill, 0) + r.allocated_bytes
    alive: set[str] = set()
    released: set[str] = set()
    peak = in_use
    for row in rows:
        step = row["step"]
        for ev in row["events"]:
            what, _, skill = ev.partition(":")
            if what == "discovered":
                if skill not in created or skill in alive:
                    raise TraceMismatch(f"step {step}: discovered:{skill}, which the plan does "
                                        f"not create{' again' if skill in alive else ''}")
                alive.add(skill)
                in_use += created[skill]
            elif what in ("released", "reacquired"):
                if not balancing:
                    raise TraceMismatch(f"step {step}: {ev}, but resource balancing is off "
                                        f"in this config")
                held = skill in alive and skill not in released
                if skill not in learner or held != (what == "released"):
                    raise TraceMismatch(f"step {step}: {ev} does not follow the plan's "
                                        f"learner records")
                if what == "released":
                    released.add(skill)
                    in_use -= learner[skill]
                else:
                    released.discard(skill)
                    in_use += learner[skill]
            peak = max(peak, in_use)
        if check and row["mem_in_use"] != in_use:
            raise TraceMismatch(f"step {step} holds {row['mem_in_use']:,} B, the plan of this "
                                f"config {in_use:,} B")
    samples = [row["mem_in_use"] for row in rows]
    return Replay(peak, in_use, max(samples), samples[-1])
