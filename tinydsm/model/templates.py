"""The paper's five skill kinds (Sec. IV-C) as templates of the skill language (program.py).

``kind = "atomic_linear"`` and the others expand here to the program a user could write
(examples/millirobot-written.toml writes them out):

- ATOMIC MOVE [LINEAR]: learns f1, f2 at constant tau;
  t = (max(dx, min_distance), 0, 0), r = (t0, t0 >> 2, psi_range), o = (dx, dy, dpsi);
- ATOMIC MOVE [ANGULAR]: learns f1, f2; t = (0, 0, max(dpsi, min_angle)),
  r = (xy_range, xy_range, t2), o = (dx, dy, dpsi);
- MOVE [LINEAR] / [ANGULAR]: learns tau with the base skill's forces;
  t = (d), r = (d >> 1), o = (dx) or (dpsi);
- SEQUENCE (o_MS): no commands of its own; t = (0, 0), r = (range, range), o = (|dx|, |dy|).
"""

from __future__ import annotations

from typing import Any

from .program import BASE, CONST, MOTION_OBSERVATION, PARAM, Param, SkillProgram
from .sas import FORCE_MAX

__all__ = ["expand", "TEMPLATES"]

TEMPLATES = ("atomic_linear", "atomic_angular", "move_linear", "move_angular", "sequence")

_DX, _DY, _DPSI = (("obs", i) for i in range(3))
_ZERO = ("const", 0)


def _c(v: int) -> tuple:
    return ("const", v)


def expand(spec: Any) -> SkillProgram:
    """The program of a SkillSpec of one of the TEMPLATES kinds, from its fields. O(1)."""
    kind = spec.kind
    motion = dict(sensor="pose", observation=MOTION_OBSERVATION)
    motors = tuple(spec.actuators[:2])  # the two motors a kind's action drives, in its order
    if kind.startswith("atomic"):
        forces = (Param("f1", -FORCE_MAX, FORCE_MAX), Param("f2", -FORCE_MAX, FORCE_MAX))
        commands = (((PARAM, 0), (CONST, spec.tau_ms)), ((PARAM, 1), (CONST, spec.tau_ms)))
        if kind == "atomic_linear":
            t = (("max", _DX, _c(spec.min_distance)), _ZERO, _ZERO)
            r = (("t", 0), ("shr", ("t", 0), 2), _c(spec.psi_range))
        else:
            t = (_ZERO, _ZERO, ("max", _DPSI, _c(spec.min_angle)))
            r = (_c(spec.xy_range), _c(spec.xy_range), ("t", 2))
        return SkillProgram(**motion, params=forces, commands=commands, actuators=motors, t=t, r=r,
                            o=(_DX, _DY, _DPSI))
    if kind.startswith("move"):
        d, obs = (spec.distance, _DX) if kind == "move_linear" else (spec.angle, _DPSI)
        commands = (((BASE, 0), (PARAM, 0)), ((BASE, 1), (PARAM, 0)))
        return SkillProgram(**motion, params=(Param("tau", spec.tau_min_ms, spec.tau_max_ms),),
                            commands=commands, actuators=motors, base=spec.requires[0] if spec.requires else None,
                            t=(_c(d),), r=(("shr", _c(d), 1),), o=(obs,))
    if kind == "sequence":
        rng = _c(spec.range_mm)
        return SkillProgram(**motion, t=(_ZERO, _ZERO), r=(rng, rng), o=(("abs", _DX), ("abs", _DY)))
    raise ValueError(f"skill {spec.name}: no template for kind {kind!r}")
