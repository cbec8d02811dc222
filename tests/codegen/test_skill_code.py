"""The straight-line skill code (tinydsm/codegen/skill_code.py): what each generated function
reads and writes, that copies of a skill share its functions and that the specs point to them.
Its values against the model: tests/csrc/test_program_equality.py and test_written_verify.py."""

from __future__ import annotations

import dataclasses
import re

from tinydsm.codegen.render import render_all
from tinydsm.codegen.skill_code import c_expr, skill_functions
from tinydsm.config.naming import c_identifiers
from tinydsm.config.robot import load_robot
from tinydsm.model import expr
from tinydsm.plan.scale import with_copies

ROBOT = load_robot()


def _functions(robot):
    return skill_functions(robot, list(c_identifiers((f"skills[{i}].name", s.name) for i, s in enumerate(robot.skills))))


def test_each_operation_is_its_program_hpp_function():
    e = expr.parse("max(abs(dx - dy) * 1.5, t0 >> 2) / 3 + min(-dpsi, 2) << 1",
                   {"dx": ("obs", 0), "dy": ("obs", 1), "dpsi": ("obs", 2), "t0": ("t", 0)}, "e")
    assert c_expr(e) == ("op_shl(op_add(op_div(op_max(op_mul(op_abs(op_sub(obs[0], obs[1])), 98304), "
                         "op_shr(t[0], 2)), 196608), op_min(op_neg(obs[2]), 131072)), 1)")
    assert c_expr(("const", -(1 << 31))) == "Q16_MIN"


def test_a_term_per_statement_t_before_r_and_o_constants_folded():
    functions, per_skill = _functions(ROBOT)
    ml = next(f for f in functions if f.name == per_skill[2][0])
    assert ml.body == ("t[0] = 3276800;  // 50", "r[0] = 1638400;  // (50 >> 1)", "o[0] = obs[0];  // dx", "return 1u;")
    aml = next(f for f in functions if f.name == per_skill[0][0])
    assert [b.split(" =")[0] for b in aml.body[:-1]] == ["t[0]", "t[1]", "t[2]", "r[0]", "r[1]", "r[2]",
                                                         "o[0]", "o[1]", "o[2]"]


def test_equal_programs_share_their_functions_and_a_sequence_has_no_actions():
    same = dataclasses.replace(ROBOT, skills=ROBOT.skills + tuple(
        dataclasses.replace(ROBOT.skills[2], name=f"ML{i}") for i in range(20)))
    functions, per_skill = _functions(same)
    assert len(functions) == len(_functions(ROBOT)[0])  # 20 more skills, no more code
    assert set(per_skill[len(ROBOT.skills):]) == {per_skill[2]}
    assert per_skill[4][1] == "nullptr"  # MS
    # tinydsm scale's copies differ in their distance: a fitness each, their A shared
    functions, per_skill = _functions(with_copies(ROBOT, "ML", 20))
    assert len(functions) == len(_functions(ROBOT)[0]) + 20
    assert {a for _, a in per_skill[len(ROBOT.skills):]} == {per_skill[2][1]}


def test_an_unread_parameter_is_unnamed_and_every_spec_points_to_its_functions():
    files = render_all(ROBOT)
    assert "uint32_t actions_AML(const int32_t* params, const int32_t* /*base_params*/, Action* out) {" in files[
        "dsm_skills.cpp"]
    pointed = re.findall(r"s\.fitness_fn = &(\w+);\n    s\.actions_fn = &?(\w+);", files["dsm_config.cpp"])
    assert pointed == [tuple(fns) for fns in _functions(ROBOT)[1]]
    for fn in {f for pair in pointed for f in pair if f != "nullptr"}:
        assert f"uint32_t {fn}(" in files["dsm_config.hpp"] and f"uint32_t {fn}(" in files["dsm_skills.cpp"]


def test_an_action_commands_every_actuator_of_the_sas_the_undriven_at_rest():
    """millirobot-led (m1, m2, led): a motion skill's A rests the LED, LB's rests both motors;
    LB's fitness reads the brightness reasoner's b."""
    from pathlib import Path

    robot = load_robot(Path(__file__).resolve().parents[2] / "examples" / "millirobot-led.toml")
    functions, per_skill = _functions(robot)
    by_name = {f.name: f for f in functions}
    names = [s.name for s in robot.skills]
    aml = by_name[per_skill[names.index("AML")][1]].body
    assert aml[:4] == ("out->cmd[0].value = params[0];  // motor force", "out->cmd[0].tau_ms = 500u;  // motor tau_ms",
                       "out->cmd[1].value = params[1];  // motor force", "out->cmd[1].tau_ms = 500u;  // motor tau_ms")
    assert aml[4:] == ("out->cmd[2].value = 0;  // at rest", "out->cmd[2].tau_ms = 0u;", "return 1u;")
    fit, act = per_skill[names.index("LB")]
    lb = by_name[act].body
    assert lb[:4] == ("out->cmd[0].value = 0;  // at rest", "out->cmd[0].tau_ms = 0u;",
                      "out->cmd[1].value = 0;  // at rest", "out->cmd[1].tau_ms = 0u;")
    assert lb[4].startswith("out->cmd[2].value = params[0];") and lb[-1] == "return 1u;"
    assert "obs[0]" in " ".join(by_name[fit].body) and "over the brightness sensor's b, db" in by_name[fit].comment
