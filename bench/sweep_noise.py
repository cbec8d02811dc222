"""The IM sweep at several camera noise levels: is the sweep's small spread the camera's doing?

    python bench/sweep_noise.py [--levels 0,0.1,0.3,1] [--seeds 10] [--minutes 30] [--out out/sweep-noise]

For each level s it writes the built-in millirobot config with a [world] table that sets
camera_sigma_mm = s and camera_sigma_deg = s (the default robot has 0.3 mm and 0.3 deg, so
both scale together), runs `tinydsm sweep --config F` on it into OUT/sigma-<s>/, and tabulates
per level: the spread of the IM Score between configurations (max - min of the means), the
regressions per run (a skill at f_thr falling below it, from runs.csv), the ranking and its
bootstrap odds, and the sweep's own verdict. The table goes to OUT/summary.md.
"""

from __future__ import annotations

import argparse
import csv
import json
from importlib import resources
from pathlib import Path

from tinydsm.cli import main as tinydsm
from tinydsm.cli.commands.common import markdown_table


def config_text(sigma: float) -> str:
    """The built-in robot with its camera noise set to sigma (mm and deg)."""
    base = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
    return base + f"\n[world]\ncamera_sigma_mm = {sigma!r}\ncamera_sigma_deg = {sigma!r}\n"


def level_row(folder: Path, sigma: float) -> list[str]:
    res = json.loads((folder / "results.json").read_text())
    with (folder / "runs.csv").open() as fh:
        runs = list(csv.DictReader(fh))
    means = {c: v["score"]["mean"] for c, v in res["configs"].items()}
    regs = [int(r["regressions"]) for r in runs]
    base_regs = [int(r["regressions"]) for r in runs if r["config"] == "baseline"]
    odds = res["rank_odds"] or {}
    order = res["ranking"]
    ranking = " > ".join(f"{c} ({odds[c]['first']:.2f})" if odds else c for c in order)
    last = f"{odds[order[-1]]['last']:.2f}" if odds else "—"
    return [f"{sigma:g}", f"{min(means.values()):.3f}–{max(means.values()):.3f}",
            f"{max(means.values()) - min(means.values()):.3f}", f"{means.get('baseline', float('nan')):.3f}",
            f"{sum(base_regs) / max(1, len(base_regs)):.1f}", f"{sum(regs) / len(regs):.1f}",
            ranking, last, res["verdict"]]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="0,0.1,0.3,1", help="camera sigmas, mm and deg (default: 0,0.1,0.3,1)")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--out", default="out/sweep-noise")
    args = ap.parse_args()
    levels = [float(s) for s in args.levels.split(",")]
    out = Path(args.out)
    (out / "configs").mkdir(parents=True, exist_ok=True)
    rows = []
    for sigma in levels:
        cfg = out / "configs" / f"camera-{sigma:g}.toml"
        cfg.write_text(config_text(sigma))
        folder = out / f"sigma-{sigma:g}"
        rc = tinydsm(["sweep", "--config", str(cfg), "--seeds", str(args.seeds),
                      "--minutes", f"{args.minutes:g}", "--out", str(folder)])
        if rc:
            raise SystemExit(rc)
        rows.append(level_row(folder, sigma))
    md = markdown_table(["camera σ (mm, °)", "IM Score range", "spread", "baseline IM Score",
                         "regressions per run (baseline)", "regressions per run (all)",
                         "ranking (P(first))", "P(last) of the last", "verdict"], rows)
    (out / "summary.md").write_text(
        f"# The IM sweep against camera noise\n\n`python bench/sweep_noise.py --levels {args.levels} "
        f"--seeds {args.seeds} --minutes {args.minutes:g}`\n\n{md}\n")
    print(md)
    print(f"wrote {out}/summary.md")


if __name__ == "__main__":
    main()
