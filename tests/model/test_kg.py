"""Knowledge graph (Sec. III-B, Appendix A): pred is the transitive closure; the skill pool M_O."""

from __future__ import annotations

import copy
import tomllib
from importlib import resources

from hypothesis import given
from hypothesis import strategies as st

from tinydsm.config.robot import parse_robot
from tinydsm.model.kg import KnowledgeGraph, kg_layout, kg_work_layout, query_pool, query_pred
from tinydsm.model.layout import Record

#: The built-in millirobot as a parsed TOML document: tests derive their robots from it.
BUILTIN = tomllib.loads(resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text())


def builtin(**sas) -> dict:
    doc = copy.deepcopy(BUILTIN)
    doc["sas"].update(sas)
    return doc


DEFAULT = KnowledgeGraph.from_robot(parse_robot(BUILTIN))
NAMES = DEFAULT.names


def mask(*names: str, kg: KnowledgeGraph = DEFAULT) -> int:
    return sum(1 << kg.names.index(n) for n in names)


def names_of(m: int, kg: KnowledgeGraph = DEFAULT) -> set[str]:
    return {kg.names[i] for i in kg.members(m)}


# --- the paper's millirobot -------------------------------------------------------------------


def test_default_graph_has_the_five_skills_of_the_paper():
    assert NAMES == ("AML", "AMA", "ML", "MA", "MS")
    assert DEFAULT.available == mask(*NAMES)


def test_default_pred_is_the_hierarchy_of_sec_iv_c():
    pred = dict(zip(NAMES, (names_of(p) for p in DEFAULT.pred)))
    assert pred == {"AML": set(), "AMA": set(), "ML": {"AML"}, "MA": {"AMA"},
                    "MS": {"ML", "MA", "AML", "AMA"}}
    assert names_of(DEFAULT.direct[NAMES.index("MS")]) == {"ML", "MA"}


def test_newborn_pool_is_the_two_atomic_skills():
    assert names_of(DEFAULT.pool(0)) == {"AML", "AMA"}


def test_learning_aml_unlocks_ml():
    assert names_of(DEFAULT.pool(mask("AML"))) == {"AML", "AMA", "ML"}


def test_learning_both_atomics_unlocks_both_moves_but_not_the_square():
    assert names_of(DEFAULT.pool(mask("AML", "AMA"))) == {"AML", "AMA", "ML", "MA"}


def test_learning_all_four_moves_unlocks_ms():
    assert names_of(DEFAULT.pool(mask("AML", "AMA", "ML", "MA"))) == set(NAMES)


def test_learned_skill_leaves_the_pool_when_its_prerequisite_regresses():
    # ML is still learned, but AML fell below its threshold: ML (and MS) wait for AML to recover.
    pool = names_of(DEFAULT.pool(mask("AMA", "ML", "MA")))
    assert pool == {"AML", "AMA", "MA"}


def test_robot_without_actuators_has_an_empty_pool():
    kg = KnowledgeGraph.from_robot(parse_robot(builtin(actuators=[])))
    assert kg.available == 0
    assert kg.pool(0) == 0
    assert kg.pool(mask(*NAMES)) == 0


def test_robot_with_one_motor_or_no_pose_sensor_has_an_empty_pool():
    for body in ({"actuators": ["m1"]}, {"sensors": []}):
        kg = KnowledgeGraph.from_robot(parse_robot(builtin(**body)))
        assert kg.pool(mask(*NAMES)) == 0, body


def test_unavailable_prerequisite_blocks_its_dependents_even_if_marked_learned():
    # B drives motors the body has; its prerequisite A drives motors it lacks.
    doc = builtin(actuators=["m3", "m4"])
    doc["kg"]["actuators"].update(m3="motor", m4="motor")
    doc["skills"] = [
        {"name": "A", "kind": "atomic_linear", "sensors": ["pose"], "actuators": ["m1", "m2"]},
        {"name": "B", "kind": "atomic_angular", "requires": ["A"], "sensors": ["pose"],
         "actuators": ["m3", "m4"]},
    ]
    kg = KnowledgeGraph.from_robot(parse_robot(doc))
    assert kg.available == 0b10
    assert kg.pool(0b11) == 0


# --- random DAGs ------------------------------------------------------------------------------


@st.composite
def dags(draw) -> tuple[list[str], list[set[str]]]:
    """Skill names in config order and each skill's direct prerequisites (acyclic by construction)."""
    n = draw(st.integers(1, 10))
    topo = [f"S{i}" for i in range(n)]  # edges only point to earlier skills of this order
    requires = {s: {topo[j] for j in range(i) if draw(st.booleans())} for i, s in enumerate(topo)}
    order = draw(st.permutations(topo))  # the config lists them in any order
    return list(order), [requires[s] for s in order]


def robot_of(order: list[str], requires: list[set[str]]) -> KnowledgeGraph:
    doc = copy.deepcopy(BUILTIN)
    doc["skills"] = [
        {"name": s, "kind": "atomic_linear", "requires": sorted(r), "sensors": ["pose"],
         "actuators": ["m1", "m2"]}
        for s, r in zip(order, requires)
    ]
    return KnowledgeGraph.from_robot(parse_robot(doc))


def reachable(order: list[str], requires: list[set[str]], s: str) -> set[str]:
    direct = dict(zip(order, requires))
    seen: set[str] = set()
    stack = list(direct[s])
    while stack:
        p = stack.pop()
        if p not in seen:
            seen.add(p)
            stack.extend(direct[p])
    return seen


@given(dags())
def test_pred_is_the_transitive_closure(dag):
    order, requires = dag
    kg = robot_of(order, requires)
    assert kg.names == tuple(order)
    for i, s in enumerate(order):
        assert names_of(kg.direct[i], kg) == requires[i]
        assert names_of(kg.pred[i], kg) == reachable(order, requires, s)


@given(dags(), st.data())
def test_pool_is_available_skills_whose_every_prerequisite_is_learned(dag, data):
    order, requires = dag
    kg = robot_of(order, requires)
    learned = data.draw(st.integers(0, (1 << kg.n) - 1))
    expected = {s for s in order if reachable(order, requires, s) <= names_of(learned, kg)}
    assert names_of(kg.pool(learned), kg) == expected


@given(dags(), st.data())
def test_pool_is_monotone_in_the_learned_set(dag, data):
    order, requires = dag
    kg = robot_of(order, requires)
    full = (1 << kg.n) - 1
    learned2 = data.draw(st.integers(0, full))
    learned1 = learned2 & data.draw(st.integers(0, full))  # a subset of learned2
    assert kg.pool(learned1) & ~kg.pool(learned2) == 0


@given(dags())
def test_skills_without_prerequisites_are_always_in_the_pool(dag):
    order, requires = dag
    kg = robot_of(order, requires)
    roots = {s for s, r in zip(order, requires) if not r}
    assert names_of(kg.pool(0), kg) == roots
    assert kg.pool((1 << kg.n) - 1) == (1 << kg.n) - 1


def records_of(kg: KnowledgeGraph) -> tuple[Record, Record]:
    """The KgTable and KgWork records the agent queries, written from ``kg``."""
    table, work = kg_layout(kg.n, kg.n_edges), kg_work_layout(kg.n)
    rec = Record(bytearray(table.size), 0, table)
    kg.write(rec)
    return rec, Record(bytearray(work.size), 0, work)


@given(dags(), st.data())
def test_the_agents_queries_on_the_record_are_the_reference_pool_and_pred(dag, data):
    # Dense DAGs reach a prerequisite by many paths (S3 requiring S0, S1, S2 and S2 requiring
    # S0, S1): the walk's stack of n entries must still hold it, and leave visited empty.
    order, requires = dag
    kg = robot_of(order, requires)
    rec, work = records_of(kg)
    learned = data.draw(st.integers(0, (1 << kg.n) - 1))
    assert query_pool(rec, kg.n, learned) == kg.pool(learned)
    for i in range(kg.n):
        found = query_pred(rec, work, i)
        assert sorted(found) == kg.members(kg.pred[i]) and len(found) == len(set(found))
        assert not any(work.view("visited"))


def test_a_prerequisite_required_directly_and_through_another_fits_the_stack():
    # S4 requires S0..S3 and S3 requires S0..S2: a walk that pushes a skill once per path
    # would need 3 + 3 = 6 > 5 entries
    order = [f"S{i}" for i in range(5)]
    requires = [set(), set(), set(), {"S0", "S1", "S2"}, {"S0", "S1", "S2", "S3"}]
    kg = robot_of(order, requires)
    rec, work = records_of(kg)
    assert sorted(query_pred(rec, work, 4)) == [0, 1, 2, 3]
