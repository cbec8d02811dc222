"""The figures docs/image.md quotes of the image's format, its check's codes and the golden runs,
each read from the one definition it quotes."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TEXT = " ".join((ROOT / "docs" / "image.md").read_text().split())


def test_the_magic_is_the_model_s():
    from tinydsm.model.agent import IMAGE_MAGIC

    assert IMAGE_MAGIC.to_bytes(4, "little") == b"TDSM"
    assert '(`magic` "TDSM", format `version`' in TEXT


def test_the_counters_saturate_at_their_type_s_top():
    from tinydsm.model.agent import agent_state_layout
    from tinydsm.model.motivation import SCHEDULER_ENTRY
    from tinydsm.model.skills import skill_state_layout

    for layout, field in ((agent_state_layout(5), "step"), (skill_state_layout(1), "executions"),
                          (SCHEDULER_ENTRY, "count")):
        assert layout.field(field).type.name == "uint32_t", (layout.name, field)
    assert "Counters (`step`, `executions`, `count`) are uint32 and saturate at 2^32 − 1." in TEXT


def test_the_state_record_s_growth_with_a_mastery_window_is_the_layout_s():
    from tinydsm.model.skills import skill_state_layout

    for k in (1, 2, 3):
        grown = skill_state_layout(k, history=True).size - skill_state_layout(k).size
        assert f"each skill's state record is `SkillStateH{{k}}`, {grown} B longer" in TEXT, k
        assert skill_state_layout(k, fails=True).size == skill_state_layout(k).size  # "no byte longer"
        assert skill_state_layout(k, history=True, fails=True).size == skill_state_layout(k, history=True).size
    assert "`SkillStateF{k}` (`SkillStateHF{k}` with a history), no byte longer" in TEXT


def test_the_runtime_s_refusal_codes_are_its_own():
    from tinydsm.model.memory.result import Invariant
    from tinydsm.toolchain.native import STEP_CODES

    code = {name: c for c, name in STEP_CODES.items()}
    assert (f"refuses with a code instead: {code['IMAGE_SIZE']} `IMAGE_SIZE`, {code['IMAGE_MAGIC']} `IMAGE_MAGIC`, "
            f"{code['IMAGE_VERSION']} `IMAGE_VERSION`, {code['PLAN_HASH']} `PLAN_HASH`, an allocator's invariant code "
            f"({min(Invariant)}–{max(Invariant)}), {code['BOOKKEEPING']} `BOOKKEEPING` for rule 7, "
            f"{code['CORRUPT']} `CORRUPT` for every other rule") in TEXT


def test_the_trace_s_digest_is_the_replay_s():
    from tinydsm.experiments.replay import image_digest

    assert len(image_digest(bytes(16))) * 4 == 64  # hex digits of a BLAKE2b-64
    assert "the image's digest (`image`, BLAKE2b-64)" in TEXT


def test_the_golden_runs_are_the_cases_the_text_lists():
    from tinydsm.experiments.golden import CASES

    words = {5: "five", 6: "six"}
    assert f"`tests/golden/` pins {words[len(CASES)]} short runs step by step" in TEXT
    assert {c.name for c in CASES} == {p.stem for p in (ROOT / "tests" / "golden").glob("*.json")}
    loaded = [c for c in CASES if c.events]
    assert len(loaded) == 1 and loaded[0].name == "q_paper_load"
    event = loaded[0].events[0]
    assert (f"and Q under `paper` with a {event.grams:g} g load added at {event.at_ms / 60_000:g} min") in TEXT
    assert "SA, Q and random under `compact`, SA under `paper`" in TEXT
    assert sorted(c.name for c in CASES) == sorted(["sa_compact", "q_compact", "random_compact", "sa_paper", "q_paper_load"])
