"""Figures of a development run, drawn like the paper's (matplotlib, Agg backend).

What a reader needs to trust them: each skill has one colour, used for its lines and its
discovery marker; a skill's lines break (NaN) while it is out of the pool instead of
bridging the gap; every mark has a legend entry, kept in its own column beside the data.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

__all__ = ["plot_development", "development_figure", "development_series", "save_figure", "SKILL_COLOURS",
           "skill_colour", "annotate_apart", "legend_column"]

SKILL_COLOURS = {"AML": "tab:green", "AMA": "tab:red", "ML": "tab:olive", "MA": "tab:purple", "MS": "tab:blue"}
#: Colours for skills SKILL_COLOURS does not name, avoiding those it does.
_SPARE = ("tab:orange", "tab:brown", "tab:pink", "tab:gray", "tab:cyan", "gold", "navy", "teal", "maroon",
          "lime", "indigo", "salmon")


def save_figure(fig: "plt.Figure", path: Path) -> None:
    """Lay out, write as PNG and free a figure (every command's plots look alike)."""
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
    ``discovered``: the (time, f) of its first step in the pool, or None. O(rows * skills)."""
    t = [r["t_ms"] / 60_000 for r in rows]
    out = {}
    for name in names:
        m = [r["skills"][name]["m"] if name in r["skills"] else math.nan for r in rows]
        f = [r["skills"][name]["f"] if name in r["skills"] else math.nan for r in rows]
        first = next((i for i, r in enumerate(rows) if name in r["skills"]), None)
        out[name] = {"t": t, "m": m, "f": f,
                     "discovered": None if first is None else (t[first], f[first])}
    return out


def legend_column(fig: "plt.Figure", ax_legend: "plt.Axes", handles: list, title: str | None = None) -> None:
    """Put the legend in its own (blank) axes, so it never covers the data."""
    ax_legend.axis("off")
    ax_legend.legend(handles=handles, loc="upper left", fontsize=8, frameon=False, title=title,
                     borderaxespad=0.0)


def development_figure(rows: Sequence[dict], names: Sequence[str], title: str,
                       f_threshold: float, developable: int | None = None) -> "plt.Figure":
    """Fig. x_A_01: motivation (top) and fitness (bottom) per skill, experience E_t on a second
    axis, f_thr, the discoveries and any payload event; the legend in a column on the right.
    ``developable``: how many of the skills the body can develop (E's label says so when
    that is fewer than all)."""
    series = development_series(rows, names)
    t = [r["t_ms"] / 60_000 for r in rows]
    fig = plt.figure(figsize=(12.5, 7))
    grid = fig.add_gridspec(2, 2, width_ratios=(6.0, 1.15))
    ax_m = fig.add_subplot(grid[0, 0])
    ax_f = fig.add_subplot(grid[1, 0], sharex=ax_m)
    ax_legend = fig.add_subplot(grid[:, 1])
    handles = []
    for i, name in enumerate(names):
        s = series[name]
        if s["discovered"] is None:
            continue
        c = skill_colour(name, i)
        (line,) = ax_m.plot(s["t"], s["m"], color=c, lw=1.2, label=name)
        ax_f.plot(s["t"], s["f"], color=c, lw=1.2, label=name)
        ax_f.plot(*s["discovered"], marker="D", color=c, ms=7, mec="k", zorder=5, ls="none",
                  label=f"{name} discovered")
        handles.append(line)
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
    for ax in (ax_m, ax_f):
        ax2 = ax.twinx()
        ax2.step(t, [r["E"] for r in rows], where="post", color="k", ls=":", lw=1.2)
        ax2.set_ylabel("experience E_t (skills at f_thr)")
        ax2.set_ylim(0, max(len(names), 1) + 0.5)
    ax_f.axhline(f_threshold, color="grey", ls="--", lw=0.8)
    handles += [
        Line2D([], [], color="k", ls=":", lw=1.2, label=f"experience E_t (right axis{some})"),
        Line2D([], [], color="grey", ls="--", lw=0.8, label=f"f_thr = {f_threshold:.3g}"),
        Line2D([], [], color="w", marker="D", mfc="0.6", mec="k", ms=7,
               label="discovery (in the skill's colour)"),
        Line2D([], [], color="w", label="gap: skill out of the pool"),
    ]
    if payload:
        handles.append(Line2D([], [], color="tab:orange", ls="--", marker="D", mec="k", label="payload added"))
    legend_column(fig, ax_legend, handles)
    ax_m.set_ylabel("motivation m")
    ax_f.set_ylabel("fitness f")
    ax_f.set_ylim(-0.02, 1.02)
    ax_f.set_xlabel("simulated time [min]")
    ax_m.set_title(title)
    ax_m.grid(alpha=0.3)
    ax_f.grid(alpha=0.3)
    return fig


def plot_development(rows: Sequence[dict], names: Sequence[str], path: Path, title: str,
                     f_threshold: float, developable: int | None = None) -> None:
    """Draw development_figure and write it to ``path``."""
    save_figure(development_figure(rows, names, title, f_threshold, developable), path)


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
