"""docs/world.md's arithmetic of the camera's noise floor ("The camera's noise floor", "Median
readings"), worked again from the world's camera noise, the built-in skills' targets and ranges,
and the envelope's frame cost. (The bench's measured shares: test_noise_floor_figures.py.)"""

from __future__ import annotations

import math
from pathlib import Path

from tinydsm.config.robot import load_robot
from tinydsm.config.world import WorldParams
from tinydsm.model.fixed import Q16_ONE

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "world.md").read_text()
SKILLS = {s.name: s for s in load_robot().skills}
W = WorldParams()


def _section(heading: str) -> str:
    return " ".join(DOC.split(f"\n{heading}\n", 1)[1].split("\n## ", 1)[0].split())


def _phi(z: float) -> float:
    """P(|Z| <= z) for a standard normal Z."""
    return math.erf(z / math.sqrt(2))


def test_aml_s_floor_is_the_camera_s_noise_over_its_ranges():
    text = _section("## The camera's noise floor")
    aml = SKILLS["AML"]
    f_thr, length, psi_range = aml.f_threshold / Q16_ONE, aml.min_distance / Q16_ONE, aml.psi_range / Q16_ONE
    gap = round(1 - f_thr, 4)
    assert f"f ≥ f_thr = {f_thr:.2f} needs e₁² + e₂² ≤ 3·{gap:.2f}² = {3 * gap ** 2:.4f}" in text
    assert f"r = (L, L/4, {psi_range:g}°) for L ≥ {length:g} mm" in text

    def spread(sigma: float, sigma_deg: float) -> tuple[float, float]:
        dy = 2 * sigma ** 2 + (length * sigma_deg * math.pi / 180) ** 2
        return dy, 16 * dy / length ** 2 + 2 * sigma_deg ** 2 / psi_range ** 2

    sigma, deg = W.camera_sigma_mm, W.camera_sigma_deg
    dy, total = spread(sigma, deg)
    assert (f"At the default {sigma:g} mm / {deg:g}° and L = {length:g} mm, E[e₁² + e₂²] = 16·{dy:.2f}/{length ** 2:g} "
            f"+ 2·{deg ** 2:.2f}/{psi_range ** 2:g} = {total:.4f}, already above it") in text
    assert total > 3 * gap ** 2
    assert f"of a perfect {length:g} mm move is 1 − √({total:.4f}/3) = {1 - math.sqrt(total / 3):.3f}, just under" in text
    assert f"σ√2/r = {sigma * math.sqrt(2) / (length / 4):.3f} against 1 − f_thr = {gap:.2f}" in text
    _, coarse = spread(1.0, 1.0)
    assert f"At 1 mm / 1°, the sum is {coarse:.3f}, and the RMS f {1 - math.sqrt(coarse / 3):.2f}" in text


def test_the_other_skills_shares_are_their_ranges():
    text = _section("## The camera's noise floor")
    ama, ml, ma, ms = (SKILLS[n] for n in ("AMA", "ML", "MA", "MS"))
    gap = 1 - round(ama.f_threshold / Q16_ONE, 2)
    xy = ama.xy_range / Q16_ONE
    bound = (xy ** 2 * 3 * gap ** 2) / 4  # (dx² + dy²) ≤ 3·gap²·r², dx, dy ~ N(0, 2σ²): a χ² of two
    assert f"AMA** has r = ({xy:g}, {xy:g}, t₂) mm, mm, °" in text and f"1 − exp(−{bound:.4f}/σ²)" in text
    shares = ", ".join(f"{1 - math.exp(-bound / s ** 2):.2f} at {s:g} mm" for s in (0.3, 0.5, 1.0))
    assert f"the share that passes is 1 − exp(−{bound:.4f}/σ²): {shares}" in text
    d, a = ml.distance / Q16_ONE, ma.angle / Q16_ONE
    ml_err, ma_err = gap * d / 2, gap * a / 2  # r = d >> 1, angle >> 1
    assert f"**ML** has e = |dx − {d:g}|/{d / 2:g}, so it passes while the reading errs by at most {ml_err:g} mm" in text
    assert (f"1.00 at 0.3 mm and {_phi(ml_err / (1.0 * math.sqrt(2))):.2f} at 1 mm" in text
            and _phi(ml_err / (0.3 * math.sqrt(2))) > 0.995)
    assert (f"**MA** has e = |dψ − {a:g}|/{a / 2:g}, so it passes within {ma_err:g}°: "
            f"{_phi(ma_err / math.sqrt(2)):.2f} at 1°") in text
    assert f"**MS** has r = {ms.range_mm / Q16_ONE:g} mm" in text


def test_a_median_of_five_and_its_frames_cost_what_the_text_says():
    from tinydsm.cli.commands.envelope import FRAME_MS, MEDIAN_SAMPLES

    text = _section("## Median readings: `[sas] pose_samples`")
    k = MEDIAN_SAMPLES
    # the median of k standard normals: its order statistic's density, integrated
    n, lo, hi = 40_001, -8.0, 8.0
    step = (hi - lo) / (n - 1)
    coeff = math.factorial(k) / math.factorial(k // 2) ** 2
    var = 0.0
    for i in range(n):
        x = lo + i * step
        cdf = 0.5 * (1 + math.erf(x / math.sqrt(2)))
        var += x * x * coeff * (cdf * (1 - cdf)) ** (k // 2) * math.exp(-x * x / 2) / math.sqrt(2 * math.pi) * step
    assert f"The median of {k} Gaussian readings has σ ≈ {math.sqrt(var):.2f} σ" in text
    extra = k - 1
    assert (f"about {FRAME_MS:.0f} ms at an assumed {1000 / FRAME_MS:.0f} frames/s: k − 1 = {extra} extra frames cost "
            f"about {extra * FRAME_MS / 1000:.2f} s per reading, or {2 * extra * FRAME_MS / 1000:.2f} s") in text
    frames = 2 * extra
    assert (f"by the {frames} frames (`overhead_ms` {W.overhead_ms:,.0f} → {W.overhead_ms + frames * FRAME_MS:,.0f} ms; "
            f"under another config, its own turnaround plus {frames * FRAME_MS:.0f} ms)") in text
