"""The model in lockstep with the firmware: each step the firmware made, made again by the
model on the packets the firmware read, and checked against the firmware's lines.

The host saw one attempt of ``dsm_step`` (``Attempt``) as its ``act`` lines and, between
the firmware's lines, the frames it sent (its segments). The firmware read, in each
segment, the last frames sent there (those before came early, or were lost), as many as
the model reads there. How many that is, the step's structure fixes before any pose is
read, so a probe step on a copy of the image tells (``model_step``). Then the model's step
must match the firmware's: every action (``check_acts``) and the step line's fields
(``check_step``); the first difference is a ``Divergence``. A step the firmware's link
timeout ended after ``limit`` reads ends the model's step at the same read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tinydsm.model.agent import Agent, StepResult
from tinydsm.model.params import RobotConfig
from tinydsm.model.sas import Action, PosePacket
from tinydsm.protocol.log import LogLine

__all__ = ["Attempt", "Divergence", "model_step", "check_acts", "check_step"]


class Divergence(Exception):
    """The firmware's step is not the model's: (step, what, firmware's, model's)."""

    def __init__(self, step: int, what: str, firmware: object, model: object) -> None:
        self.step, self.what, self.firmware, self.model = step, what, firmware, model
        super().__init__(f"step {step}: the firmware's {what} is {firmware}, the model's {model}")


@dataclass
class Attempt:
    """One dsm_step attempt as the host saw it: the frames sent between the firmware's lines."""

    segments: list[list[PosePacket]] = field(default_factory=lambda: [[]])
    acts: list[LogLine] = field(default_factory=list)
    frames_ok_at_start: int = 0  #: the firmware's frames_ok when it began
    t_start_ms: int = 0

    def act(self, line: LogLine) -> Action:
        """An act line: a new segment begins; the action it announces."""
        from tinydsm.model.sas import MotorCommand

        self.acts.append(line)
        self.segments.append([])
        return (MotorCommand(line["force0"], line["tau0"]), MotorCommand(line["force1"], line["tau1"]))


class _Timeout(Exception):
    """The firmware's read timed out here: the model's step ends at the same read."""


class _Missing(Exception):
    """The model reads more frames in a segment than were sent there: (segment, reads, sent)."""


class _AttemptIO:
    """The model's WorldIO for one attempt: each read takes, in its segment, the last frames
    sent there; ``reads`` says how many per segment (None: a probe, any packet will do)."""

    def __init__(self, attempt: Attempt, reads: list[int] | None, limit: int | None) -> None:
        self._segs, self._reads, self._limit = attempt.segments, reads, limit
        self._seg, self._k, self._n = 0, 0, 0
        self.pattern: list[int] = [0]  #: reads per segment
        self.actions: list[Action] = []

    def read_pose(self) -> PosePacket:
        if self._limit is not None and self._n >= self._limit:
            raise _Timeout
        self._n += 1
        self.pattern[-1] += 1
        if self._reads is None:
            return PosePacket(0, 0, 0, 0)
        seg = self._segs[self._seg] if self._seg < len(self._segs) else []
        m = self._reads[self._seg]
        i = len(seg) - m + self._k
        self._k += 1
        if not 0 <= i < len(seg):
            raise _Missing(self._seg, m, len(seg))
        return seg[i]

    def execute(self, action: Action) -> None:
        self.actions.append(action)
        self._seg += 1
        self._k = 0
        self.pattern.append(0)


def model_step(robot: RobotConfig, agent: Agent, attempt: Attempt,
               limit: int | None = None) -> tuple[StepResult | None, list[Action]]:
    """``agent``'s step on the packets the firmware read in ``attempt``: its result (None when
    the firmware's link timeout ended the attempt after ``limit`` reads) and the actions it
    executed. Raises Divergence when a segment holds fewer frames than the model reads there."""
    probe = _AttemptIO(attempt, None, limit)  # the step's reads and actions depend on no pose
    try:
        Agent.from_image(robot, bytes(agent.memory.sram)).step(probe)
    except _Timeout:  # a timed-out attempt: its pattern up to the read that timed out
        pass
    io = _AttemptIO(attempt, probe.pattern, limit)
    step = agent.step_count
    try:
        return agent.step(io), io.actions
    except _Timeout:
        return None, io.actions
    except _Missing as exc:
        seg, m, n = exc.args
        raise Divergence(step, f"frames between its lines {seg} and {seg + 1}", n, f"{m} reads") from None


def check_acts(step: int, attempt: Attempt, actions: list[Action]) -> None:
    """Every act line of the attempt is the model's action: step, index, forces and taus."""
    if len(attempt.acts) != len(actions):
        raise Divergence(step, "action count", len(attempt.acts), len(actions))
    for k, (line, a) in enumerate(zip(attempt.acts, actions)):
        fw = (line["step"], line["k"], line["force0"], line["tau0"], line["force1"], line["tau1"])
        model = (step, k, a[0].force, a[0].tau_ms, a[1].force, a[1].tau_ms)
        if fw != model:
            raise Divergence(step, f"action {k} (step, k, force0, tau0, force1, tau1)", fw, model)


def check_step(step: int, line: LogLine, res: StepResult, read: int) -> None:
    """The step line is the model's step: its fields, and ``read`` frames taken."""
    checks = (("step", line["step"], res.step), ("selected skill", line["skill"], res.selected),
              ("f", line["f"], res.f_new), ("learning", line["learning"], int(res.learning)),
              ("accepted", line["accepted"], int(res.accepted)), ("action count", line["actions"], len(res.actions)),
              ("frames read", read, len(res.poses)))
    for what, fw, model in checks:
        if fw != model:
            raise Divergence(step, what, fw, model)
