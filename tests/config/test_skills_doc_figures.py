"""What docs/skills.md quotes of the types, the skill language's limits, the generated code and the
equality tests, each read from the one definition it quotes. (The written millirobot on the image:
tests/toolchain/test_verify_target.py; the fitness cycles and flash: test_program_bench_docs.py;
the bench runs: tests/test_results_written.py.)"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.model import sas_types
from tinydsm.model.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "skills.md").read_text()
TEXT = " ".join(DOC.split())


def test_the_types_block_is_the_built_in_types():
    """The block says it is "in the form the built-in ones use": every key of every type, `hold`
    included (a type without it is a pulse: an LED written without it would go dark after its tau)."""
    block = DOC.split("## Sensor and actuator types", 1)[1].split("```toml\n", 1)[1].split("```", 1)[0]
    doc = tomllib.loads(block.replace("{ ... }", "{}"))["types"]
    builtin = tomllib.loads(sas_types.BUILTIN_TYPES)
    assert {k: set(v) for k, v in doc.items()} == {k: set(v) for k, v in builtin.items()}
    for kind, types in doc.items():
        for name, spec in types.items():
            assert set(spec) == set(builtin[kind][name]), (kind, name)
            for key, value in spec.items():
                if isinstance(value, dict):  # a packet or command: the elided fields ({ ... }) aside
                    assert set(value) == set(builtin[kind][name][key]), (kind, name, key)
                    for field, f in value.items():
                        assert f in ({}, builtin[kind][name][key][field]), (kind, name, key, field)
                else:
                    assert value == builtin[kind][name][key], (kind, name, key)


def test_the_observation_s_and_a_scalar_s_domains_are_the_model_s():
    assert f"`motion`, dx and dy in ±{sas_types.MOTION_XY_MAX:,} (Q16.16 mm:" in TEXT
    bound = round(sas_types.SCALAR_MAX / 65536)
    assert f"a scalar type's range must lie within ±{bound:,} (`SCALAR_MAX`)" in TEXT


def test_the_language_s_limits_are_the_model_s():
    from tinydsm.config.robot import MAX_OBSERVATIONS
    from tinydsm.model.expr import MAX_NODES

    assert f"t, r and o are lists of one length (1..{MAX_OBSERVATIONS}) of expressions" in TEXT
    assert f"An expression has at most {MAX_NODES} operations." in TEXT
    assert "| `a >> n` | arithmetic shift (rounds toward −∞), n in 0..31 |" in TEXT  # an int32's shifts


def test_the_term_refusal_the_text_shows_is_the_loader_s(tmp_path):
    """The error it shows: the written millirobot with AML's r[1] = 't0 << 4'."""
    line = re.search(r"^(tinydsm run: error: skills\[0\]\.fitness\.r\[1\] = .*)$", DOC, re.M).group(1)
    config = (ROOT / "examples" / "millirobot-written.toml").read_text()
    written = re.sub(r'(\[\[skills\]\]\nname = "AML".*?r = \["[^"]*", )"[^"]*"', r'\1"t0 << 4"', config, count=1, flags=re.S)
    assert written != config
    (tmp_path / "r.toml").write_text(written)
    with pytest.raises(ConfigError) as e:
        load_robot(tmp_path / "r.toml")
    assert line == f"tinydsm run: error: {e.value}"


def test_the_runtime_s_limits_are_the_program_s():
    from tinydsm.model.program import RUNTIME_LIMITS

    assert (f"(`program.RUNTIME_LIMITS`: at most {RUNTIME_LIMITS['params']} learned parameters and "
            f"{RUNTIME_LIMITS['observations']} observations a skill, and {RUNTIME_LIMITS['actuators']} "
            "actuators an action") in TEXT


@pytest.mark.parametrize("robot, name", [(None, "AML"), ("millirobot-led.toml", "LB")])
def test_the_generated_code_shown_is_the_generator_s(robot, name):
    """Each code block's lines, its `...` elisions aside, are lines of the robot's dsm_skills.cpp, in order."""
    from tinydsm.codegen.render import render_all

    rendered = render_all(load_robot(robot and ROOT / "examples" / robot))["dsm_skills.cpp"].splitlines()
    block = next(b for b in re.findall(r"```cpp\n(.*?)```", DOC, re.S) if f"fitness_{name}(" in b)
    at = 0
    for line in (ln for ln in block.splitlines() if ln.strip() != "..."):
        assert line in rendered[at:], f"{line!r} is not in {name}'s generated code (after line {at})"
        at = rendered.index(line, at) + 1


def test_the_equality_tests_draw_as_many_as_the_text_says():
    program = (ROOT / "tests" / "csrc" / "test_program_equality.py").read_text()
    drawn = [int(n) for n in re.findall(r"@settings\(max_examples=(\d+)", program)]
    straight = int(re.search(r"^DRAWN = (\d+)", program, re.M).group(1))
    assert (f"checks the interpreter on {drawn[0]} drawn expressions and {drawn[1]} drawn skill fitnesses, and the "
            f"straight-line code on {straight} drawn skill fitnesses") in TEXT
    written = (ROOT / "tests" / "csrc" / "test_written_verify.py").read_text()
    (n,) = set(re.findall(r"@settings\(max_examples=(\d+)", written))
    assert f"runs drawn written robots in lockstep ({n} here, and the written millirobot)" in TEXT


def test_the_written_skill_shown_is_the_written_millirobot_s():
    block = DOC.split("## A written skill", 1)[1].split("```toml\n", 1)[1].split("```", 1)[0]
    (shown,) = tomllib.loads(block)["skills"]
    written = tomllib.loads((ROOT / "examples" / "millirobot-written.toml").read_text())["skills"]
    assert shown == next(s for s in written if s["name"] == shown["name"])
