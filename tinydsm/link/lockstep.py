"""The model in lockstep with the firmware: each step the firmware made, made again by the
model on the packets the firmware read, and checked against the firmware's lines.

The host saw one attempt of ``dsm_step`` (``Attempt``) as its lines: a ``pose`` line for
each frame a read took (its seq: the packet is the one the host sent with that seq), an
``act`` line for each action. The lines split the reads into segments, one before the first
action and one after each. The model's step reads exactly those packets, segment by
segment (``model_step``): a read where the firmware read nothing, or an action before the
firmware's reads of a segment are used up, is a ``Divergence``. Then every action
(``check_acts``) and the step line's fields (``check_step``) must be the model's. A step the
firmware's link timeout ended: the model's step ends at its first read past the last
``pose`` line. A ``scalar`` line (an ADC read) names the packet the read took, which the
model's read_scalar is given in turn. Which frame a read took is never guessed from when the host sent it: a frame
sent just as the firmware took the one before is dropped by it, however late its lines come.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

from tinydsm.model.agent import Agent, StepResult
from tinydsm.model.params import RobotConfig
from tinydsm.model.sas import Action, Command, PosePacket, ScalarPacket
from tinydsm.protocol.log import LogLine

__all__ = ["Attempt", "Divergence", "Sent", "model_step", "check_acts", "check_step"]


class Divergence(Exception):
    """The firmware's step is not the model's: (step, what, firmware's, model's)."""

    def __init__(self, step: int, what: str, firmware: object, model: object) -> None:
        self.step, self.what, self.firmware, self.model = step, what, firmware, model
        super().__init__(f"step {step}: the firmware's {what} is {firmware}, the model's {model}")


class Sent:
    """The frames the host sent and the firmware has not yet passed, by seq, in sending
    order. The firmware reads frames in the order they were sent, so taking seq ``s`` drops
    every frame sent before it: those were lost, early or late."""

    def __init__(self) -> None:
        self._packets: OrderedDict[int, PosePacket] = OrderedDict()

    def add(self, p: PosePacket) -> None:
        self._packets.pop(p.seq, None)  # a seq sent again (a replay that repeats one): the newest
        self._packets[p.seq] = p

    def take(self, seq: int) -> PosePacket | None:
        """The packet sent with ``seq``, or None when no frame waiting has it."""
        if seq not in self._packets:
            return None
        while True:
            s, p = self._packets.popitem(last=False)
            if s == seq:
                return p


@dataclass
class Attempt:
    """One dsm_step attempt as the host saw it: the packets each read took, between the acts."""

    segments: list[list[PosePacket]] = field(default_factory=lambda: [[]])
    acts: list[LogLine] = field(default_factory=list)
    frames_ok_at_start: int = 0  #: the firmware's frames_ok when it began
    t_start_ms: int = 0
    n_actuators: int = 2  #: the action's width: one command per [sas] actuator
    #: the scalar packets its reads took (scalar lines), in order
    scalars: list[ScalarPacket] = field(default_factory=list)

    def act(self, line: LogLine) -> Action:
        """An act line: a new segment begins; the action it announces, one command per
        actuator. Raises Divergence for a line of another width."""
        self.acts.append(line)
        self.segments.append([])
        cmds = line.commands
        if len(cmds) != self.n_actuators:
            raise Divergence(line["step"], "act line's commands", len(cmds), self.n_actuators)
        return tuple(Command(force, tau) for force, tau, _ in cmds)

    def scalar(self, step: int, line: LogLine) -> None:
        """A scalar line: the packet that read took."""
        if line["step"] != step:
            raise Divergence(step, "step of a scalar read", line["step"], step)
        self.scalars.append(ScalarPacket(line["value"], line["seq"]))

    def pose(self, step: int, line: LogLine, sent: Sent) -> None:
        """A pose line: the packet that read took, the frame sent with its seq."""
        p = sent.take(line["seq"])
        if p is None:
            raise Divergence(step, "frame read", f"seq {line['seq']}", "no frame the host sent and it had not passed")
        if line["step"] != step:
            raise Divergence(step, "step of a read", line["step"], step)
        self.segments[-1].append(p)


class _Timeout(Exception):
    """The firmware's read timed out here: the model's step ends at the same read."""


class _AttemptIO:
    """The model's WorldIO for one attempt: each read takes the next packet the firmware
    read in its segment; an action moves on to the next segment."""

    def __init__(self, step: int, attempt: Attempt, timed_out: bool) -> None:
        self._step, self._segs, self._timed_out = step, attempt.segments, timed_out
        self._seg, self._k = 0, 0
        self._scalars, self._next_scalar = attempt.scalars, 0
        self.actions: list[Action] = []

    def read_scalar(self, sensor: int) -> ScalarPacket:
        """The next scalar packet the firmware's reads took (a step reads its skill's sensor)."""
        if self._next_scalar >= len(self._scalars):
            raise Divergence(self._step, "scalar reads", len(self._scalars), f"at least {self._next_scalar + 1}")
        self._next_scalar += 1
        return self._scalars[self._next_scalar - 1]

    def read_pose(self) -> PosePacket:
        seg = self._segs[self._seg] if self._seg < len(self._segs) else []
        if self._k < len(seg):
            self._k += 1
            return seg[self._k - 1]
        if self._timed_out and self._seg == len(self._segs) - 1:
            raise _Timeout
        raise Divergence(self._step, f"reads between its lines {self._seg} and {self._seg + 1} (act lines)",
                         len(seg), f"at least {self._k + 1}")

    def execute(self, action: Action) -> None:
        self.unread()
        self.actions.append(action)
        self._seg += 1
        self._k = 0

    def unread(self) -> None:
        """Divergence when the firmware read more in this segment than the model did."""
        seg = self._segs[self._seg] if self._seg < len(self._segs) else []
        if self._k < len(seg):
            raise Divergence(self._step, f"reads between its lines {self._seg} and {self._seg + 1} (act lines)",
                             len(seg), self._k)


def model_step(robot: RobotConfig, agent: Agent, attempt: Attempt,
               timed_out: bool = False) -> tuple[StepResult | None, list[Action]]:
    """``agent``'s step on the packets the firmware read in ``attempt``: its result (None when
    the firmware's link timeout ended the attempt, and the model's step ended at the same
    read) and the actions it executed. Raises Divergence when the model reads where the
    firmware did not, or not where it did."""
    io = _AttemptIO(agent.step_count, attempt, timed_out)
    try:
        res = agent.step(io)
    except _Timeout:
        return None, io.actions
    io.unread()
    if io._next_scalar != len(attempt.scalars):
        raise Divergence(agent.step_count - 1, "scalar reads", len(attempt.scalars), io._next_scalar)
    return res, io.actions


def check_acts(step: int, attempt: Attempt, actions: list[Action]) -> None:
    """Every act line of the attempt is the model's action: step, index, forces and taus."""
    if len(attempt.acts) != len(actions):
        raise Divergence(step, "action count", len(attempt.acts), len(actions))
    for k, (line, a) in enumerate(zip(attempt.acts, actions)):
        fw = (line["step"], line["k"], *((force, tau) for force, tau, _ in line.commands))
        model = (step, k, *((c.value, c.tau_ms) for c in a))
        if fw != model:
            raise Divergence(step, f"action {k} (step, k, (force, tau) per actuator)", fw, model)


def check_step(step: int, line: LogLine, res: StepResult, read: int) -> None:
    """The step line is the model's step: its fields, and ``read`` frames taken."""
    checks = (("step", line["step"], res.step), ("selected skill", line["skill"], res.selected),
              ("f", line["f"], res.f_new), ("learning", line["learning"], int(res.learning)),
              ("accepted", line["accepted"], int(res.accepted)), ("action count", line["actions"], len(res.actions)),
              ("frames read", read, len(res.poses)))
    for what, fw, model in checks:
        if fw != model:
            raise Divergence(step, what, fw, model)
