"""The parameters and sizes docs/paper-notes.md quotes in "Learners" and "Resources", read from the
built-in robot and the budget report (the experiments' figures: tests/test_results_*.py)."""

from __future__ import annotations

from pathlib import Path

from tinydsm.config.robot import load_robot
from tinydsm.model.fixed import q16_from_float

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "paper-notes.md").read_text()


def _section(heading: str) -> str:
    return " ".join(DOC.split(f"\n{heading}\n", 1)[1].split("\n## ", 1)[0].split())


def _q(v: float) -> int:
    return q16_from_float(v)


def test_the_learners_parameters_are_the_built_in_robot_s():
    text = _section("## Learners (Sec. IV-E)")
    sa, q = load_robot().learner.sa, load_robot().learner.q
    assert (sa.T_start, sa.T_end, sa.T_step) == (_q(1), _q(1e-3), _q(3e-4))
    assert "T falls linearly from 1 to 1e-3 by 3e-4 per update" in text
    assert sa.energy_scale == _q(100) and "We use E = 100 (`learner.sa.energy_scale`)" in text
    for learner in (sa, q):
        assert (learner.step_gain, learner.step_min) == (_q(0.25), _q(0.004))
    assert "within ±span·max(0.25·(1 − f), 0.004)" in text and "The built-in robot keeps 0.25." in text
    assert (q.alpha, q.eps_start, q.eps_end, q.eps_decay) == (_q(0.011), _q(1), _q(1e-3), _q(0.98))
    assert "The paper gives α = 0.011, single-step updates and ε-greedy from 1 to 1e-3" in text
    assert "ε decays geometrically by 0.98 per update down to 1e-3" in text


def test_the_noisy_body_s_gain_is_its_config_s():
    noisy = load_robot(ROOT / "examples" / "noisy-body.toml").learner
    assert noisy.sa.step_gain == noisy.q.step_gain == _q(0.4)
    assert "`examples/noisy-body.toml` sets 0.4 for both learners" in _section("## Learners (Sec. IV-E)")


def test_the_resources_figures_are_the_budget_s():
    import dataclasses

    from tinydsm.model.agent import memory_map, plan_allocations
    from tinydsm.model.memory.requests import MemoryConfig
    from tinydsm.plan.report import budget_report

    text = _section("## Resources (Sec. V-D)")
    robot = load_robot()
    learners = [r.layout.size for r in plan_allocations(robot) if r.tag.endswith("/learner")]
    paper = dataclasses.replace(robot, memory=MemoryConfig(policy="paper"))
    row = next(m for m in budget_report(memory_map(paper)).rows if m.name == "Learners")
    assert row.requested_bytes == sum(learners)
    assert (f"Our learner records are {min(learners)}–{max(learners)} B each, so under `--policy paper` they "
            f"inflate {row.requested_bytes} → {row.used_bytes} B ({row.used_bytes / row.requested_bytes:.1f}×)") in text
    budget = robot.memory.budget_bytes
    largest = 1 << (budget.bit_length() - 1)
    assert f"one power-of-two buddy heap within {budget:,} B, whose largest is {largest // 1024} KiB" in text


def _text() -> str:
    return " ".join(DOC.split())


def test_the_progress_parameters_default_is_the_built_in_robot_s():
    im = load_robot().im
    assert im.p_post == im.p_offset
    assert f"(whose default is p_offset = {im.p_offset / 65536:g}, as in Table im-param)" in _text()


def test_the_robot_side_options_ranges_and_defaults_are_the_model_s():
    from tinydsm.model.assessment import (CANDIDATE_EXECUTIONS, MASTERY_WINDOW_MAX, RECHECK_AFTER_MAX,
                                          AssessmentConfig)
    from tinydsm.model.sas import POSE_SAMPLES

    text, robot, a = _text(), load_robot(), AssessmentConfig()
    odd = lambda values: values == tuple(range(1, max(values) + 1, 2))  # noqa: E731
    assert odd(POSE_SAMPLES) and odd(CANDIDATE_EXECUTIONS) and robot.pose_samples == 1
    assert f"`[sas] pose_samples = k` (odd, up to {max(POSE_SAMPLES)}; default {robot.pose_samples})" in text
    assert robot.assessment == a
    assert (f"the defaults (`candidate_executions = {a.candidate_executions}`, `mastery_passes = {a.mastery_passes}`, "
            f"`mastery_window = {a.mastery_window}`, `recheck_base_after = {a.recheck_base_after}`) are the paper's "
            "method") in text
    assert f"(`candidate_executions = k`, odd, 1 to {max(CANDIDATE_EXECUTIONS)})" in text
    assert f"1 ≤ m ≤ n ≤ {MASTERY_WINDOW_MAX})" in text
    assert f"default; 1 to {RECHECK_AFTER_MAX}): an *extension*" in text


def test_the_skills_readings_are_the_built_in_robot_s():
    from tinydsm.model.fixed import Q16_ONE
    from tinydsm.model.sas import TAU_MAX_MS

    text = _section("## Skills (Sec. IV-C)")
    skills = {s.name: s for s in load_robot().skills}
    aml, ama, ms = skills["AML"], skills["AMA"], skills["MS"]
    assert aml.tau_ms == ama.tau_ms and f"we use {aml.tau_ms} ms (`tau_ms`)" in text
    dist, angle = aml.min_distance / Q16_ONE, ama.min_angle / Q16_ONE
    speed = 1000 / aml.tau_ms
    assert (f"AML's and AMA's minimum targets ({dist:g} mm, {angle:g}°) then need at least {dist * speed:g} mm/s "
            f"or {angle * speed:g}°/s") in text
    assert all(skills[n].tau_max_ms == TAU_MAX_MS for n in ("ML", "MA"))
    assert f"learn τ in [0, {TAU_MAX_MS:,}] ms" in text
    assert ms.steps == ("ML", "MA") and f"A = (ML, MA) × {ms.repeat}" in text
    assert f"r = {ms.range_mm / Q16_ONE:g} mm. With `monitor_steps = true` (default)" in text and ms.monitor_steps


def test_the_lighting_skills_readings_are_the_led_robot_s():
    import tomllib

    text = _section("### Lighting skills (Sec. III-A-2's LED example): `examples/led-robot.toml`")
    skills = {s["name"]: s for s in tomllib.loads((ROOT / "examples" / "led-robot.toml").read_text())["skills"]}
    robot = load_robot(ROOT / "examples" / "led-robot.toml")
    lb = skills["LB"]
    target, rng = lb["constants"]["target"], lb["constants"]["range"]
    f_thr = {s.name: s.f_threshold for s in robot.skills}["LB"] / 65536
    assert (f"t = {target:,.0f} ADC counts (about half the 12-bit scale), r = {rng:,.0f} counts; f_thr stays "
            f"{f_thr:.2f}, so LB is learned within ±{round((1 - f_thr) * rng):.0f} counts") in text
    dot = lb["command"]["led"]["tau_ms"]
    assert f"τ is a constant, as the atomic skills' C_τ: {dot} ms" in text
    tau = {n: skills[n]["command"]["led"]["tau_ms"] for n in ("SHORT", "LONG", "DARK")}
    assert tau == {"SHORT": dot, "LONG": 3 * dot, "DARK": dot} and skills["DARK"]["command"]["led"]["duty"] == 0
    assert "SHORT one dot, LONG three dots, DARK a gap of one dot at duty 0" in text
    steps = skills["SOS"]["steps"]
    pattern = ["SHORT", "DARK"] * 3 + ["LONG", "DARK"] * 3 + ["SHORT", "DARK"] * 3
    assert steps == pattern and "steps SHORT, DARK × 3, LONG, DARK × 3, SHORT, DARK × 3" in text
    assert sum(tau[s] for s in steps) < 10_000 and f"an SOS of {len(steps)} steps to stay under 10 s" in text
    dark = skills["DARK"]["constants"]["dark"]
    assert f"r = {rng:,.0f}, o = b with dark = {dark:,.0f} counts" in text
