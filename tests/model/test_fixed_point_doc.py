"""docs/fixed-point.md's table of formats: each range and unit count it quotes is the model's
constant or the built-in robot's parameter, as loaded."""

from __future__ import annotations

import re
from pathlib import Path

from tinydsm.config.robot import load_robot
from tinydsm.experiments.paper import IM_CONFIG_NAMES, figures
from tinydsm.model.fitness import E_CLAMP
from tinydsm.model.fixed import DEG_180, Q16_ONE, q16_from_float
from tinydsm.model.image_check import MOTIVATION_MAX
from tinydsm.model.kg import KnowledgeGraph
from tinydsm.model.motivation import difficulty, motivation
from tinydsm.model.sas import POSE_XY_MAX, TAU_MAX_MS

ROOT = Path(__file__).resolve().parents[2]


def rows() -> dict[str, list[str]]:
    table = (ROOT / "docs" / "fixed-point.md").read_text().split("| quantity |", 1)[1].split("\n\n", 1)[0]
    cells = ([c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", ln.strip("|"))] for ln in table.splitlines()[2:])
    return {r[0]: r[1:] for r in cells}  # a cell's \| is a literal bar


def test_the_ranges_are_the_model_s():
    r = rows()
    assert POSE_XY_MAX == (1 << 29) - 1 and "≤ 2²⁹ − 1" in r["pose x, y (packet)"][2]
    assert f"360° = {2 * DEG_180:,}" in r["pose ψ (packet)"][3]
    assert r["motor τ"][2] == f"0 … {TAU_MAX_MS:,} ms"
    assert all(s.tau_max_ms <= TAU_MAX_MS for s in load_robot().skills)
    assert r["error e_i"][0] == f"Q16.16, clamped to {E_CLAMP / Q16_ONE:.1f}"
    n_limit = max(figures()["im"]["configs"][n]["N_limit"] for n in IM_CONFIG_NAMES)
    assert r["novelty n"][2] == f"0 … N_limit ({n_limit:g} in high_Nlimit)"
    im = load_robot().im
    p_post_max = max(figures()["im"]["configs"][n]["p_post"] for n in IM_CONFIG_NAMES)
    top = (im.p_scale + im.p_offset) / Q16_ONE  # a learning skill's progress at f = f_thr
    assert r["progress p"][2] == f"{1 - p_post_max:g} … {top:g} (negative only with `literal`)".replace("-", "−")
    # m over the paper's configurations: the largest n, the extreme p, the deepest skill's d (MS)
    n_pred = max(bin(s).count("1") for s in KnowledgeGraph.from_robot(load_robot()).pred)  # MS: 4
    d = difficulty([Q16_ONE] * n_pred)
    p_lo, p_hi = q16_from_float(1 - p_post_max), im.p_scale + im.p_offset
    m_lo, m_hi = (round(motivation(q16_from_float(n_limit), p, d) / Q16_ONE) for p in (p_lo, p_hi))
    cell = r["motivation m = n·p·d"][2]
    assert cell.startswith(f"{m_lo:,} … {m_hi:,} (high_Nlimit, MS)".replace("-", "−"))
    assert f"at most {MOTIVATION_MAX // Q16_ONE:,} (an integer below 2⁴¹)" in cell and MOTIVATION_MAX < 1 << 41


def test_the_parameters_units_are_the_loaded_robot_s():
    r, robot = rows(), load_robot()
    sa, q = robot.learner.sa, robot.learner.q
    assert f"1e-3 is {sa.T_end} units, the step 3e-4 is {sa.T_step} units" in r["SA temperature T"][3]
    assert f"α = 0.011 ({q.alpha} units)" in r["Q-values, α, ε"][2]
    text = " ".join((ROOT / "docs" / "fixed-point.md").read_text().split())
    assert f"γ = 0.003 becomes {robot.im.gamma}/65536 = {robot.im.gamma / 65536:.7f}" in text


def test_the_callers_bounds_are_the_config_caps():
    """"Bounds the callers guarantee": the IM cap against the paper's largest value, the deepest
    KG, τ's span and the Q-table's actions, from their one definition each."""
    from tinydsm.config.robot import IM_MAX, MAX_SKILLS
    from tinydsm.model.program import RUNTIME_LIMITS

    text = " ".join((ROOT / "docs" / "fixed-point.md").read_text().split())
    n_limit = max(figures()["im"]["configs"][n]["N_limit"] for n in IM_CONFIG_NAMES)
    assert IM_MAX / n_limit > 6
    assert (f"≤ {IM_MAX:,.0f} (`IM_MAX`, over six times the paper's largest value, N_limit = {n_limit:g})") in text
    assert f"(and progress_min ≤ {IM_MAX:,.0f})" in text
    assert f"at most MAX_SKILLS − 1 = {MAX_SKILLS - 1:,} prerequisites of f ≤ 1" in text
    assert f"τ spans at most {TAU_MAX_MS:,} ms" in text
    assert f"the Q-table's `below(n_actions)` ≤ {3 ** RUNTIME_LIMITS['params'] - 1}" in text


def test_the_cordic_s_single_product_overflows_where_the_text_says():
    """"One int64 product overflows once |v| exceeds about 2,048 mm": xs is |v| widened by 64
    and grown by the iterations' gain K, and xs · G + 2³⁵ must stay below 2⁶³."""
    import math

    from tinydsm.model.fixed import CORDIC_ATAN_Q24, CORDIC_GAIN_Q30

    gain = math.prod(math.sqrt(1 + 2.0 ** (-2 * i)) for i in range(len(CORDIC_ATAN_Q24)))
    v_mm = ((1 << 63) - 1 - (1 << 35)) / CORDIC_GAIN_Q30 / (64 * gain) / Q16_ONE
    text = " ".join((ROOT / "docs" / "fixed-point.md").read_text().split())
    assert f"After the {len(CORDIC_ATAN_Q24)} iterations xs" in text
    assert f"once \\|v\\| exceeds about {round(v_mm):,} mm (2²⁷ in Q16.16" in text and round(v_mm * Q16_ONE) == 1 << 27
    assert "(`(int64_t)x * 64`)" in text


def test_the_sdk_division_cost_is_the_cycle_model_s():
    from tinydsm.toolchain.cycles import SDK_DIVIDE_CYCLES

    text = " ".join((ROOT / "docs" / "fixed-point.md").read_text().split())
    assert f"the SIO divider (about {SDK_DIVIDE_CYCLES} cycles, docs/target.md, \"Division\")" in text
