"""Figures of a development run, drawn like the paper's (matplotlib, Agg backend).

matplotlib is imported on the first drawing call, not with this module (``plt`` is a
stand-in for ``matplotlib.pyplot`` until then): a command that draws nothing never pays
for it, and the backend is chosen once, here.

What a reader needs to trust them: each skill has one colour, used for its lines and its
discovery marker; a skill's lines break (NaN) while it is out of the pool instead of
bridging the gap, and a step in the pool between two gaps, which a line cannot show, is a dot;
every mark has a legend entry, kept in its own column beside the data.
"""

from __future__ import annotations

import functools
import math
import re
import textwrap
from collections import Counter
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Sequence

if TYPE_CHECKING:
    import numpy as np

__all__ = ["plot_development", "development_figure", "development_series", "experience_range", "save_figure",
           "SKILL_COLOURS", "lone_points", "dot_lone_points", "lone_point_handle", "LONE_POINT_LABEL",
           "skill_colour", "skill_group", "annotate_apart", "legend_column", "pyplot", "plt"]

SKILL_COLOURS = {"AML": "tab:green", "AMA": "tab:red", "ML": "tab:olive", "MA": "tab:purple", "MS": "tab:blue"}
#: Colours for skills SKILL_COLOURS does not name, avoiding those it does.
_SPARE = ("tab:orange", "tab:brown", "tab:pink", "tab:gray", "tab:cyan", "gold", "navy", "teal", "maroon",
          "lime", "indigo", "salmon")


@functools.cache
def pyplot() -> ModuleType:
    """matplotlib.pyplot on the Agg backend, imported once."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot

    return matplotlib.pyplot


class _LazyPyplot:
    """``plt``: matplotlib.pyplot, imported when one of its names is first used."""

    def __getattr__(self, name: str) -> Any:
        return getattr(pyplot(), name)


plt: Any = _LazyPyplot()


def save_figure(fig: "plt.Figure", path: Path, *, tight: bool = True) -> None:
    """Lay out (``tight``: by tight_layout, one extra drawing pass), write as PNG and free a
    figure (every command's plots look alike)."""
    if tight:
        fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def skill_colour(name: str, i: int) -> str:
    """The colour of skill ``name`` (index ``i`` in the config): the paper's for its five skills."""
    if name in SKILL_COLOURS:
        return SKILL_COLOURS[name]
    return _SPARE[i % len(_SPARE)]


def development_series(rows: Sequence[dict], names: Sequence[str]) -> dict[str, dict[str, list[float]]]:
    """Per skill, over every row: time (min), motivation m and fitness f, NaN where the skill
    was not in the pool (before its discovery and while a prerequisite had regressed), and
    ``discovered``: the (time, f) of its first step in the pool, or None. One pass over the
    rows' pools: O(rows * pool + skills)."""
    t = [r["t_ms"] / 60_000 for r in rows]
    out = {name: {"t": t, "m": [math.nan] * len(rows), "f": [math.nan] * len(rows), "discovered": None}
           for name in names}
    for k, r in enumerate(rows):
        for name, v in r["skills"].items():
            s = out.get(name)
            if s is None:
                continue
            s["m"][k], s["f"][k] = v["m"], v["f"]
            if s["discovered"] is None:
                s["discovered"] = (t[k], v["f"])
    return out


#: The legend's entry for dot_lone_points' dots, and how they are drawn.
LONE_POINT_LABEL = "dot: one step in the pool between gaps"
_DOT = {"ls": "none", "marker": "o", "ms": 3.5}


def lone_points(values: Sequence[float]) -> list[int]:
    """The indices of the values (not NaN) whose neighbours are both NaN or past the ends: a
    line through them draws nothing, so the figure marks them as dots."""
    def gap(k: int) -> bool:
        return k < 0 or k >= len(values) or math.isnan(values[k])
    return [k for k, v in enumerate(values) if not math.isnan(v) and gap(k - 1) and gap(k + 1)]


def dot_lone_points(ax: "plt.Axes", t: Sequence[float], values: Sequence[float], colour: str, name: str) -> bool:
    """Draw lone_points(values) of skill (or group) ``name`` as dots in ``colour``, labelled
    "``name``: one step in the pool"; whether there were any."""
    ks = lone_points(values)
    if ks:
        ax.plot([t[k] for k in ks], [values[k] for k in ks], color=colour, label=f"{name}: one step in the pool",
                **_DOT)
    return bool(ks)


def lone_point_handle() -> Any:
    """The legend's entry for dot_lone_points' dots, in grey (each skill's are in its colour)."""
    from matplotlib.lines import Line2D

    return Line2D([], [], color="0.4", label=LONE_POINT_LABEL, **_DOT)


def legend_column(fig: "plt.Figure", ax_legend: "plt.Axes", handles: list, title: str | None = None) -> None:
    """Put the legend in its own (blank) axes, so it never covers the data."""
    ax_legend.axis("off")
    ax_legend.legend(handles=handles, loc="upper left", fontsize=8, frameon=False, title=title,
                     borderaxespad=0.0)


#: Up to this many discovered skills, each has its own lines; past it (a scaled robot) the
#: figure shows the TOP_SKILLS most selected ones and the rest as groups.
MAX_SKILL_LINES = 10
TOP_SKILLS = 6
#: A copy made by tinydsm.plan.scale is named template_i (scale.copy_name): its group is the template.
_COPY = re.compile(r"_\d+$")


def skill_group(name: str) -> str:
    """The group a skill is shown in when there are too many to draw one by one."""
    return _COPY.sub("", name)


def _first_seen(rows: Sequence[dict]) -> dict[str, int]:
    """Each skill that was ever in the pool: the index of its first row."""
    first: dict[str, int] = {}
    for k, r in enumerate(rows):
        for name in r["skills"]:
            first.setdefault(name, k)
    return first


def _groups(rows: Sequence[dict], names: Sequence[str], first: dict[str, int]) -> tuple[list[str], dict[str, list[str]]]:
    """The most selected discovered skills (config order breaks ties), and the other
    discovered skills by group (in config order of their first member)."""
    found = [n for n in names if n in first]
    selected = Counter(r.get("selected") for r in rows)
    order = {n: i for i, n in enumerate(names)}
    top = sorted(found, key=lambda n: (-selected[n], order[n]))[:TOP_SKILLS]
    top.sort(key=order.__getitem__)
    chosen = set(top)
    groups: dict[str, list[str]] = {}
    for n in found:
        if n not in chosen:
            groups.setdefault(skill_group(n), []).append(n)
    return top, groups


def _bands(rows: Sequence[dict], groups: dict[str, list[str]]) -> dict[tuple[str, str], "np.ndarray"]:
    """Per group, key (m, f) and row, the quartiles (25, 50, 75 %) over its members in the
    pool; NaN where none is. One pass over the rows; each is a 3 x rows array."""
    import numpy as np

    group_of = {n: g for g, members in groups.items() for n in members}
    out = {(g, key): np.full((3, len(rows)), np.nan) for g in groups for key in ("m", "f")}
    for k, r in enumerate(rows):
        values: dict[str, tuple[list[float], list[float]]] = {g: ([], []) for g in groups}
        for name, v in r["skills"].items():
            g = group_of.get(name)
            if g is not None:
                ms, fs = values[g]
                ms.append(v["m"])
                fs.append(v["f"])
        for g, (ms, fs) in values.items():
            if ms:
                out[g, "m"][:, k] = np.percentile(ms, (25, 50, 75))
                out[g, "f"][:, k] = np.percentile(fs, (25, 50, 75))
    return out


#: Characters of a legend line in the development figure's column (its 2.4 inches at 8 pt, less the
#: handle), where a longer label wraps.
LEGEND_CHARS = 34

#: Past this many rows (a run of hours) the E_t step line has more steps than the axes have
#: pixels, and its toggling paints a solid block over the skills' lines: E_t is then drawn as its
#: range (lowest to highest) in each of E_BINS time bins, a band the lines show through.
DENSE_ROWS = 2000
E_BINS = 400


def experience_range(t: Sequence[float], experience: Sequence[int], bins: int = E_BINS
                     ) -> tuple["np.ndarray", "np.ndarray", "np.ndarray"]:
    """The bin edges from the first row's time to the last one's, and per bin the lowest and the
    highest E_t held in it: the values of the rows that start in it and the one held into it
    (E_t is a step function). O(rows + bins)."""
    import numpy as np

    tt, e = np.asarray(t, dtype=float), np.asarray(experience, dtype=float)
    edges = np.linspace(tt[0], tt[-1], bins + 1)
    k = np.clip(np.searchsorted(edges, tt, side="right") - 1, 0, bins - 1)
    lo, hi = np.full(bins, np.nan), np.full(bins, np.nan)
    np.fmin.at(lo, k, e)
    np.fmax.at(hi, k, e)
    ends = np.searchsorted(k, np.arange(bins), side="right") - 1  # each bin's last row (-1: none yet)
    held = np.concatenate(([e[0]], e[np.maximum(ends[:-1], 0)]))  # the value held into each bin
    return edges, np.fmin(lo, held), np.fmax(hi, held)


def development_figure(rows: Sequence[dict], names: Sequence[str], title: str,
                       f_threshold: float, developable: int | None = None) -> "plt.Figure":
    """Fig. x_A_01: motivation (top) and fitness (bottom) per skill, experience E_t on a second
    axis, f_thr, the discoveries and any payload event; the legend in a column on the right.
    ``developable``: how many of the skills the body can develop (E's label says so when
    that is fewer than all).

    With more than MAX_SKILL_LINES discovered skills, the TOP_SKILLS most selected are drawn
    one by one and every other group of copies as its median with a band between its quartiles. The layout
    is fixed (no tight_layout pass): the figure's size and its labels do not change.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    pyplot()
    first = _first_seen(rows)
    t = [r["t_ms"] / 60_000 for r in rows]
    fig = plt.figure(figsize=(12.5, 7))
    # the margins tight_layout gives this size and these labels, fixed: no extra drawing pass
    grid = fig.add_gridspec(2, 1, left=0.073, right=0.756, bottom=0.083, top=0.948, hspace=0.145)
    ax_m = fig.add_subplot(grid[0, 0])
    ax_f = fig.add_subplot(grid[1, 0], sharex=ax_m)
    ax_legend = fig.add_axes((0.80, 0.083, 0.195, 0.865))
    handles = []
    found = sum(n in first for n in names)
    if found <= MAX_SKILL_LINES:
        shown, groups = [n for n in names if n in first], {}
        colours = {n: skill_colour(n, i) for i, n in enumerate(names)}
    else:
        shown, groups = _groups(rows, names, first)
        spare = iter(c for c in _SPARE if c not in {SKILL_COLOURS.get(n) for n in shown})
        colours = {n: SKILL_COLOURS.get(n) or next(spare) for n in shown}
        colours.update({g: next(spare) for g in groups})
    series = development_series(rows, shown)
    # skills discovered together at one fitness (the atomic ones at the start) share a point:
    # each marker is drawn larger than the ones drawn after it on that point, so every colour shows
    later = Counter(series[name]["discovered"] for name in shown)
    lone = False
    for name in shown:
        s = series[name]
        c = colours[name]
        (line,) = ax_m.plot(s["t"], s["m"], color=c, lw=1.2, label=name)
        ax_f.plot(s["t"], s["f"], color=c, lw=1.2, label=name)
        for ax, key in ((ax_m, "m"), (ax_f, "f")):
            lone |= dot_lone_points(ax, s["t"], s[key], c, name)
        later[s["discovered"]] -= 1
        ax_f.plot(*s["discovered"], marker="D", color=c, ms=7 + 4 * later[s["discovered"]], mec="k", zorder=5,
                  ls="none", label=f"{name} discovered")
        handles.append(line)
    bands = _bands(rows, groups) if groups else {}
    for group, members in groups.items():
        c = colours[group]
        for ax, key in ((ax_m, "m"), (ax_f, "f")):
            lo, mid, hi = bands[group, key]
            ax.fill_between(t, lo, hi, color=c, alpha=0.3, lw=0)
            ax.plot(t, mid, color=c, lw=1.2, label=group)
            lone |= dot_lone_points(ax, t, mid, c, group)
        k = min(first[n] for n in members)
        ax_f.plot(t[k], mid[k], marker="D", color=c, ms=7, mec="k", zorder=5, ls="none",
                  label=f"{group} discovered")
        handles.append(Patch(facecolor=c, alpha=0.6, label=f"{group} ×{len(members):,}: median, quartiles"))
    payload = False
    for tt, r in zip(t, rows):
        if any(e.startswith("payload") for e in r["events"]):
            payload = True
            for ax in (ax_m, ax_f):
                ax.axvline(tt, color="tab:orange", ls="--", lw=1)
            ax_f.plot(tt, 0.02, marker="D", color="tab:orange", ms=8, mec="k", zorder=5)
    # a body that lacks what some skills need: E_t can reach only the developable ones
    some = "" if developable is None or developable >= len(names) else \
        f"; {developable} of {len(names)} skills developable"
    dense = len(rows) > DENSE_ROWS
    if dense:
        edges, e_lo, e_hi = experience_range(t, [r["E"] for r in rows])
    for ax in (ax_m, ax_f):
        ax2 = ax.twinx()
        if dense:
            ax2.fill_between(edges, [*e_lo, e_lo[-1]], [*e_hi, e_hi[-1]], step="post", color="k", alpha=0.18,
                             lw=0)
        else:
            ax2.step(t, [r["E"] for r in rows], where="post", color="k", ls=":", lw=1.2)
        ax2.set_ylabel("experience E_t (skills at f_thr)")
        # out of every skill; for a scaled robot out of the most reached, or E_t would be a flat line
        top_e = max(len(names), 1) if not groups else max(r["E"] for r in rows) + 1
        ax2.set_ylim(0, top_e + 0.5)
    ax_f.axhline(f_threshold, color="grey", ls="--", lw=0.8)
    handles += [
        Patch(facecolor="k", alpha=0.18, label=f"experience E_t, its range per time bin (right axis{some})")
        if dense else
        Line2D([], [], color="k", ls=":", lw=1.2, label=f"experience E_t (right axis{some})"),
        Line2D([], [], color="grey", ls="--", lw=0.8, label=f"f_thr = {f_threshold:.3g}"),
        Line2D([], [], color="w", marker="D", mfc="0.6", mec="k", ms=7,
               label="discovery (in the skill's colour)"),
        Line2D([], [], color="w", label="gap: skill out of the pool"),
    ]
    if lone:
        handles.append(lone_point_handle())
    if payload:
        handles.append(Line2D([], [], color="tab:orange", ls="--", marker="D", mec="k", label="payload added"))
    title_ = None if not groups else f"{len(shown)} most selected of {found:,} skills"
    for h in handles:  # the layout is fixed: a label longer than the column would run off the figure
        h.set_label(textwrap.fill(h.get_label(), LEGEND_CHARS, subsequent_indent="  "))
    legend_column(fig, ax_legend, handles, title_)
    ax_m.set_ylabel("motivation m")
    ax_f.set_ylabel("fitness f")
    ax_f.set_ylim(-0.02, 1.02)
    ax_f.set_xlabel("simulated time [min]")
    ax_m.set_title(title)
    ax_m.grid(alpha=0.3)
    ax_f.grid(alpha=0.3)
    ax_m.tick_params(labelbottom=False)
    return fig


def plot_development(rows: Sequence[dict], names: Sequence[str], path: Path, title: str,
                     f_threshold: float, developable: int | None = None) -> None:
    """Draw development_figure and write it to ``path``."""
    save_figure(development_figure(rows, names, title, f_threshold, developable), path, tight=False)


def annotate_apart(ax: "plt.Axes", labels: Sequence[str], xs: Sequence[float], ys: Sequence[float],
                   fontsize: float = 8) -> list:
    """Label each point, moving a label around its point until it overlaps no other label.

    Tries eight offsets at growing distances, in display coordinates (the figure is drawn
    once per label to measure it); keeps the last try if none is free. Returns the texts.
    O(n^2) labels, for the few points of a Pareto view.
    """
    from matplotlib.transforms import Bbox

    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    r = fontsize * 0.8  # a marker's half-size, px: a label covers no other point either
    points = [Bbox.from_extents(px - r, py - r, px + r, py + r)
              for px, py in ax.transData.transform(list(zip(xs, ys)))]
    placed: list = []
    texts = []
    directions = ((1, 1), (1, -1), (-1, 1), (-1, -1), (1, 0), (-1, 0), (0, 1), (0, -1))
    for k, (label, x, y) in enumerate(zip(labels, xs, ys)):
        others = placed + points[:k] + points[k + 1:]
        text = None
        for dist in (6, 12, 20, 30):
            for dx, dy in directions:
                if text is not None:
                    text.remove()
                text = ax.annotate(label, (x, y), textcoords="offset points", xytext=(dx * dist, dy * dist),
                                   fontsize=fontsize, ha="left" if dx > 0 else "right" if dx < 0 else "center",
                                   va="bottom" if dy > 0 else "top" if dy < 0 else "center",
                                   arrowprops=dict(arrowstyle="-", lw=0.5, color="0.5") if dist > 6 else None)
                box = text.get_window_extent(renderer).expanded(1.05, 1.1)
                if not any(box.overlaps(b) for b in others):
                    break
            else:
                continue
            break
        placed.append(text.get_window_extent(renderer))
        texts.append(text)
    return texts
