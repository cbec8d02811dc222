"""Robots with many skills: copies of one skill of a config, so capacity claims can be run.

``with_copies(robot, template, k)`` is the robot with ``k`` more skills like
``template`` (same kind, prerequisites, sensors and actuators; new names), as
the budget's capacity search counts them. ``scaled_toml`` writes the same
robot as a config file, for ``tinydsm scale``: the copies of a linear move are
spread over 20-100 mm, so that each is a distinct skill to learn on the shared
atomic skill. Its text is at most the loader's MAX_CONFIG_BYTES (some 4,900 instances
of ML, nearly twice the built-in robot's capacity), so every config it writes loads.
"""

from __future__ import annotations

import dataclasses
import tomllib

from tinydsm.config.naming import c_identifier, check_name
from tinydsm.config.tables import MAX_CONFIG_BYTES, toml_key, toml_value
from tinydsm.model.errors import ConfigError, UsageError
from tinydsm.model.fixed import Q16_ONE, q16_to_float
from tinydsm.model.kg import MAX_SKILLS
from tinydsm.model.params import PERSIST_MAX_SECTORS, RobotConfig, SkillSpec
from tinydsm.model.persist import min_sectors

__all__ = ["with_copies", "copies", "copy_name", "copy_names", "scaled_toml", "copy_distance_mm", "with_store"]


def copy_name(template: str, i: int) -> str:
    """The name ``template_i``: copy ``i`` (1-based) of skill ``template``, when the robot has
    no skill of that name already (copy_names)."""
    return f"{template}_{i}"


def copy_names(robot: RobotConfig, template: str, k: int) -> list[str]:
    """The names of ``k`` copies of skill ``template``: ``template_1``, ``template_2``, ...,
    each one whose C identifier a skill of the robot has already skipped (a config with ``ML``
    and ``ML_1``, or ``ML-1``, gets ``ML_2`` first), so generate takes the copies too. O(n + k)."""
    taken = {c_identifier("skills", s.name) for s in robot.skills}
    ident = c_identifier("skills", template)  # a copy's identifier is the template's, then _i
    names: list[str] = []
    i = 0
    while len(names) < k:
        i += 1
        if copy_name(ident, i) not in taken:
            names.append(copy_name(template, i))
    return names


def copy_distance_mm(i: int) -> int:
    """The move of copy ``i`` of a linear move: 20, 21, ..., 100, 20, ... mm."""
    return 20 + (i - 1) % 81


def _copy(spec: SkillSpec, i: int, name: str) -> SkillSpec:
    changes: dict = {"name": name}
    if spec.kind == "move_linear":
        changes["distance"] = copy_distance_mm(i) * Q16_ONE
    return dataclasses.replace(spec, **changes)


def with_copies(robot: RobotConfig, template: str, k: int) -> RobotConfig:
    """``robot`` with ``k`` copies of skill ``template`` appended. O(n + k)."""
    return dataclasses.replace(robot, skills=robot.skills + copies(robot, template, k))


def copies(robot: RobotConfig, template: str, k: int) -> tuple[SkillSpec, ...]:
    """The ``k`` skills with_copies appends. The first j of them are the ``j`` copies, so a
    search over many k (plan.capacity) makes them once, not once per plan. O(n + k)."""
    spec = robot.skill(template)
    return tuple(_copy(spec, i, name) for i, name in enumerate(copy_names(robot, template, k), 1))


#: The config keys of each kind a copy writes: (key, SkillSpec field, Q16.16 or plain integer).
_KEYS = {
    "atomic_linear": (("tau_ms", "tau_ms", False), ("min_distance_mm", "min_distance", True),
                      ("psi_range_deg", "psi_range", True)),
    "atomic_angular": (("tau_ms", "tau_ms", False), ("min_angle_deg", "min_angle", True),
                       ("xy_range_mm", "xy_range", True)),
    "move_linear": (("distance_mm", "distance", True), ("tau_min_ms", "tau_min_ms", False),
                    ("tau_max_ms", "tau_max_ms", False)),
    "move_angular": (("angle_deg", "angle", True), ("tau_min_ms", "tau_min_ms", False),
                     ("tau_max_ms", "tau_max_ms", False)),
    "sequence": (("steps", "steps", False), ("repeat", "repeat", False), ("range_mm", "range_mm", True),
                 ("monitor_steps", "monitor_steps", False)),
}


def _extendable(base_text: str) -> str:
    """``base_text`` (without its trailing newlines) when ``[[skills]]`` tables can be appended to
    it; else the same config written again with its skills as such tables. A config may give its
    skills as one inline array (``skills = [{ ... }, ...]``), which TOML does not let a later
    ``[[skills]]`` extend; it is then written whole, each other key inline, its comments lost. O(text)."""
    text = base_text.rstrip("\n")
    try:
        tomllib.loads(text + '\n\n[[skills]]\nname = "probe"\n')
        return text
    except tomllib.TOMLDecodeError:
        pass
    doc = tomllib.loads(base_text)
    lines = [f"{toml_key(k)} = {toml_value(v)}" for k, v in doc.items() if k != "skills"]
    for table in doc["skills"]:
        lines += ["", "[[skills]]"] + [f"{toml_key(k)} = {toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines)


def with_store(text: str, robot: RobotConfig, image_bytes: int, *, own: bool) -> str:
    """``text`` (the config of ``robot``) with a ``[persist]`` table of the sectors two snapshots
    of the image need (persist.min_sectors) when its store cannot hold them and the config
    gives no ``[persist]`` of its own (``own``: the user set it, and it stays): so budget and
    generate take what scale writes. The store stays at the flash's end. O(1)."""
    need = min_sectors(image_bytes)
    if own or need <= robot.persist.sectors or need > PERSIST_MAX_SECTORS:
        return text
    return text + (f"\n[persist]  # two snapshots of the {image_bytes:,} B image (docs/persistence.md)\n"
                   f"sectors = {need}\n")


def scaled_toml(base_text: str, robot: RobotConfig, template: str, instances: int) -> str:
    """The config text of ``robot`` (parsed from ``base_text``) with ``instances`` skills of
    the template's kind in all: the template itself and ``instances - 1`` copies. O(text).

    Raises UsageError (``--skills``) for fewer than 1 instance, more skills than the
    representation holds (MAX_SKILLS), or a text the loader would refuse: larger than
    config.MAX_CONFIG_BYTES (the error says how many instances fit); (``--template``) for a
    template whose copies' names break the naming rule (too long, or reserved: ``a_`` gives ``a__1``).
    """
    if instances < 1:
        raise UsageError("--skills", instances, "must be at least 1 (the template itself)")
    total = len(robot.skills) + instances - 1
    if total > MAX_SKILLS:
        raise UsageError("--skills", instances, f"gives {total:,} skills; skill indices are uint16, "
                                                f"so at most {MAX_SKILLS:,}")
    spec = robot.skill(template)
    if spec.kind == "written":  # its own table of the config, under a new name
        table = next(t for t in tomllib.loads(base_text)["skills"] if t.get("name") == template)
    elif spec.kind not in _KEYS:
        raise UsageError("--template", template, f"a {spec.kind} skill cannot be copied; "
                                                 f"choose an atomic, move, sequence or written skill")
    names = copy_names(robot, template, instances - 1)
    for name in names[:1] + [max(names, key=len)] if names else []:  # the naming rule, as the loader applies it
        try:
            check_name("--template", name)
        except ConfigError as exc:
            raise UsageError("--template", template, f"its copy {name} {exc.problem}: rename the template") from None
    head = _extendable(base_text) + f"\n\n# {instances - 1} copies of {template}, written by tinydsm scale\n"
    blocks = [head]
    size = len(head.encode())
    for i, name in enumerate(names, 1):
        c = _copy(spec, i, name)
        if spec.kind == "written":  # the config's own table of it, renamed
            items = [(k, c.name if k == "name" else v) for k, v in table.items()]
        else:  # Q16.16 fields as floats: they print exactly, Q16.16 values being dyadic
            items = [("name", c.name), ("kind", c.kind), ("requires", c.requires), ("sensors", c.sensors),
                     ("actuators", c.actuators), ("learner", c.learner), ("f_threshold", q16_to_float(c.f_threshold))]
            items += [(key, q16_to_float(getattr(c, name)) if q16 else getattr(c, name)) for key, name, q16 in _KEYS[c.kind]]
        block = "\n".join(["", "[[skills]]"] + [f"{toml_key(k)} = {toml_value(v)}" for k, v in items]) + "\n"
        size += len(block.encode())
        if size > MAX_CONFIG_BYTES:  # the loader's own limit: what is written can be read
            raise UsageError("--skills", instances, f"gives a config larger than {MAX_CONFIG_BYTES >> 20} MiB, the most "
                                                    f"a config may be; at most {i:,} instances of {template} fit")
        blocks.append(block)
    return "".join(blocks)
