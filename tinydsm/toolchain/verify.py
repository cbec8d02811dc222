"""Python against C++, image for image: the agents in lockstep on one world.

The Python agent (the specification) drives the world; the C++ agent built for
the same config replays each step's packets (``dsm_replay_step``), and with
``target`` so does the Cortex-M0+ image of the same config in the emulator
(tinydsm/toolchain/target_agent.py: the same ``dsm_replay_step``, cross-compiled). After
every step each side's SRAM image must equal the model's byte for byte, and so
must the step results and the motor commands. The first difference is reported
as the step, the side, the record and the field it lies in (decoded through the
model's layouts), with both values.

``assert_identical`` is the entry point of a user's own tests (docs/verify.md): the lockstep
of one robot config and seed, raising ``Diverged`` (an AssertionError) with that report.
"""

from __future__ import annotations

import struct
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

from tinydsm.config.experiment import Event, check_minutes, check_steps
from tinydsm.config.robot import load_robot
from tinydsm.model.agent import Agent, StepResult
from tinydsm.model.layout import CType, Layout
from tinydsm.model.memory.regions import MemoryMap
from tinydsm.model.params import RobotConfig
from tinydsm.plan.report import budget_report
from tinydsm.sim.world import World

__all__ = ["Divergence", "Located", "image_divergence", "locate", "lockstep", "field_value", "VerifyRun", "StepCost",
           "HOST", "TARGET", "Diverged", "assert_identical"]

#: The sides a divergence names.
HOST, TARGET = "C++", "Cortex-M0+"


@dataclass(frozen=True)
class Located:
    """Where an image offset lies: a record (or MM struct) and its field."""

    tag: str  #: the plan's tag ("skill:ML/scheduler"), or "mm/<struct>"
    layout: str  #: the record's C layout
    field: str  #: the member, e.g. "novelty" or "params[1]" or "skill[3].learner"; "(padding)" between
    offset: int  #: the field's first byte in the image
    ctype: str | None  #: its C type, None for padding


@dataclass(frozen=True)
class Divergence:
    """The first difference of a lockstep run."""

    step: int
    what: str  #: "image", "result" or "actions"
    detail: str  #: e.g. "selected: 2 vs 3"
    offset: int | None = None  #: the first differing byte (image only)
    where: Located | None = None
    python: int | None = None  #: the field's value in each image (the byte's, in padding)
    native: int | None = None
    side: str = HOST  #: which side left the model: HOST or TARGET

    def line(self) -> str:
        if self.where is None:
            return f"diverged at step {self.step}: {self.what} {self.detail}"
        w = self.where
        return (f"diverged at step {self.step}: image byte {self.offset:#x} in {w.tag} ({w.layout}).{w.field}"
                f": Python {self.python}, {self.side} {self.native}")


def _field_at(layout: Layout, rel: int, prefix: str = "") -> tuple[str, int, CType | None]:
    """The (nested) member of ``layout`` holding byte ``rel``: name, its offset, its type."""
    for f in layout.fields:
        if f.offset <= rel < f.offset + f.size:
            i, within = divmod(rel - f.offset, f.type.size)
            name = prefix + f.name + (f"[{i}]" if f.count > 1 else "")
            base = f.offset + i * f.type.size
            if isinstance(f.type, Layout):
                sub, off, t = _field_at(f.type, within, name + ".")
                return sub, base + off, t
            return name, base, f.type
    return prefix + "(padding)", rel, None


def locate(memory: MemoryMap, offset: int) -> Located | None:
    """The record and field of image byte ``offset``, for the plan's placement."""
    layouts = {r.tag: r.layout for r in memory.requests}
    layouts.update({"mm/" + what.lower().replace(" ", "-"): layout for what, layout, _ in memory.placement.meta})
    for rec in budget_report(memory).records:
        if rec.address <= offset < rec.address + rec.allocated_bytes:
            layout = layouts[rec.tag]
            name, off, t = _field_at(layout, offset - rec.address)
            return Located(rec.tag, layout.name, name, rec.address + off, None if t is None else t.name)
    return None


def field_value(image: bytes, where: Located) -> int | None:
    """The value of the located field in ``image`` (None for padding)."""
    fmt = {"int8_t": "b", "uint8_t": "B", "int16_t": "h", "uint16_t": "H", "int32_t": "i",
           "uint32_t": "I", "int64_t": "q", "uint64_t": "Q"}.get(where.ctype or "")
    return None if fmt is None else struct.unpack_from("<" + fmt, image, where.offset)[0]


def image_divergence(t: int, py: Agent, image: bytes, side: str = HOST) -> Divergence | None:
    a, b = bytes(py.memory.sram), bytes(image)
    if a == b:
        return None
    if len(a) != len(b):
        return Divergence(t, "image", f"of {side}: {len(b)} bytes, the model's {len(a)}", side=side)
    off = next(i for i in range(len(a)) if a[i] != b[i])
    where = locate(py.memory, off)
    if where is None:
        return Divergence(t, "image", f"byte {off:#x} outside every record: Python {a[off]}, {side} {b[off]}", off,
                          side=side)
    if where.ctype is None:  # padding: no field holds the byte, so the byte's values are the report
        return Divergence(t, "image", "", off, where, a[off], b[off], side=side)
    return Divergence(t, "image", "", off, where, field_value(a, where), field_value(b, where), side=side)


def _compare(t: int, py: Agent, res: StepResult, image: bytes, got: Any, side: str = HOST) -> Divergence | None:
    """The first difference of one side's step from the model's: its image, then ``got``'s
    results (a StepResult, or the target's TargetStep: the same attributes), then actions."""
    d = image_divergence(t, py, image, side)
    if d is not None:
        return d
    for name in ("selected", "learning", "accepted", "f_new"):
        x, y = getattr(res, name), getattr(got, name)
        if x != y:
            return Divergence(t, "result", f"{name}: Python {x}, {side} {y}", side=side)
    if list(res.codes[:64]) != list(got.codes):
        return Divergence(t, "result", f"events: Python {list(res.codes[:64])}, {side} {list(got.codes)}", side=side)
    if res.actions != got.actions:
        return Divergence(t, "actions", f"Python {res.actions}, {side} {got.actions}", side=side)
    return None


@dataclass(frozen=True)
class StepCost:
    """One step's cost on the target (tinydsm/toolchain/target.py CallStats), by the selected skill."""

    skill: str
    instructions: int
    cycles: int
    stack_bytes: int


@dataclass
class VerifyRun:
    """One seed's lockstep run."""

    seed: int
    steps: int = 0
    image_bytes: int = 0
    divergence: Divergence | None = None
    sides: tuple[str, ...] = (HOST,)  #: compared with the model after every step
    costs: list[StepCost] = field(default_factory=list)  #: each target step's (with a target)

    def as_json(self) -> dict[str, Any]:
        d = {"seed": self.seed, "steps": self.steps, "image_bytes": self.image_bytes, "sides": list(self.sides),
             "identical": self.divergence is None}
        if self.divergence is not None:
            d["divergence"] = {k: v for k, v in asdict(self.divergence).items() if v is not None}
        return d


def lockstep(robot: RobotConfig, seed: int, minutes: float, events: tuple[Event, ...] = (), *,
             module: Any = None, target: Any = None, on_step: Callable[[int], None] | None = None,
             world: Any = None) -> VerifyRun:
    """Run the Python agent in the world for ``minutes`` while the C++ agent replays its packets,
    and with ``target`` (an emulator Target loaded from this config's image, or True to
    build one) the Cortex-M0+ image too; the target's cost of each step lands in ``costs``.

    Stops at the first divergence; refuses (ConfigError) ``minutes`` that is not finite,
    positive and at most a day, or is under one step's millisecond. ``module``: a built runtime (default: built for ``robot``).
    ``world``: the world the Python agent develops in (default: the simulated one, World.for_robot).
    A C++ step (or ``dsm_init``) that returns a code where the model went on is a divergence
    of that side, at that step; so is a target step that faults.
    """
    from .native import NativeAgent, NativeError  # here, not at import: it loads cffi and may build the runtime

    check_minutes("minutes", minutes)  # a run of no step would be identical and prove nothing
    check_steps("minutes", minutes)
    py = Agent(robot, seed)
    world = world if world is not None else World.for_robot(robot, seed)
    try:
        nat = NativeAgent(robot, seed, module=module)
    except NativeError as exc:
        return VerifyRun(seed, image_bytes=len(py.memory.sram),
                         divergence=Divergence(-1, "result", f"the {HOST} init failed: {exc}"))
    tgt = None
    if target is not None and target is not False:
        from tinydsm.toolchain.target_agent import TargetAgent

        tgt = TargetAgent(robot, seed, target=None if target is True else target)
    run = VerifyRun(seed, image_bytes=len(py.memory.sram), sides=(HOST,) if tgt is None else (HOST, TARGET))
    run.divergence = image_divergence(-1, py, nat.image)  # step -1: the fresh images (dsm_init)
    if run.divergence is None and tgt is not None:
        run.divergence = image_divergence(-1, py, tgt.image, TARGET)
    if run.divergence is not None:
        return run
    pending = sorted(events, key=lambda e: e.at_ms)
    for t in _steps(world, minutes):
        while pending and pending[0].at_ms <= world.time_ms:
            world.add_payload(pending.pop(0).grams)
        res = py.step(world)
        world.reset_if_near_wall()  # as a development run does between interactions
        run.steps = t + 1
        try:
            got = nat.replay(res.poses, res.scalars)
        except RuntimeError as exc:  # a code (NativeError), or an empty pool, where the model stepped
            run.divergence = Divergence(t, "result", f"the {HOST} step failed: {exc}")
            break
        run.divergence = _compare(t, py, res, nat.image, got)
        if run.divergence is None and tgt is not None:
            run.divergence = _target_step(t, py, res, tgt, run)
        if run.divergence is not None:
            break
        if on_step is not None:
            on_step(world.time_ms)
    return run


class Diverged(AssertionError):
    """A side left the model: the run (``run``, its ``divergence``), reported in one line."""

    def __init__(self, robot: str, run: VerifyRun) -> None:
        assert run.divergence is not None
        self.run, self.divergence = run, run.divergence
        super().__init__(f"{robot}, seed {run.seed}: {run.divergence.line()}")


def assert_identical(robot: RobotConfig | str | Path, seed: int = 1, minutes: float = 1.0,
                     events: tuple[Event, ...] = (), *, target: Any = False, world: Any = None) -> VerifyRun:
    """``lockstep`` for a user's tests: the run when every step of ``robot`` (a config, or the
    path of its TOML) is identical on every side, else Diverged, whose message names the seed,
    the step, the side, the record and field, and both values. The runtime for the config is
    built on the first call (a few seconds, then cached: docs/verify.md), and with ``target``
    the Cortex-M0+ image too (it needs arm-none-eabi-g++)."""
    if not isinstance(robot, RobotConfig):
        robot = load_robot(robot)
    run = lockstep(robot, seed, minutes, events, target=target, world=world)
    if run.divergence is not None:
        raise Diverged(robot.name, run)
    return run


def _target_step(t: int, py: Agent, res: StepResult, tgt: Any, run: VerifyRun) -> Divergence | None:
    from tinydsm.toolchain.target import TargetFault
    from tinydsm.toolchain.target_agent import TargetStepError

    try:
        got = tgt.replay(res.poses, res.scalars)
    except (TargetStepError, TargetFault, ValueError) as exc:
        return Divergence(t, "result", f"the {TARGET} step failed: {exc}", side=TARGET)
    cost = got.cost
    run.costs.append(StepCost(py.kg.names[res.selected], cost.instructions, cost.cycles, cost.stack_bytes))
    return _compare(t, py, res, tgt.image, got, TARGET)


def _steps(world: World, minutes: float) -> Iterator[int]:
    t = 0
    while world.time_ms < round(minutes * 60_000):
        yield t
        t += 1
