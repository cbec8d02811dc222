"""Knowledge graph K = {E, U, P, tau} (Sec. III-B): a DAG of skill, sensor and actuator entities.

An edge o -> e means: e (a sensor/actuator) must exist on the body, or e (a
skill) must be learned, before o can be developed. Skill sets are uint32
bitmasks indexed by skill order, as on the target.

- ``pred(o)``: the transitive prerequisites of o (Appendix A).
- ``pool(learned)``: the skill pool M_O — skills whose sensors/actuators exist
  and whose every transitive prerequisite is learned (and itself available).
  A learned skill whose prerequisite regresses therefore leaves the pool until
  the prerequisite recovers (docs/paper-notes.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from .errors import ConfigError

if TYPE_CHECKING:
    from .config import RobotConfig

__all__ = ["KnowledgeGraph", "validate", "POSE_SENSOR", "MOTOR"]

POSE_SENSOR = "pose"
MOTOR = "motor"
#: What each skill kind reads and drives (a kind needing a sensor type the skill
#: does not list is a config error; a body lacking it just empties the pool).
_NEEDS = {
    "atomic_linear": (POSE_SENSOR, 2), "atomic_angular": (POSE_SENSOR, 2),
    "move_linear": (POSE_SENSOR, 2), "move_angular": (POSE_SENSOR, 2), "sequence": (POSE_SENSOR, 2),
}
_BASE_KIND = {"move_linear": "atomic_linear", "move_angular": "atomic_angular"}


@dataclass(frozen=True)
class KnowledgeGraph:
    names: tuple[str, ...]  #: skill names, index = bit
    pred: tuple[int, ...]  #: pred(o) per skill, bitmask
    direct: tuple[int, ...]  #: direct prerequisites per skill, bitmask
    available: int  #: skills whose sensors and actuators the body has, bitmask

    @classmethod
    def from_robot(cls, robot: "RobotConfig") -> "KnowledgeGraph":
        validate(robot)
        index = {s.name: i for i, s in enumerate(robot.skills)}
        direct = [sum(1 << index[r] for r in s.requires) for s in robot.skills]
        body = set(robot.sas_sensors) | set(robot.sas_actuators)
        available = sum(
            1 << i for i, s in enumerate(robot.skills) if set(s.sensors) | set(s.actuators) <= body
        )
        return cls(tuple(index), tuple(_closure(direct)), tuple(direct), available)

    @property
    def n(self) -> int:
        return len(self.names)

    def pool(self, learned: int) -> int:
        """M_O for the set of learned skills (bitmask). O(n)."""
        out = 0
        for i, p in enumerate(self.pred):
            bit = 1 << i
            if self.available & bit and p & ~(learned & self.available) == 0:
                out |= bit
        return out

    def members(self, mask: int) -> list[int]:
        return [i for i in range(self.n) if mask >> i & 1]


def _closure(direct: list[int]) -> list[int]:
    """Transitive closure of the prerequisite relation (the graph is acyclic)."""
    pred = list(direct)
    changed = True
    while changed:
        changed = False
        for i, p in enumerate(pred):
            grown = p
            for j in range(len(pred)):
                if p >> j & 1:
                    grown |= pred[j]
            if grown != p:
                pred[i], changed = grown, True
    return pred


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
        sensor_type, motors = _NEEDS[s.kind]
        if not any(sensors[n] == sensor_type for n in s.sensors):
            raise ConfigError(f"skills[{i}].sensors", list(s.sensors),
                              f"kind {s.kind} needs a sensor of type '{sensor_type}'")
        if sum(actuators[n] == MOTOR for n in s.actuators) != motors:
            raise ConfigError(f"skills[{i}].actuators", list(s.actuators),
                              f"kind {s.kind} drives exactly {motors} actuators of type '{MOTOR}'")
    _check_acyclic(robot, skills)
    direct = [sum(1 << skills[r] for r in s.requires) for s in robot.skills]
    pred = _closure(direct)
    for i, s in enumerate(robot.skills):
        if s.kind in _BASE_KIND and robot.skills[skills[s.requires[0]]].kind != _BASE_KIND[s.kind]:
            raise ConfigError(f"skills[{i}].requires", s.requires[0],
                              f"the first prerequisite of a {s.kind} skill must be {_BASE_KIND[s.kind]}")
        for step in s.steps:
            if step not in skills or not pred[i] >> skills[step] & 1:
                raise ConfigError(f"skills[{i}].steps", step, "must be a prerequisite skill of the sequence")
            if robot.skills[skills[step]].kind not in _BASE_KIND:
                raise ConfigError(f"skills[{i}].steps", step, "a sequence step must be a move skill")


def _check_acyclic(robot: "RobotConfig", skills: dict[str, int]) -> None:
    WHITE, GREY, BLACK = 0, 1, 2
    colour = [WHITE] * len(robot.skills)
    path: list[str] = []

    def visit(i: int) -> None:
        colour[i] = GREY
        path.append(robot.skills[i].name)
        for r in robot.skills[i].requires:
            j = skills[r]
            if colour[j] == GREY:
                cycle = path[path.index(r):] + [r]
                raise ConfigError(f"skills[{i}].requires", r, f"closes a cycle {' -> '.join(cycle)}")
            if colour[j] == WHITE:
                visit(j)
        path.pop()
        colour[i] = BLACK

    for i in range(len(robot.skills)):
        if colour[i] == WHITE:
            visit(i)
