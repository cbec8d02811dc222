"""A skill written in the skill language (tinydsm/model/program.py): its TOML table validated.

A ``[[skills]]`` table without ``kind`` is written out::

    [[skills]]
    name = "AML"
    sensors = ["pose"]                         # the one sensor it observes (its type's reasoner)
    actuators = ["m1", "m2"]
    learn = { f1 = [-1.0, 1.0], f2 = [-1.0, 1.0] }     # learned parameters, with their ranges
    constants = { min_distance = 20.0 }                # names for the fitness, Q16.16
    command = { m1 = { force = "f1", tau_ms = 500 }, m2 = { force = "f2", tau_ms = 500 } }
    fitness = { t = ["max(dx, min_distance)", 0, 0], r = ["t0", "t0 >> 2", 10], o = ["dx", "dy", "dpsi"] }

A command field is a number (a constant in the field's format), a learned parameter's name,
or ``SKILL.param``, a parameter of a required skill written before this one (as ML reuses
AML's forces). A sequence gives ``steps`` (and ``repeat``, ``monitor_steps``) and no command.
Every fitness expression is bounded over the observation's domain at load (expr.check).
Every error names the key and the skill.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

from tinydsm.model import expr
from tinydsm.model.errors import ConfigError
from tinydsm.model.fixed import Q16_MAX, Q16_ONE, q16_from_float
from tinydsm.model.params import WRITTEN, SkillSpec
from tinydsm.model.program import BASE, CONST, PARAM, Param, SkillProgram, check_program
from tinydsm.model.sas_types import ActuatorType, Field, SensorType

__all__ = ["parse_written", "WRITTEN_KEYS"]

#: The keys of a written skill besides the common ones (name, requires, sensors, actuators,
#: f_threshold, learner).
WRITTEN_KEYS = ("learn", "constants", "command", "fitness", "steps", "repeat", "monitor_steps")


def _value(where: str, raw: Any, f: Field) -> int:
    """A number in the field's format: Q16.16 of the unit, or a whole number."""
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise ConfigError(where, raw, "must be a number")
    if f.format == "int":
        if not float(raw).is_integer():
            raise ConfigError(where, raw, "must be a whole number")
        v = int(raw)
    else:
        if not abs(raw) < 32768:
            raise ConfigError(where, raw, "must lie within Q16.16 (-32768, 32768)")
        v = q16_from_float(float(raw))
    return v


def _shown(f: Field, v: int) -> str:
    return f"{v / Q16_ONE:g}" if f.format == "q16" else str(v)


def _learned(t: Any, name: str, fields_of: dict[str, list[Field]], where: str) -> tuple[Param, ...]:
    raw = t.get("learn", {}, (dict,))
    params = []
    for k, rng in raw.items():
        key = f"{where}.learn.{k}"
        if k not in fields_of:
            raise ConfigError(key, rng, f"skill {name}: a learned parameter no command field uses")
        if not isinstance(rng, list) or len(rng) != 2:
            raise ConfigError(key, rng, f"skill {name}: must be its range [lo, hi]")
        fs = fields_of[k]
        if len({f.format for f in fs}) > 1:
            raise ConfigError(key, rng, f"skill {name}: the fields it sets have different formats")
        lo, hi = (_value(f"{key}[{j}]", v, fs[0]) for j, v in enumerate(rng))
        if lo > hi:
            raise ConfigError(key, rng, f"skill {name}: must have lo <= hi")
        if hi - lo > Q16_MAX:  # the learners' step widths take hi - lo as an int32 (proposal.half_width)
            raise ConfigError(key, rng, f"skill {name}: must span at most {_shown(fs[0], Q16_MAX)} (an int32)")
        for f in fs:
            if lo < f.lo or hi > f.hi:
                raise ConfigError(key, rng, f"skill {name}: must lie in the {f.name} range "
                                            f"[{_shown(f, f.lo)}, {_shown(f, f.hi)}]")
        params.append(Param(k, lo, hi))
    return tuple(params)


def _param_format(spec: SkillSpec, index: int, actuators: Mapping[str, str],
                  atypes: Mapping[str, ActuatorType]) -> str | None:
    """The format of the fields the ``index``-th learned parameter of ``spec`` sets (one format:
    _learned refuses two), or None if none of its actuators' types is declared."""
    for act, row in zip(spec.program.actuators, spec.program.commands):
        at = atypes.get(actuators.get(act, ""))
        for (kind, v), f in zip(row, at.command if at is not None else ()):
            if kind == PARAM and v == index:
                return f.format
    return None


def _commands(t: Any, name: str, where: str, actuators: Mapping[str, str], atypes: Mapping[str, ActuatorType],
              skill_actuators: tuple[str, ...], earlier: Mapping[str, SkillSpec], requires: tuple[str, ...]):
    """The command table: per actuator, per field of its type, the raw source; the base skill."""
    raw = t.get("command", {}, (dict,))
    out: list[tuple[str, list[tuple[str, Any, Field]]]] = []
    fields_of: dict[str, list[Field]] = {}
    base: str | None = None
    for act, row in raw.items():
        key = f"{where}.command.{act}"
        if act not in skill_actuators:
            raise ConfigError(key, None, f"skill {name}: is not one of its actuators "
                                         f"({', '.join(skill_actuators) or 'none'})")
        type_name = actuators[act]
        at = atypes.get(type_name)
        if at is None:
            raise ConfigError(key, None, f"skill {name}: actuator type {type_name!r} is not declared "
                                         f"(types: {', '.join(atypes)})")
        if not isinstance(row, Mapping):
            raise ConfigError(key, row, f"skill {name}: must be a table of {', '.join(f.name for f in at.command)}")
        for k in row:
            if at.field(k) is None:
                raise ConfigError(f"{key}.{k}", row[k], f"skill {name}: is not a command field of type "
                                                        f"{type_name} ({', '.join(f.name for f in at.command)})")
        srcs = []
        for f in at.command:
            fkey = f"{key}.{f.name}"
            if f.name not in row:
                raise ConfigError(fkey, None, f"skill {name}: is required (a number, a learned parameter "
                                              f"or SKILL.param)")
            v = row[f.name]
            if isinstance(v, str) and "." in v:
                skill, _, param = v.partition(".")
                if not skill or not param:  # ".", "LB." or ".duty": the line would name nothing
                    raise ConfigError(fkey, v, f"skill {name}: SKILL.param names both a skill written before "
                                               f"this one and a parameter it learns (as ML's force = 'AML.f1')")
                if skill not in earlier:
                    raise ConfigError(fkey, v, f"skill {name}: {skill} is no skill written before this one")
                if skill not in requires:
                    raise ConfigError(fkey, v, f"skill {name}: {skill} must be one of its requires")
                if base not in (None, skill):
                    raise ConfigError(fkey, v, f"skill {name}: reuses the parameters of one skill only ({base})")
                names = [p.name for p in earlier[skill].program.params]
                if param not in names:
                    raise ConfigError(fkey, v, f"skill {name}: {skill} learns no {param!r} "
                                               f"({', '.join(names) or 'nothing'})")
                bp = earlier[skill].program.params[names.index(param)]
                fmt = _param_format(earlier[skill], names.index(param), actuators, atypes)
                if fmt not in (None, f.format):  # a tau in ms is no Q16.16 duty, nor the other way
                    raise ConfigError(fkey, v, f"skill {name}: {v} is learned in format {fmt}, the {f.name} "
                                               f"field's format is {f.format}")
                if bp.lo < f.lo or bp.hi > f.hi:
                    raise ConfigError(fkey, v, f"skill {name}: {v}'s range leaves the {f.name} range")
                base = skill
                srcs.append((BASE, names.index(param), f))
            elif isinstance(v, str):
                fields_of.setdefault(v, []).append(f)
                srcs.append((PARAM, v, f))
            else:
                c = _value(fkey, v, f)
                if not f.lo <= c <= f.hi:
                    raise ConfigError(fkey, v, f"skill {name}: must be in [{_shown(f, f.lo)}, {_shown(f, f.hi)}]")
                srcs.append((CONST, c, f))
        out.append((act, srcs))
    return out, fields_of, base


def parse_written(t: Any, where: str, common: dict[str, Any], sensors: Mapping[str, str],
                  actuators: Mapping[str, str], types: tuple[dict[str, SensorType], dict[str, ActuatorType]],
                  earlier: Mapping[str, SkillSpec], default_learner: str, learner_kinds: tuple[str, ...]) -> SkillSpec:
    """The SkillSpec of the written skill table ``t`` (a config Table, tinydsm.config.tables) at ``where``.

    ``common`` holds the fields every skill has (name, requires, sensors, actuators,
    f_threshold); ``earlier`` the skills before it. Raises ConfigError naming the key.
    """
    name = common["name"]
    stypes, atypes = types
    if len(common["sensors"]) != 1:
        raise ConfigError(f"{where}.sensors", list(common["sensors"]),
                          f"skill {name}: a written skill observes exactly one sensor")
    sensor = common["sensors"][0]
    if sensor not in sensors:
        raise ConfigError(f"{where}.sensors", sensor, "edge to an unknown entity")
    st = stypes.get(sensors[sensor])
    if st is None:
        raise ConfigError(f"{where}.sensors", sensor, f"skill {name}: sensor type {sensors[sensor]!r} is not "
                                                      f"declared (types: {', '.join(stypes)})")
    for a in common["actuators"]:
        if a not in actuators:
            raise ConfigError(f"{where}.actuators", a, "edge to an unknown entity")
    steps = t.names("steps", (), unique=False)  # a step may recur (SOS's pulses)
    if steps:
        for k in ("command", "learn"):
            if k in t.data:
                raise ConfigError(f"{where}.{k}", t.data[k], f"skill {name}: a sequence's A is its steps'")
        if name in steps:
            raise ConfigError(f"{where}.steps", name, f"skill {name}: a sequence cannot contain itself")
        repeat = t.integer("repeat", 1, positive=True, hi=64)
        monitor = t.get("monitor_steps", True, (bool,))
        cmds, fields_of, base = [], {}, None
    else:
        for k in ("repeat", "monitor_steps"):
            if k in t.data:
                raise ConfigError(f"{where}.{k}", t.data[k], f"skill {name}: applies to a sequence (steps) only")
        repeat, monitor = 1, True
        cmds, fields_of, base = _commands(t, name, where, actuators, atypes, tuple(common["actuators"]), earlier,
                                          tuple(common["requires"]))
        own = list(common["actuators"])
        if not own or sorted(a for a, _ in cmds) != sorted(own):
            raise ConfigError(f"{where}.command", sorted(a for a, _ in cmds),
                              f"skill {name}: an action commands every one of the skill's actuators together "
                              f"(its actuators: {', '.join(own) or 'none'})")
    params = () if steps else _learned(t, name, fields_of, where)
    pnames = [p.name for p in params]
    for act, srcs in cmds:
        for kind, v, f in srcs:
            if kind == PARAM and v not in pnames:
                raise ConfigError(f"{where}.command.{act}.{f.name}", v, f"skill {name}: the learned parameter "
                                                                        f"{v!r} has no range in learn")
    order = {a: i for i, a in enumerate(common["actuators"])}
    rows = sorted(cmds, key=lambda c: order[c[0]])
    commands = tuple(tuple((k, pnames.index(v) if k == PARAM else v) for k, v, _ in srcs) for _, srcs in rows)
    observation = tuple(f.name for f in st.observation())
    names: dict[str, expr.Expr] = {n: ("obs", i) for i, n in enumerate(observation)}
    for k, v in t.get("constants", {}, (dict,)).items():
        key = f"{where}.constants.{k}"
        if k in names or k in ("min", "max", "abs") or (k[:1] == "t" and k[1:].isdigit()):
            raise ConfigError(key, v, f"skill {name}: the name is taken (an observation, a function or a target)")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not abs(v) < 32768:
            raise ConfigError(key, v, f"skill {name}: must be a number within Q16.16")
        names[k] = ("const", q16_from_float(float(v)))
    try:
        program = _fitness(t, where, names, SkillProgram(sensor=st.name, observation=observation, params=params,
                                                         commands=commands, actuators=tuple(a for a, _ in rows),
                                                         base=base), st)
    except ConfigError as e:  # the line names the skill, as every error of a written skill does
        raise ConfigError(e.key, e.value, e.problem if e.problem.startswith("skill ") else
                          f"skill {name}: {e.problem}") from None
    learner = t.get("learner", "auto" if params else "none", (str,))
    if learner == "auto":
        learner = default_learner
    if learner not in (learner_kinds if params else ("none",)):
        allowed = ", ".join(learner_kinds) + ", auto" if params else "none (it learns no parameter)"
        raise ConfigError(f"{where}.learner", learner, f"skill {name}: choose {allowed}")
    t.done()
    return SkillSpec(name=name, kind=WRITTEN, requires=common["requires"], sensors=common["sensors"],
                     actuators=common["actuators"], f_threshold=common["f_threshold"], learner=learner,
                     steps=steps, repeat=repeat, monitor_steps=monitor, program=program)


def _fitness(t: Any, where: str, names: dict[str, expr.Expr], program: SkillProgram, st: SensorType) -> SkillProgram:
    """``program`` with the fitness table's t, r, o parsed and bounded over the sensor's domain."""
    fit = t.table("fitness")
    vectors: dict[str, list[str]] = {}
    for v in ("t", "r", "o"):
        raw = fit.get(v, ..., (list,))
        vectors[v] = [x if isinstance(x, str) else expr.number_text(x, f"{where}.fitness.{v}[{i}]")
                      for i, x in enumerate(raw)]
    fit.done()
    n = len(vectors["t"])
    t_names = {**names, **{f"t{i}": ("t", i) for i in range(n)}}
    parsed = {v: tuple(expr.parse(x, names if v == "t" else t_names, f"{where}.fitness.{v}[{i}]")
                       for i, x in enumerate(vectors[v])) for v in vectors}
    program = dataclasses.replace(program, t=parsed["t"], r=parsed["r"], o=parsed["o"])
    check_program(program, [(f.lo, f.hi) for f in st.observation()], where, vectors)
    return program
