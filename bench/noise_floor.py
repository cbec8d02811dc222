"""The camera's noise floor under each skill's fitness: how often does a perfect move pass f_thr?

    python bench/noise_floor.py [--sigmas 0,0.1,0.3,0.5,0.7,1] [--samples 4000] [--pose-samples K]

A perfect execution moves the robot exactly onto its skill's target: AML a straight move
of 20 mm (the shortest it accepts, where SA often stops) and of 50 mm, AMA and MA a turn
in place by 90 deg, ML a straight 50 mm, MS a closed square. Only the camera errs: both
readings get the world's Gaussian noise (sigma mm per axis and sigma deg, the two set
equal, as the default robot's 0.3 mm / 0.3 deg) and its quantisation, and the skill's own
reasoner and fixed-point fitness (Sec. III-A-2) judge the motion. The table gives the share
of such executions at f >= f_thr and their mean fitness. A learned skill is re-assessed at
every execution (docs/paper-notes.md), so this share bounds how long it can stay learned.
``--pose-samples K`` takes each reading as the agent does with ``[sas] pose_samples = K``: the
median of K packets at rest (sas.pose_median). Seeded: the same table every time.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from tinydsm.config.world import WorldParams
from tinydsm.sim.world import _q16  # the camera's own quantisation
from tinydsm.config.robot import load_robot
from tinydsm.model.fitness import fitness
from tinydsm.model.fixed import Q16_ONE, q16_wrap_deg
from tinydsm.model.reasoner import observe
from tinydsm.model.sas import PosePacket, pose_median
from tinydsm.model.skills import fitness_vectors

#: (label, skill, forward mm, turn deg) of each perfect execution
CASES = (("AML 20 mm", "AML", 20.0, 0.0), ("AML 50 mm", "AML", 50.0, 0.0), ("AMA 90°", "AMA", 0.0, 90.0),
         ("ML 50 mm", "ML", 50.0, 0.0), ("MA 90°", "MA", 0.0, 90.0), ("MS closed", "MS", 0.0, 0.0))


def _reading(x: float, y: float, psi: float, s_mm: float, s_deg: float, w: WorldParams,
             rng: np.random.Generator) -> PosePacket:
    nx, ny, npsi = rng.standard_normal(3)
    return PosePacket(_q16(x + s_mm * nx, w.camera_step_mm), _q16(y + s_mm * ny, w.camera_step_mm),
                      q16_wrap_deg(_q16(psi + s_deg * npsi, w.camera_step_deg)), 0)


def pass_share(skill, forward: float, turn: float, sigma: float, samples: int, seed: int,
               k: int = 1) -> tuple[float, float]:
    """(share at f >= f_thr, mean f) of ``samples`` perfect executions seen by a camera of ``sigma``,
    each reading the median of ``k`` packets."""
    w = WorldParams()
    rng = np.random.default_rng(seed)
    thr = skill.f_threshold
    hits, total = 0, 0.0
    for _ in range(samples):
        psi0 = rng.uniform(-180.0, 180.0)
        x0, y0 = w.arena_width_mm / 2, w.arena_height_mm / 2
        a = math.radians(psi0)
        start = pose_median([_reading(x0, y0, psi0, sigma, sigma, w, rng) for _ in range(k)])
        x1, y1 = x0 + forward * math.cos(a), y0 + forward * math.sin(a)
        end = pose_median([_reading(x1, y1, psi0 + turn, sigma, sigma, w, rng) for _ in range(k)])
        f = fitness(*fitness_vectors(skill, observe(start, end)))
        hits += f >= thr
        total += f / Q16_ONE
    return hits / samples, total / samples


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sigmas", default="0,0.1,0.3,0.5,0.7,1", help="camera sigmas, mm and deg")
    ap.add_argument("--samples", type=int, default=4000)
    ap.add_argument("--pose-samples", type=int, default=1, choices=(1, 3, 5, 7, 9),
                    help="packets per reading, their median taken (the agent's [sas] pose_samples)")
    args = ap.parse_args()
    sigmas = [float(s) for s in args.sigmas.split(",")]
    skills = {s.name: s for s in load_robot().skills}
    print("| perfect execution | " + " | ".join(f"σ {s:g}" for s in sigmas) + " |")
    print("|---|" + "---|" * len(sigmas))
    for i, (label, name, forward, turn) in enumerate(CASES):
        cells = []
        for j, s in enumerate(sigmas):
            p, f = pass_share(skills[name], forward, turn, s, args.samples, seed=1000 * i + j,
                              k=args.pose_samples)
            cells.append(f"{p:.2f} (f̄ {f:.3f})")
        print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
