"""The equality tests again, on the runtime built with AddressSanitizer and UBSan.

A plain Python cannot load an ASan module, so they run in a subprocess with libasan
preloaded (native_build.sanitizer_env); any out-of-bounds access or undefined behaviour
aborts it. A deliberate overrun shows that the sanitizers are really there."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tinydsm.toolchain import native_build
from tinydsm.config.robot import load_robot

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="g++ is not installed (scripts/toolchain)")

HERE = Path(__file__).resolve().parent
EQUALITY = ["test_rng_equality.py", "test_arena_equality.py", "test_buddy_equality.py",
            "test_memory_map_equality.py", "test_fixed_equality.py", "test_fitness_equality.py",
            "test_reasoner_equality.py", "test_motivation_equality.py", "test_skills_equality.py",
            "test_learners_equality.py",
            # the agent's tests on the built-in robot, whose build this is; corruptions included
            *(f"test_agent_equality.py::{t}" for t in (
                "test_a_fresh_image_is_the_models",
                "test_the_runtime_holds_the_models_image_after_every_step[compact-sa]",
                "test_the_image_check_refuses_what_from_image_refuses", "test_a_replay_that_runs_short_says_so",
                "test_the_image_check_holds_the_maps_bookkeeping",
                "test_packets_outside_the_pose_domain_are_refused_alike",
                "test_a_corrupt_image_gives_a_code_or_a_step_never_a_crash",
                "test_offsets_written_into_an_image_give_a_code_or_a_step_never_a_crash",
                "test_a_handle_pointed_at_the_table_or_the_skill_sets_gives_a_code_never_a_crash",
                "test_a_corrupt_kg_row_is_refused_by_both_checks_and_by_the_step")),
            # the image check against the model's, on corrupted images of the built-in robot
            *(f"test_image_check_equality.py::{t}[compact-sa]" for t in (
                "test_aimed_edits_are_judged_alike", "test_byte_flips_are_judged_alike",
                "test_word_writes_are_judged_alike", "test_the_prng_is_refused_only_when_all_four_words_are_zero",
                "test_selected_is_refused_unless_a_created_skill")),
            "test_image_check_equality.py::test_every_saved_image_is_accepted_by_both"]


@pytest.fixture(scope="session")
def sanitized() -> native_build.NativeBuild:
    return native_build.build(load_robot(), sanitize=True)


def run_sanitized(sanitized, argv: list[str]) -> subprocess.CompletedProcess:
    env = native_build.sanitizer_env()
    env["TINYDSM_NATIVE_SO"] = str(sanitized.path)
    env["HYPOTHESIS_PROFILE"] = "sanitized"
    return subprocess.run([sys.executable, *argv], cwd=HERE.parent.parent, env=env, capture_output=True,
                          text=True, timeout=900)


def test_the_equality_tests_pass_under_the_sanitizers(sanitized):
    result = run_sanitized(sanitized, ["-m", "pytest", "-q", "-p", "no:cacheprovider",
                                       *(str(HERE / f) for f in EQUALITY)])
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    assert " passed" in result.stdout and "skipped" not in result.stdout


def test_the_sanitizers_catch_an_overrun(sanitized):
    code = (f"from tinydsm.toolchain.native_build import load_path\n"
            f"m = load_path({str(sanitized.path)!r})\n"
            f"r = m.ffi.new('dsm_rng *')\n"
            f"out = m.ffi.new('uint32_t[1000]')\n"
            f"m.lib.dsm_rng_fill_u32(r, out, 1001)\n")
    result = run_sanitized(sanitized, ["-c", code])
    assert result.returncode != 0
    assert "heap-buffer-overflow" in result.stderr
