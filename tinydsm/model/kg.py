"""Knowledge graph K = {E, U, P, tau} (Sec. III-B): a DAG of skill, sensor and actuator entities.

An edge o -> e means: e (a sensor/actuator) must exist on the body, or e (a
skill) must be learned, before o can be developed.

On the target the KG is one ``KgTable`` record holding only the direct skill
edges (compressed rows: ``edge_start[i] .. edge_start[i+1]`` index ``edges``),
a topological order and the ``available`` bitset, so its memory grows linearly
with skills and edges. Everything else is computed from it on each query:

- ``query_pool``: the skill pool M_O, one pass in topological order: a skill is
  in the pool when the body has its sensors/actuators and each direct
  prerequisite is learned and itself in the pool; by induction that is "every
  transitive prerequisite learned and available" (Appendix A). A learned skill
  whose prerequisite regresses therefore leaves the pool until the prerequisite
  recovers (docs/paper-notes.md). O(n + E).
- ``query_pred``: pred(o), the transitive prerequisites, by a depth-first
  walk over the direct edges with the ``KgWork`` buffer (a visited bitset and
  a stack of n skill indices). O(|pred(o)| + its edges).

Skill sets are bitsets of ``words(n) = ceil(n / 32)`` uint32 words (``bitset.py``).
``KnowledgeGraph`` is the config-time view of the same graph (Python ints as
bitsets), used to write the record, validate configs and check the queries.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from . import bitset
from .errors import ConfigError
from .layout import UINT16, UINT32, Layout, Record

if TYPE_CHECKING:
    from .params import RobotConfig

__all__ = ["KnowledgeGraph", "validate", "POSE_SENSOR", "MOTOR", "MAX_SKILLS", "NO_SKILL",
           "kg_layout", "kg_work_layout", "query_pool", "query_pred"]

POSE_SENSOR = "pose"
MOTOR = "motor"
#: Skill indices are uint16 on the target and 0xFFFF means "no skill".
NO_SKILL = 0xFFFF
MAX_SKILLS = NO_SKILL
#: What each skill kind reads and drives (a kind needing a sensor type the skill
#: does not list is a config error; a body lacking it just empties the pool).
_NEEDS = {
    "atomic_linear": (POSE_SENSOR, 2), "atomic_angular": (POSE_SENSOR, 2),
    "move_linear": (POSE_SENSOR, 2), "move_angular": (POSE_SENSOR, 2), "sequence": (POSE_SENSOR, 2),
}
_BASE_KIND = {"move_linear": "atomic_linear", "move_angular": "atomic_angular"}


def kg_layout(n: int, n_edges: int) -> Layout:
    """The KG as the agent queries it (Agent region, startup)."""
    return Layout(f"KgTable{n}x{n_edges}", [
        ("available", UINT32, bitset.words(n)), ("edge_start", UINT32, n + 1),
        ("order", UINT16, max(n, 1)), ("edges", UINT16, max(n_edges, 1)),
    ])


def kg_work_layout(n: int) -> Layout:
    """The bounded work buffer of ``query_pred`` (Agent region, startup)."""
    return Layout(f"KgWork{n}", [("visited", UINT32, bitset.words(n)), ("stack", UINT16, max(n, 1))])


@dataclass(frozen=True)
class KnowledgeGraph:
    names: tuple[str, ...]  #: skill names, index = bit
    requires: tuple[tuple[int, ...], ...]  #: direct prerequisites of each skill, in config order
    order: tuple[int, ...]  #: a topological order: prerequisites first
    available: int  #: skills whose sensors and actuators the body has, bitset

    @classmethod
    def from_robot(cls, robot: "RobotConfig") -> "KnowledgeGraph":
        validate(robot)
        index = {s.name: i for i, s in enumerate(robot.skills)}
        requires = tuple(tuple(index[r] for r in s.requires) for s in robot.skills)
        body = set(robot.sas_sensors) | set(robot.sas_actuators)
        available = sum(
            1 << i for i, s in enumerate(robot.skills) if set(s.sensors) | set(s.actuators) <= body
        )
        return cls(tuple(index), requires, _topological(requires), available)

    @property
    def n(self) -> int:
        return len(self.names)

    @property
    def n_edges(self) -> int:
        return sum(len(r) for r in self.requires)

    @cached_property
    def direct(self) -> tuple[int, ...]:
        """Direct prerequisites per skill, bitset."""
        return tuple(sum(1 << j for j in r) for r in self.requires)

    @cached_property
    def pred(self) -> tuple[int, ...]:
        """pred(o) per skill, bitset (config time; the agent queries the record). O(n (n + E))."""
        return tuple(_reach(self.requires, i) for i in range(self.n))

    def pool(self, learned: int) -> int:
        """M_O for the set of learned skills (bitset): the reference of ``query_pool``. O(n + E)."""
        ok = 0
        for i in self.order:
            if self.available >> i & 1 and all(learned >> j & ok >> j & 1 for j in self.requires[i]):
                ok |= 1 << i
        return ok

    def members(self, mask: int) -> list[int]:
        return bitset.members(mask, self.n)

    def write(self, rec: Record) -> None:
        """Fill a ``kg_layout(n, n_edges)`` record."""
        bitset.store(rec, "available", self.available)
        at = 0
        for i, r in enumerate(self.requires):
            rec.set("edge_start", at, i)
            for j in r:
                rec.set("edges", j, at)
                at += 1
        rec.set("edge_start", at, self.n)
        for k, i in enumerate(self.order):
            rec.set("order", i, k)


def query_pool(kg: Record, n: int, learned: int) -> int:
    """M_O from the KG record for the learned set (bitset). O(n + E)."""
    available = bitset.load(kg, "available")
    start = kg.view("edge_start")
    edges = kg.view("edges")
    ok = 0
    for i in kg.view("order")[:n]:
        if available >> i & 1 and all(learned >> j & ok >> j & 1 for j in edges[start[i]:start[i + 1]]):
            ok |= 1 << i
    return ok


def query_pred(kg: Record, work: Record, i: int) -> list[int]:
    """pred(o_i) from the KG record, in the order the walk finds it. O(|pred| + its edges).

    The walk marks a skill in ``work.visited`` when it pushes it onto ``work.stack``, so
    each skill enters the stack once and its n entries always suffice, however many paths
    lead to a prerequisite (``MS`` requiring ``ML`` and ``AML`` both, ``ML`` requiring
    ``AML``). The visited bits are cleared again before it returns.
    """
    start = kg.view("edge_start")
    edges = kg.view("edges")
    visited = work.view("visited")
    stack = work.view("stack")
    found: list[int] = []
    top = 0
    row = edges[start[i]:start[i + 1]]
    while True:
        for k in row:  # the row's skills not yet marked: marked and pushed
            if not visited[k >> 5] >> (k & 31) & 1:
                visited[k >> 5] |= 1 << (k & 31)
                stack[top] = k
                top += 1
        if not top:
            break
        top -= 1
        j = stack[top]
        found.append(j)
        row = edges[start[j]:start[j + 1]]
    for j in found:
        visited[j >> 5] &= ~(1 << (j & 31)) & 0xFFFF_FFFF
    return found


def _reach(requires: tuple[tuple[int, ...], ...], i: int) -> int:
    seen, stack = 0, list(requires[i])
    while stack:
        j = stack.pop()
        if not seen >> j & 1:
            seen |= 1 << j
            stack.extend(requires[j])
    return seen


def _topological(requires: tuple[tuple[int, ...], ...]) -> tuple[int, ...]:
    """Prerequisites before the skills that need them; ties in config order (deterministic)."""
    done = [False] * len(requires)
    out: list[int] = []
    for root in range(len(requires)):
        stack = [(root, 0)]
        while stack:
            i, k = stack.pop()
            if done[i]:
                continue
            if k < len(requires[i]):
                stack.append((i, k + 1))
                if not done[requires[i][k]]:
                    stack.append((requires[i][k], 0))
            else:
                done[i] = True
                out.append(i)
    return tuple(out)


def validate(robot: "RobotConfig") -> None:
    """Refuse unknown entities, cycles and skills lacking the sensors their kind reads."""
    skills = {s.name: i for i, s in enumerate(robot.skills)}
    sensors = dict(robot.kg_sensors)
    actuators = dict(robot.kg_actuators)
    seen: dict[str, str] = {}
    for group, names in (("skills", skills), ("kg.sensors", sensors), ("kg.actuators", actuators)):
        for n in names:
            if n in seen:
                raise ConfigError(group, n, f"entity name is already used in {seen[n]}")
            seen[n] = group
    if len(skills) != len(robot.skills):
        raise ConfigError("skills", [s.name for s in robot.skills], "has duplicate skill names")
    for key, names, known in (("sas.sensors", robot.sas_sensors, sensors),
                              ("sas.actuators", robot.sas_actuators, actuators)):
        for n in names:
            if n not in known:
                raise ConfigError(key, n, "is not an entity of the KG")
    for i, s in enumerate(robot.skills):
        for field, names, known in (("requires", s.requires, skills), ("sensors", s.sensors, sensors),
                                    ("actuators", s.actuators, actuators)):
            for n in names:
                if n not in known:
                    raise ConfigError(f"skills[{i}].{field}", n, "edge to an unknown entity")
            if field == "requires" and s.name in names:
                raise ConfigError(f"skills[{i}].requires", s.name, "a skill cannot require itself")
        if s.kind not in _NEEDS:  # a written skill: its program was checked against its entities' types
            continue
        sensor_type, motors = _NEEDS[s.kind]
        # a skill observes its first sensor (RobotConfig.sensor_index) and a template commands its
        # first two actuators (templates.expand): those are the ones its kind needs
        if not s.sensors or sensors[s.sensors[0]] != sensor_type:
            raise ConfigError(f"skills[{i}].sensors", list(s.sensors),
                              f"kind {s.kind} observes its first sensor, which must be of type '{sensor_type}'")
        if (sum(actuators[n] == MOTOR for n in s.actuators) != motors
                or any(actuators[n] != MOTOR for n in s.actuators[:motors])):
            raise ConfigError(f"skills[{i}].actuators", list(s.actuators),
                              f"kind {s.kind} drives its first {motors} actuators, which must be its "
                              f"{motors} actuators of type '{MOTOR}'")
    _check_acyclic(robot, skills)
    requires = tuple(tuple(skills[r] for r in s.requires) for s in robot.skills)
    for i, s in enumerate(robot.skills):
        if s.kind in _BASE_KIND and robot.skills[skills[s.requires[0]]].kind != _BASE_KIND[s.kind]:
            raise ConfigError(f"skills[{i}].requires", s.requires[0],
                              f"the first prerequisite of a {s.kind} skill must be {_BASE_KIND[s.kind]}")
        pred = _reach(requires, i) if s.steps else 0
        for step in s.steps:
            if step == s.name:
                raise ConfigError(f"skills[{i}].steps", step, f"skill {s.name}: a sequence cannot contain itself")
            if step not in skills or not pred >> skills[step] & 1:
                raise ConfigError(f"skills[{i}].steps", step, "must be a prerequisite skill of the sequence")
            if s.kind in _NEEDS and robot.skills[skills[step]].kind not in _BASE_KIND:
                raise ConfigError(f"skills[{i}].steps", step, "a sequence step must be a move skill")
            if robot.skills[skills[step]].is_sequence:  # its A is composed of commands, one level deep
                raise ConfigError(f"skills[{i}].steps", step, f"skill {s.name}: a sequence step must be a "
                                                              f"skill with commands, not a sequence")
            own = robot.skills[skills[step]].sensors
            if tuple(own[:1]) != tuple(s.sensors[:1]):  # assessed on the sequence's readings
                raise ConfigError(f"skills[{i}].steps", step, f"skill {s.name}: step {step} observes "
                                                              f"{', '.join(own) or 'nothing'}, the sequence "
                                                              f"{', '.join(s.sensors[:1]) or 'nothing'}; a "
                                                              f"sequence's steps observe its sensor")


def _check_acyclic(robot: "RobotConfig", skills: dict[str, int]) -> None:
    """Refuse a cycle, naming it. Iterative depth-first search: O(n + E), any depth."""
    WHITE, GREY, BLACK = 0, 1, 2
    colour = [WHITE] * len(robot.skills)
    for root in range(len(robot.skills)):
        if colour[root] != WHITE:
            continue
        colour[root] = GREY
        path, stack = [root], [iter(robot.skills[root].requires)]
        while stack:
            r = next(stack[-1], None)
            if r is None:
                colour[path.pop()] = BLACK
                stack.pop()
                continue
            j = skills[r]
            if colour[j] == GREY:
                names = [robot.skills[k].name for k in path[path.index(j):]] + [r]
                raise ConfigError(f"skills[{path[-1]}].requires", r, f"closes a cycle {' -> '.join(names)}")
            if colour[j] == WHITE:
                colour[j] = GREY
                path.append(j)
                stack.append(iter(robot.skills[j].requires))
