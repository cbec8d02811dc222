"""docs/results.md (or another doc, ``doc=``) as the docs-against-JSON tests read it: a section's
text and its tables."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "results.md"


def section(heading: str, until: str = "\n### ", doc: Path = DOC) -> str:
    """The text under ``heading`` up to the next ``until`` (a heading of its level or above)."""
    return doc.read_text().split(heading + "\n", 1)[1].split(until, 1)[0]


def section_text(heading: str, until: str = "\n### ", doc: Path = DOC) -> str:
    """The section's text, its line breaks and indents as single spaces."""
    return " ".join(section(heading, until, doc).split())


def tables(heading: str, until: str = "\n### ", doc: Path = DOC) -> list[list[list[str]]]:
    """Every table of the section, in order: its rows below the header and rule, cells stripped."""
    out, cur = [], []
    for ln in section(heading, until, doc).splitlines() + [""]:
        if ln.startswith("|"):
            cur.append([c.strip() for c in ln.strip().strip("|").split("|")])
        elif cur:
            out.append(cur[2:])
            cur = []
    return out


def percent(v: float) -> str:
    """A relative residual as the text prints it: signed whole percent, the minus sign a true one (−29 %)."""
    return f"{v:+.0%}".replace("%", " %").replace("-", "−")


def adapt_skills(runs: list[dict]):
    """Per skill of `tinydsm adapt`'s results.json ``runs`` (commands/adapt.py): its name, the
    drops measured, how many runs it fell below f_thr in, the relearn minutes of those that came
    back, and its per-run records."""
    for name in runs[0]["skills"]:
        a = [r["skills"][name] for r in runs]
        yield (name, [x["drop"] for x in a if x["drop"] is not None], sum(x["fell_below_threshold"] for x in a),
               [x["relearn_min"] for x in a if x["relearn_min"] is not None], a)
