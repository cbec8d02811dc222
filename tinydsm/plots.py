"""Figures of a development run, drawn like the paper's (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plot_development", "save_figure", "SKILL_COLOURS"]

SKILL_COLOURS = {"AML": "tab:green", "AMA": "tab:red", "ML": "tab:olive", "MA": "tab:purple", "MS": "tab:blue"}


def save_figure(fig: "plt.Figure", path: Path) -> None:
    """Lay out, write as PNG and free a figure (every command's plots look alike)."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _colour(name: str, i: int) -> str:
    return SKILL_COLOURS.get(name, f"C{i % 10}")


def plot_development(rows: Sequence[dict], names: Sequence[str], path: Path, title: str,
                     f_threshold: float) -> None:
    """Fig. x_A_01: motivation (top) and fitness (bottom) per skill, experience on a second axis."""
    t = [r["t_ms"] / 60_000 for r in rows]
    fig, (ax_m, ax_f) = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    for i, name in enumerate(names):
        pts = [(tt, r["skills"][name]) for tt, r in zip(t, rows) if name in r["skills"]]
        if not pts:
            continue
        ts = [p[0] for p in pts]
        c = _colour(name, i)
        ax_m.plot(ts, [p[1]["m"] for p in pts], color=c, lw=1.2, label=name)
        ax_f.plot(ts, [p[1]["f"] for p in pts], color=c, lw=1.2, label=name)
        ax_f.plot(ts[0], pts[0][1]["f"], marker="D", color="tab:blue", ms=7, mec="k", zorder=5)
    for tt, r in zip(t, rows):
        if any(e.startswith("payload") for e in r["events"]):
            for ax in (ax_m, ax_f):
                ax.axvline(tt, color="tab:orange", ls="--", lw=1)
            ax_f.plot(tt, 0.02, marker="D", color="tab:orange", ms=8, mec="k", zorder=5)
    for ax in (ax_m, ax_f):
        ax2 = ax.twinx()
        ax2.step(t, [r["E"] for r in rows], where="post", color="k", ls=":", lw=1.2)
        ax2.set_ylabel("experience $E_t$")
        ax2.set_ylim(0, max(len(names), 1) + 0.5)
    ax_f.axhline(f_threshold, color="grey", ls="--", lw=0.8)
    ax_m.set_ylabel("motivation $m$")
    ax_f.set_ylabel("fitness $f$")
    ax_f.set_ylim(-0.02, 1.02)
    ax_f.set_xlabel("simulated time [min]")
    ax_m.legend(loc="upper right", ncol=len(names), fontsize=8)
    ax_m.set_title(title)
    ax_m.grid(alpha=0.3)
    ax_f.grid(alpha=0.3)
    save_figure(fig, path)
