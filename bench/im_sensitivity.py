"""Which world property the IM configurations are sensitive to: the sweep's spread, one parameter at a time.

    PYTHONPATH=. python bench/im_sensitivity.py [--preset paper-robot] [--seeds 5] [--minutes 30]
        [--params gain_right,dead_zone,...] [--out out/im-sensitivity]

From the preset's world, it moves one coordinate of the calibration's grid (bench/calibrate_world.py
SEARCH) at a time to the lowest and the highest value of its grid (only the other end where the
preset's value, or the default where the preset lists none, is one of them), writes the built-in
robot's config with that [world] (preset plus the one field), runs `tinydsm sweep --config F` on it into
OUT/<param>-<value>/, and tabulates the spread of the IM Score (max - min of the six
configurations' means, the paper's: 0.270) against the preset's own sweep on the same seeds.

A change of spread is called within noise when it is smaller than twice its standard error,
taken as sqrt(2) times the mean standard error of one configuration's mean (sd / sqrt(seeds)) of
the two sweeps: the spread is a difference of two such means. The table goes to OUT/summary.md
and the figures to OUT/results.json.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from calibrate_world import SEARCH, config_text, world_fields  # noqa: E402

from tinydsm.config.world import PRESETS, WorldParams  # noqa: E402
from tinydsm.cli import main as tinydsm  # noqa: E402
from tinydsm.cli.commands.common import markdown_table  # noqa: E402


def sweep_figures(folder: Path) -> dict:
    """One sweep's spread and what tells a spread of orderings from one of failed development: each
    configuration's IM Score sd over seeds, its mean fitness f̄, and its runs' lowest final mean fitness."""
    res = json.loads((folder / "results.json").read_text())
    means = {c: v["score"]["mean"] for c, v in res["configs"].items()}
    se = sum(v["score"]["sd"] for v in res["configs"].values()) / len(means) / math.sqrt(res["seeds"])
    with open(folder / "runs.csv", newline="") as f:
        runs = list(csv.DictReader(f))
    return {"spread": max(means.values()) - min(means.values()), "se_mean": se, "means": means,
            "sd": {c: v["score"]["sd"] for c, v in res["configs"].items()},
            "f_bar": {c: v["f"]["mean"] for c, v in res["configs"].items()},
            "final_fitness_min": {c: min(float(r["final_mean_fitness"]) for r in runs if r["config"] == c)
                                  for c in means},
            "ranking": res["ranking"], "verdict": res["verdict"], "paired": res["paired_vs_baseline"],
            "resolved": sum(p["resolved"] for p in res["paired_vs_baseline"].values())}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper-robot", choices=sorted(PRESETS))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--params", default=",".join(SEARCH))
    ap.add_argument("--out", default="out/im-sensitivity")
    args = ap.parse_args()
    out = Path(args.out)
    (out / "configs").mkdir(parents=True, exist_ok=True)
    world = WorldParams(**PRESETS[args.preset])  # a field the preset does not list is at its default

    def sweep(tag: str, fields: dict[str, float]) -> dict:
        cfg = out / "configs" / f"{tag}.toml"
        cfg.write_text(config_text(args.preset, fields))
        folder = out / tag
        rc = tinydsm(["sweep", "--config", str(cfg), "--seeds", str(args.seeds),
                      "--minutes", f"{args.minutes:g}", "--out", str(folder)])
        if rc:
            raise SystemExit(rc)
        return sweep_figures(folder)

    base = sweep(args.preset, {})
    rows, data = [], {"preset": args.preset, "seeds": args.seeds, "minutes": args.minutes, "base": base, "moves": []}
    rows.append([f"{args.preset} itself", "—", f"{base['spread']:.3f}", "—", base["ranking"][0], base["ranking"][-1],
                 f"{base['resolved']}/5"])
    for name in args.params.split(","):
        grid = SEARCH[name]
        at = getattr(world, next(iter(world_fields({name: grid[0]}))))  # the camera: its mm field
        # a preset at one end of a grid moves one way only
        for value in sorted({min(grid), max(grid)} - {at}):
            fields = world_fields({name: value})
            fig = sweep(f"{name}-{value:g}", fields)
            delta = fig["spread"] - base["spread"]
            se = math.sqrt(2) * (fig["se_mean"] + base["se_mean"]) / 2
            noise = "within noise" if abs(delta) < 2 * se else "beyond 2 SE"
            rows.append([name, f"{at:g} → {value:g}", f"{fig['spread']:.3f}", f"{delta:+.3f} ± {se:.3f} ({noise})",
                         fig["ranking"][0], fig["ranking"][-1], f"{fig['resolved']}/5"])
            data["moves"].append({"param": name, "from": at, "to": value, **fig, "delta": delta, "delta_se": se,
                                  "within_noise": abs(delta) < 2 * se})
    md = markdown_table(["parameter", "value", "IM Score spread", "Δ spread vs the preset", "first", "last",
                         "paired differences resolved"], rows)
    (out / "results.json").write_text(json.dumps(data, indent=2) + "\n")
    (out / "summary.md").write_text(
        f"# The IM spread, one world parameter at a time\n\n`python bench/im_sensitivity.py --preset {args.preset} "
        f"--seeds {args.seeds} --minutes {args.minutes:g}`\n\n{md}\n")
    print(md)
    print(f"wrote {out}/summary.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
