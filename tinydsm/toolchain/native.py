"""The C++ agent (csrc/, built through cffi for one robot config) behind the Python Agent's interface.

``NativeAgent`` runs every step in the runtime, one call per step: ``dsm_step``
with a ``dsm_io`` whose callbacks are the world's (closed loop), or
``dsm_replay_step`` on recorded packets (``replay``). Its state is one byte
image owned here and written only by C++; the attributes the rest of tinydsm
reads (``kg``, ``slots``, ``memory.in_use_bytes()``, ``rng.state_words()``,
``state``) are views of that image through the model's own layouts, so a
trace, a plot or a summary of a native run is made by the same code as a
Python run's.
"""

from __future__ import annotations

from typing import Any, Sequence

from tinydsm.config.mailbox import target_mailbox
from tinydsm.model import bitset
from tinydsm.model.agent import EVENTS, NO_RECORD, POSE_END, POSE_START, Agent, SkillSlot, StepResult, WorldIO
from tinydsm.model.errors import ImageError
from tinydsm.model.layout import Record
from tinydsm.model.memory.result import Invariant
from tinydsm.model.params import RobotConfig
from tinydsm.model.sas import Action, Command, PosePacket, ScalarPacket
from tinydsm.model.skills import FLAG_LEARNER_LIVE

from .native_build import build, build_errors, load_path

__all__ = ["NativeAgent", "NativeError", "AGENTS", "module_for", "STEP_CODES"]

#: The agents a command can drive the world with.
AGENTS = ("python", "native")
#: The runtime's agent codes (csrc/src/result.hpp, StepError), for messages.
STEP_CODES = {64: "IO", 65: "REPLAY_EXHAUSTED", 66: "ACTIONS_FULL", 67: "IMAGE_SIZE", 68: "IMAGE_MAGIC",
              69: "IMAGE_VERSION", 70: "PLAN_HASH", 71: "POOL_EMPTY", 72: "CORRUPT", 73: "ARGUMENT",
              74: "BOOKKEEPING", **{int(c): c.name for c in Invariant}}
_POOL_EMPTY = 71


class NativeError(RuntimeError):
    """The runtime refused a step or an image; ``code`` is its return code."""

    def __init__(self, code: int, what: str) -> None:
        self.code = code
        super().__init__(f"{what}: runtime code {code} ({STEP_CODES.get(code, 'allocator or spec')})")


class NativeAgent:
    """The C++ agent of ``robot``, seeded: the same interface and the same image as ``Agent``.

    The first use of a config compiles its runtime (a few seconds, then cached).
    """

    def __init__(self, robot: RobotConfig, seed: int, *, module: Any = None, image: bytes | None = None) -> None:
        module = module or module_for(robot)
        self.ffi, self.lib = module.ffi, module.lib
        # The model's views: the same layouts at the same offsets. The image they view is
        # written by C++ from here on (the Python agent's own init is overwritten byte for byte).
        self._view = Agent(robot, seed) if image is None else Agent.from_image(robot, image)
        self.robot, self.kg, self.memory = robot, self._view.kg, self._view.memory
        self.state, self.pose_buf, self.table = self._view.state, self._view.pose_buf, self._view.table
        self.rng = self._view.rng
        self.image = self.memory.sram
        self._buf = self.ffi.from_buffer("uint8_t[]", self.image)
        if len(self.image) != self.lib.dsm_image_bytes():
            raise ImageError("image", f"{len(self.image)} B", f"the runtime's image is {self.lib.dsm_image_bytes()} B")
        if image is None:
            self._check(self.lib.dsm_init(self._buf, len(self.image), seed), "dsm_init")
        else:  # the model accepted it (from_image); the runtime checks the same rules
            code = self.lib.dsm_check_image(self._buf, len(self.image))
            if code:
                raise ImageError("image", STEP_CODES.get(code, code),
                                 f"the runtime refuses it (dsm_check_image code {code})")
        self._info = self.ffi.new("dsm_step_info *")
        self._n = self.lib.dsm_n_actuators()  # the commands of one action
        # the most actions one step of this robot executes (a written sequence's steps x repeat
        # among them), as the target image's mailbox is sized
        self._max_actions = target_mailbox(robot)[1]
        self._actions = self.ffi.new("dsm_command[]", max(self._n, 1) * self._max_actions)
        self._known = 0  # the skills _refresh has given views
        self._refresh()

    @classmethod
    def from_image(cls, robot: RobotConfig, image: bytes, *, module: Any = None) -> "NativeAgent":
        """The C++ agent whose state is ``image`` (checked by the model, then by the runtime)."""
        return cls(robot, 0, module=module, image=image)

    # --- the Agent interface ---------------------------------------------------------------

    @property
    def slots(self) -> list[SkillSlot | None]:
        """The created skills' records, found through the image's skill table after each step."""
        return self._view.slots

    @property
    def step_count(self) -> int:
        return self.state.get("step")

    def fitness_of(self, i: int) -> int:
        return self.slots[i].fitness if self.slots[i] is not None else 0  # type: ignore[union-attr]

    def step(self, io: WorldIO) -> StepResult:
        """One step with the world's callbacks (closed loop). Raises NativeError, or
        RuntimeError for an empty pool as the model does."""
        poses: list[PosePacket] = []
        scalars: list[ScalarPacket] = []
        actions: list[Action] = []
        failure: list[BaseException] = []
        n = self._n

        @self.ffi.callback("uint8_t(void *, dsm_pose *)")
        def read_pose(_ctx: Any, out: Any) -> int:
            try:
                p = io.read_pose()
                out.x, out.y, out.psi, out.seq = p.x, p.y, p.psi, p.seq
                poses.append(p)
                return 0
            except BaseException as exc:  # the world's error surfaces after the step
                failure.append(exc)
                return 1

        @self.ffi.callback("uint8_t(void *, uint8_t, dsm_scalar *)")
        def read_scalar(_ctx: Any, sensor: int, out: Any) -> int:
            try:
                p = io.read_scalar(sensor)
                out.value, out.seq = p.value, p.seq
                scalars.append(p)
                return 0
            except BaseException as exc:
                failure.append(exc)
                return 1

        @self.ffi.callback("uint8_t(void *, const dsm_command *)")
        def execute(_ctx: Any, cmd: Any) -> int:
            try:
                a = tuple(Command(cmd[j].value, cmd[j].tau_ms) for j in range(n))
                actions.append(a)
                io.execute(a)
                return 0
            except BaseException as exc:
                failure.append(exc)
                return 1

        dio = self.ffi.new("dsm_io *", {"ctx": self.ffi.NULL, "read_pose": read_pose, "read_scalar": read_scalar,
                                        "execute": execute})
        code = self.lib.dsm_step(self._buf, len(self.image), dio, self._info)
        if failure:
            raise failure[0]
        self._check(code, "dsm_step")
        return self._result(poses, actions, scalars)

    def replay(self, poses: list[PosePacket], scalars: Sequence[ScalarPacket] = ()) -> StepResult:
        """One step on recorded packets, in one call (``dsm_replay_step``)."""
        self.advance(poses, scalars)
        a, n = self._actions, self._n
        acts = [tuple(Command(a[n * j + i].value, a[n * j + i].tau_ms) for i in range(n))
                for j in range(self._info.n_actions)]
        return self._result(poses[:self._info.n_poses], acts, list(scalars[:self._info.n_scalars]))

    def advance(self, poses: list[PosePacket], scalars: Sequence[ScalarPacket] = ()) -> None:
        """``replay`` without building a StepResult: the packets in, one runtime call, its code checked."""
        rec = self.ffi.new("dsm_pose[]", [(p.x, p.y, p.psi, p.seq) for p in poses] or 1)
        sc = self.ffi.new("dsm_scalar[]", [(p.value, p.seq) for p in scalars] or 1)
        code = self.lib.dsm_replay_step(self._buf, len(self.image), rec, len(poses), sc, len(scalars),
                                        self._actions, self._max_actions, self._info)
        self._check(code, "dsm_replay_step")

    # --- helpers ---------------------------------------------------------------------------

    def _check(self, code: int, what: str) -> None:
        if code == _POOL_EMPTY:
            raise RuntimeError("the skill pool is empty: there is nothing to develop")
        if code:
            raise NativeError(code, what)

    def _result(self, poses: list[PosePacket], actions: list[Action], scalars: list[ScalarPacket]) -> StepResult:
        self._refresh()
        info = self._info
        sel = info.selected
        slot = self.slots[sel]
        executed = 1 << sel
        if slot is not None and slot.steps is not None:
            for j in range(slot.steps.layout.field("step").count):
                executed |= 1 << slot.steps.get("step", j)
        codes = [(info.events[j].code, info.events[j].skill) for j in range(min(info.n_events, 64))]
        assert all(1 <= c <= len(EVENTS) for c, _ in codes)
        return StepResult(info.step, sel, bitset.load(self.state, "pool"), bool(info.learning), executed,
                          bool(info.accepted), info.f_new, actions, self._pose(POSE_START), self._pose(POSE_END),
                          poses, codes, self.kg.names, scalars)

    def _pose(self, row: int) -> PosePacket:
        b = self.pose_buf
        return PosePacket(b.get("x", row), b.get("y", row), b.get("psi", row), b.get("seq", row))

    def _refresh(self) -> None:
        """Views of the skills the runtime created since last time (their learners are looked
        up when read, _ImageSlot): a step reads only what it changed, not every skill's handle."""
        view = self._view
        created = bitset.load(self.state, "created")
        for i in view.kg.members(created & ~self._known):  # the model's own views are replaced too
            h = self.table.sub("skill", i)
            spec = self.robot.skills[i]
            at = lambda f, layout: Record(self.image, h.get(f), layout)  # noqa: E731
            req = lambda part: view.request(f"skill:{spec.name}/{part}")  # noqa: E731
            steps = req("steps")
            view.slots[i] = _ImageSlot(self.image, h, spec, at("state", req("state").layout),
                                       at("fitness", req("fitness").layout), at("sched", req("scheduler").layout),
                                       at("steps", steps.layout) if steps is not None else None, req("learner"))
        self._known = created


class _ImageSlot(SkillSlot):
    """A created skill's views in the runtime's image. The runtime may create, move or free its
    learner record in any step, so ``learner`` is looked up in the skill's handle when read."""

    def __init__(self, image: bytearray, handle: Record, spec: Any, state: Record, fit: Record, sched: Record,
                 steps: Record | None, learner_request: Any) -> None:
        self._image, self._handle, self._learner = image, handle, None
        super().__init__(spec, state, fit, sched, steps, None, learner_request)

    @property  # type: ignore[override]
    def learner(self) -> Record | None:
        addr = self._handle.get("learner")
        live = (self.learner_request is not None and addr != NO_RECORD
                and self.state.get("flags") & FLAG_LEARNER_LIVE)
        if not live:
            self._learner = None
        elif self._learner is None or self._learner.base != addr:
            self._learner = Record(self._image, addr, self.learner_request.layout)
        return self._learner

    @learner.setter
    def learner(self, value: Record | None) -> None:
        assert value is None, "the runtime places a native skill's learner"


_MODULES: dict[RobotConfig, Any] = {}


def module_for(robot: RobotConfig) -> Any:
    """The runtime built for ``robot``, imported once per process (a sweep's worker makes many runs).
    Raises BuildError (one line) when it cannot be built."""
    if robot not in _MODULES:
        with build_errors():
            b = build(robot)
        _MODULES[robot] = load_path(b.path, b.module)
    return _MODULES[robot]
