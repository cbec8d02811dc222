"""The skill kinds of Sec. IV-C: their action sequence A and fitness vectors (t, r, o).

A skill o = (specification D_S = (T, F), learning routine, state X = (A, f)).
Its state is a ``SkillState`` record; the learned parameters are the part of A
the learner may change:

- atomic_linear / atomic_angular: (f1, f2), Q16.16 forces, at constant tau;
- move_linear / move_angular: (tau,) in ms, with the base atomic skill's forces;
- sequence: none; A is the fixed list of step skills (o_MS).
"""

from __future__ import annotations

import functools

from typing import Sequence

from .layout import INT32, UINT8, UINT16, UINT32, Layout
from .params import SKILL_KINDS, SkillSpec
from .reasoner import Motion
from .sas import FORCE_MAX, Action, MotorCommand

__all__ = [
    "n_params", "n_observations", "param_ranges", "skill_state_layout", "fitness_layout",
    "sequence_layout", "actions", "fitness_vectors", "FLAG_LEARNER_LIVE",
]

#: SkillState.flags bit: the learner's records are held (resource balancing).
FLAG_LEARNER_LIVE = 1

_N_OBS = {"atomic_linear": 3, "atomic_angular": 3, "move_linear": 1, "move_angular": 1, "sequence": 2}


def n_params(spec: SkillSpec) -> int:
    return SKILL_KINDS[spec.kind]


def n_observations(spec: SkillSpec) -> int:
    return _N_OBS[spec.kind]


def param_ranges(spec: SkillSpec) -> list[tuple[int, int]]:
    """Inclusive range of each learned parameter: forces in Q16.16, tau in ms."""
    if spec.kind.startswith("atomic"):
        return [(-FORCE_MAX, FORCE_MAX)] * 2
    if spec.kind.startswith("move"):
        return [(spec.tau_min_ms, spec.tau_max_ms)]
    return []


@functools.cache  # a Layout is immutable: every skill of this shape shares one
def skill_state_layout(k: int, history: bool = False) -> Layout:
    """X = (A, f): fitness, the k learned parameters of A, counters (Skills region).

    ``history``: with the mastery rule m of n (``[assessment]``, n > 1) the record also holds
    the last n assessments at f_thr, one bit each (tinydsm/model/assessment.py): ``SkillStateH{k}``.
    """
    fields = [("fitness", INT32), ("params", INT32, max(k, 1)), ("executions", UINT32)]
    if history:
        fields.append(("history", UINT32))
    return Layout(f"SkillState{'H' if history else ''}{k}", [*fields, ("id", UINT16), ("flags", UINT8)])


@functools.cache  # a Layout is immutable: every skill of this shape shares one
def fitness_layout(n: int) -> Layout:
    """The fitness vectors t, r, o of the last evaluation (Skills region)."""
    return Layout(f"FitnessVectors{n}", [("t", INT32, n), ("r", INT32, n), ("o", INT32, n)])


@functools.cache  # a Layout is immutable: every skill of this shape shares one
def sequence_layout(n_steps: int) -> Layout:
    """A of a sequence skill: the step skills' indices (Skills region)."""
    return Layout(f"SequenceSteps{n_steps}", [("step", UINT16, n_steps), ("repeat", UINT8)])


def _commands(f1: int, f2: int, tau: int) -> Action:
    return (MotorCommand(f1, tau), MotorCommand(f2, tau))


def actions(spec: SkillSpec, params: Sequence[int], base_params: Sequence[int] = ()) -> list[Action]:
    """A of an atomic or move skill: both motors started together, for tau.

    A sequence's A is its step skills' A in turn (the agent composes it).
    """
    if spec.kind.startswith("atomic"):
        return [_commands(params[0], params[1], spec.tau_ms)]
    if spec.kind.startswith("move"):
        return [_commands(base_params[0], base_params[1], params[0])]
    raise ValueError(f"skill {spec.name}: a {spec.kind} skill's A is composed by the agent")


def fitness_vectors(spec: SkillSpec, m: Motion) -> tuple[list[int], list[int], list[int]]:
    """(t, r, o) of one execution's motion, exactly as Sec. IV-C specifies each skill."""
    if spec.kind == "atomic_linear":
        t0 = max(m.dx, spec.min_distance)
        return [t0, 0, 0], [t0, t0 >> 2, spec.psi_range], [m.dx, m.dy, m.dpsi]
    if spec.kind == "atomic_angular":
        t2 = max(m.dpsi, spec.min_angle)
        return [0, 0, t2], [spec.xy_range, spec.xy_range, t2], [m.dx, m.dy, m.dpsi]
    if spec.kind == "move_linear":
        return [spec.distance], [spec.distance >> 1], [m.dx]
    if spec.kind == "move_angular":
        return [spec.angle], [spec.angle >> 1], [m.dpsi]
    return [0, 0], [spec.range_mm, spec.range_mm], [abs(m.dx), abs(m.dy)]

