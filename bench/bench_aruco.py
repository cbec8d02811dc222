"""The ArUco pose source's accuracy on a synthetic sequence: markers rendered at known poses
through a known camera (tinydsm.link.synthetic), tracked by tinydsm.link.aruco.

The setup (docs/link.md, "Accuracy"): a 1920 x 1080 camera, f = 1400 px (69 deg across),
1000 mm above the centre of the paper's 880 x 580 mm arena, tilted 4 deg and -3 deg; the
robot's 25 mm marker 30 mm over the floor; a 120 mm world marker beside the arena.
Each condition is a sequence of poses drawn uniformly over the arena (margin 60 mm),
rendered with that condition's blur and noise, after a warm-up of ``world_frames`` frames of
the robot resting at its first pose (the trackers fix their world frames on them; a
frame lost after it counts in "lost"). Both world-frame modes run on every frame:
the world marker, and the first pose (whose error is the pose's error relative to the
first one, as the arena frame then is). Prints a Markdown table of the error distribution
(the table in docs/link.md) and, with --plot, a figure of it. Deterministic: the same
arguments print the same table.

Run: python bench/bench_aruco.py [--frames 100] [--plot docs/results/link/aruco_error.png]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from tinydsm.link.aruco import ArucoTracker, MarkerSetup  # noqa: E402
from tinydsm.link.synthetic import marker_plane, overhead_camera, render  # noqa: E402

__all__ = ["CONDITIONS", "measure", "table", "main", "CAMERA", "SETUP", "WORLD_AT"]

#: (name, blur sigma px, noise sigma grey levels of 255)
CONDITIONS = (("sharp, no noise", 0.0, 0.0), ("blur 0.7 px, noise 2", 0.7, 2.0), ("blur 1.2 px, noise 5", 1.2, 5.0))
CAMERA = dict(size=(1920, 1080), f_px=1400.0, height_mm=1000.0, centre=(440.0, 290.0), tilt_deg=(4.0, -3.0))
ROBOT_MM, ROBOT_Z_MM, ARENA, MARGIN = 25.0, 30.0, (880.0, 580.0), 60.0
WORLD_MM = 120.0
WORLD_AT = (-100.0, 290.0, 0.0)  #: beside the arena's x = 0 edge
SETUP = MarkerSetup(robot_id=1, robot_mm=ROBOT_MM, world_id=0, world_mm=WORLD_MM, world_pose=WORLD_AT,
                    height_mm=ROBOT_Z_MM)


def _wrap(d: float) -> float:
    return (d + 180.0) % 360.0 - 180.0


def measure(frames: int, blur: float, noise: float, seed: int = 1) -> dict[str, np.ndarray]:
    """Per mode ("world", "first"), the (position mm, heading deg) error of every frame whose
    pose the tracker gave, and the count of lost frames."""
    cam = overhead_camera(**CAMERA)
    cal = cam.calibration()
    world_tracker = ArucoTracker(cal, SETUP)
    first_tracker = ArucoTracker(cal, MarkerSetup(robot_id=1, robot_mm=ROBOT_MM, world_id=None))
    world = marker_plane("DICT_4X4_50", 0, WORLD_MM, (WORLD_AT[0], WORLD_AT[1], 0.0, WORLD_AT[2]))
    rng = np.random.default_rng(seed)
    err: dict[str, list] = {"world": [], "first": []}
    bias: dict[str, list] = {"opencv": [], "edges": []}
    lost = {"world": 0, "first": 0}
    origin = np.array(first_tracker.setup.origin)
    poses = [(rng.uniform(MARGIN, ARENA[0] - MARGIN), rng.uniform(MARGIN, ARENA[1] - MARGIN),
              rng.uniform(-180.0, 180.0)) for _ in range(frames)]
    first_truth = poses[0]
    # warm-up: the robot rests at its first pose while both trackers fix their world frames
    warm = max(SETUP.world_frames, first_tracker.setup.world_frames)
    for i, (x, y, psi) in enumerate([first_truth] * warm + poses):
        img = render(cam, [world, marker_plane("DICT_4X4_50", 1, ROBOT_MM, (x, y, ROBOT_Z_MM, psi))],
                     blur_px=blur, noise=noise, seed=seed * 100_003 + i)
        if i < warm:
            world_tracker.pose(img), first_tracker.pose(img)
            continue
        _corner_bias(cam, world_tracker, img, (x, y, psi), bias)
        got = world_tracker.pose(img)
        if got is None:
            lost["world"] += 1
        else:
            err["world"].append((math.hypot(got[0] - x, got[1] - y), abs(_wrap(got[2] - psi))))
        got = first_tracker.pose(img)
        if got is None:
            lost["first"] += 1
            continue
        # the truth in the first-pose frame: the first true pose at origin, heading 0
        c, s = math.cos(math.radians(-first_truth[2])), math.sin(math.radians(-first_truth[2]))
        dx, dy = x - first_truth[0], y - first_truth[1]
        tx, ty = origin[0] + c * dx - s * dy, origin[1] + s * dx + c * dy
        err["first"].append((math.hypot(got[0] - tx, got[1] - ty), abs(_wrap(got[2] - (psi - first_truth[2])))))
    return ({m: np.array(v).reshape(-1, 2) for m, v in err.items()} | {"lost": lost}
            | {"bias": {k: float(np.mean(v)) for k, v in bias.items()}})


def _corner_bias(cam, tracker: ArucoTracker, img, pose, out: dict[str, list]) -> None:
    """The robot marker's corners' mean outward error (px) along the marker's diagonals:
    OpenCV's sub-pixel corners and the edge-refined ones, against the true projection."""
    x, y, psi = pose
    h = ROBOT_MM / 2
    c, s = math.cos(math.radians(psi)), math.sin(math.radians(psi))
    square = [(-h, h), (h, h), (h, -h), (-h, -h)]
    truth = cam.project(np.array([[x + c * u - s * v, y + s * u + c * v, ROBOT_Z_MM] for u, v in square]))
    centre = truth.mean(axis=0)
    out_dir = (truth - centre) / np.linalg.norm(truth - centre, axis=1)[:, None]
    for key, refine in (("opencv", False), ("edges", True)):
        seen = tracker.detect(img, refine=refine).get(1)
        if seen is not None:
            out[key].append(float(np.mean(np.sum((seen - truth) * out_dir, axis=1))))


def table(frames: int, seed: int = 1, conditions: tuple = CONDITIONS) -> tuple[str, dict]:
    """The Markdown tables (the errors of every condition and mode; the corners' bias), and
    the raw errors. ``conditions``: some of CONDITIONS only (their rows are the same)."""
    lines = ["| condition | world frame | frames | lost | position error mm: median / p95 / max "
             "| heading error deg: median / p95 / max |", "|---|---|---|---|---|---|"]
    raw = {}
    for name, blur, noise in conditions:
        res = measure(frames, blur, noise, seed)
        raw[name] = res
        for mode, label in (("world", "world marker"), ("first", "first pose")):
            e = res[mode]
            pos = " / ".join(f"{v:.2f}" for v in (np.median(e[:, 0]), np.percentile(e[:, 0], 95), e[:, 0].max()))
            head = " / ".join(f"{v:.2f}" for v in (np.median(e[:, 1]), np.percentile(e[:, 1], 95), e[:, 1].max()))
            lines.append(f"| {name} | {label} | {frames} | {res['lost'][mode]} | {pos} | {head} |")
    lines += ["", "| condition | corners' mean outward error px: OpenCV sub-pixel / edge-refined |", "|---|---|"]
    for name, res in raw.items():
        lines.append(f"| {name} | {res['bias']['opencv']:+.3f} / {res['bias']['edges']:+.3f} |")
    return "\n".join(lines), raw


def plot(raw: dict, path: Path) -> None:
    from tinydsm.experiments.plots import plt, save_figure

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for (name, res), colour in zip(raw.items(), ("tab:blue", "tab:green", "tab:red")):
        for mode, style in (("world", "-"), ("first", "--")):  # a condition's colour, a frame's line style
            for ax, col in zip(axes, (0, 1)):
                v = np.sort(res[mode][:, col])
                ax.plot(v, np.arange(1, len(v) + 1) / len(v), style, color=colour,
                        label=f"{name}, {'world marker' if mode == 'world' else 'first pose'}")
    axes[0].set_xlabel("position error (mm)")
    axes[1].set_xlabel("heading error (deg)")
    for ax in axes:
        ax.set_ylabel("share of frames")
        ax.axvline(1.0, color="grey", lw=0.8)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=6, loc="lower right")
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100, help="frames per condition (default 100)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--plot", type=Path, help="write the error distributions' figure here")
    args = ap.parse_args(argv)
    t0 = time.process_time()
    text, raw = table(args.frames, args.seed)
    print(text)
    cpu = time.process_time() - t0
    n = args.frames * len(CONDITIONS)
    print(f"\n{n} frames rendered and tracked twice in {cpu:.1f} CPU s ({1000 * cpu / n:.0f} ms per frame)")
    if args.plot:
        plot(raw, args.plot)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
