"""One development run: the agent in the world for a span of simulated time (Sec. V-A).

Between interactions the experiment's events are applied (a payload added at
its time, Sec. V-B) and a robot near a wall is put back in the middle, as a
person would; both are recorded in the trace. Each step gives one trace row.
"""

from __future__ import annotations

import struct
from typing import Callable, Iterator

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.model.agent import Agent, StepResult
from tinydsm.model.fixed import Q16_ONE, q16_to_float
from tinydsm.model.kg import MOTOR, KnowledgeGraph
from tinydsm.model.layout import CType, Layout, Record
from tinydsm.model.params import RobotConfig
from tinydsm.model.sas import PosePacket

from .metrics import SelectionTracker, experience, mean_fitness
from .replay import action_ints, image_digest, packet

__all__ = ["Development", "develop", "has_masterable_skills", "developable", "never_developable", "Row", "step_row",
           "MAX_TRACE_BYTES"]

Row = dict

#: The largest trace.jsonl read back (``budget --trace``, ``link --file``). A day's run
#: (config.MAX_MINUTES) of the built-in robot is some 50 MB (56,000 steps of about 0.9 KB;
#: tests/test_cli_errors.py measures it), 256 MiB a day of a robot with a few dozen skills in its
#: pool; what is read is held in memory, so a larger file is refused unread.
MAX_TRACE_BYTES = 256 << 20


def has_masterable_skills(robot: RobotConfig) -> bool:
    """False when the body cannot develop anything (e.g. a robot with no motors)."""
    return KnowledgeGraph.from_robot(robot).pool(0) != 0


def developable(robot: RobotConfig) -> tuple[bool, ...]:
    """Per skill, in config order: can this body ever develop it? O(skills).

    A skill is never developable when the body lacks its sensors or actuators, or
    one of its prerequisites is never developable; as ``pred`` is the transitive
    closure, a skill is developable when every skill of {o} u pred(o) is available.
    A skill in the pool is always developable, so E_t never counts another.
    """
    kg = KnowledgeGraph.from_robot(robot)
    return tuple(not (kg.pred[i] | 1 << i) & ~kg.available for i in range(kg.n))


def develops_motion(robot: RobotConfig) -> bool:
    """Whether the body can develop a skill that drives a motor: the skills the world's motion
    physics (its motors, mass, payload, camera on the pose) acts on; the light world knows none
    of them. O(skills)."""
    kinds = dict(robot.kg_actuators)
    return any(ok and any(kinds.get(a) == MOTOR for a in s.actuators)
               for s, ok in zip(robot.skills, developable(robot)))


def never_developable(robot: RobotConfig) -> tuple[str, ...]:
    """The skills this body can never develop (``developable``), in config order."""
    return tuple(s.name for s, ok in zip(robot.skills, developable(robot)) if not ok)


def _pose(p: PosePacket) -> list[float]:
    return [q16_to_float(p.x), q16_to_float(p.y), q16_to_float(p.psi)]


class _Fields:
    """Reads some scalar fields of a record, named in layout order, in one unpack (a row reads
    them for every skill, a thousand on a scaled robot): the values of a ``Record.get`` each."""

    def __init__(self, names: tuple[str, ...]) -> None:
        self.names = names
        self._readers: dict[Layout, Callable[[bytearray, int], tuple[int, ...]]] = {}

    def _reader(self, layout: Layout) -> Callable[[bytearray, int], tuple[int, ...]]:
        fields = [layout.field(n) for n in self.names]
        assert all(isinstance(f.type, CType) and f.count == 1 for f in fields)
        assert [f.offset for f in fields] == sorted(f.offset for f in fields), "names in layout order"
        fmt, end = "<", 0
        for f in fields:
            fmt += f"{f.offset - end}x{f.type.fmt}"  # type: ignore[union-attr]
            end = f.offset + f.size
        return struct.Struct(fmt).unpack_from

    def __call__(self, record: Record) -> tuple[int, ...]:
        read = self._readers.get(record.layout)
        if read is None:
            read = self._readers[record.layout] = self._reader(record.layout)
        return read(record.buf, record.base)


#: The row's readers of a skill's scheduler entry and fitness (each caches its unpack per layout).
_SCHEDULE, _FITNESS = _Fields(("novelty", "progress", "difficulty", "motivation")), _Fields(("fitness",))


class Development:
    """The agent and its world for one experiment; ``rows()`` runs it."""

    def __init__(self, robot: RobotConfig, experiment: ExperimentConfig, agent: str = "python",
                 image: bytes | None = None) -> None:
        """``agent``: "python", the model, or "native", the C++ runtime (tinydsm.toolchain.native).

        ``image``: a saved SRAM image to continue from (the agent's whole state; the
        world starts afresh from the experiment's seed). Raises ImageError for an image
        of another config.
        """
        self.robot, self.experiment = robot, experiment
        if agent == "native":
            from tinydsm.toolchain.native import NativeAgent  # builds the runtime for this config on first use

            self.agent: Agent = (NativeAgent(robot, experiment.seed) if image is None  # type: ignore[assignment]
                                 else NativeAgent.from_image(robot, image))
        else:
            self.agent = Agent(robot, experiment.seed) if image is None else Agent.from_image(robot, image)
        from tinydsm.sim.world import World  # pymunk only for a run: budget asks has_masterable_skills

        self.world = World.for_robot(robot, experiment.seed)
        #: called after each step's row is made; it may replace ``self.agent`` (a reboot after a
        #: power cut, tinydsm/experiments/power_cuts.py), which then makes the next step
        self.after_step: Callable[[StepResult], None] | None = None

    def rows(self, on_step: Callable[[int], None] | None = None) -> Iterator[Row]:
        """Run until the experiment's duration; yields one row per step.

        ``on_step(time_ms)`` is called after each step (for progress bars).
        """
        world, robot, experiment = self.world, self.robot, self.experiment
        tracker = SelectionTracker(self.agent.kg.n, experiment.health)
        thresholds = [q16_to_float(s.f_threshold) for s in robot.skills]
        pending = list(experiment.events)
        while world.time_ms < experiment.duration_ms:
            agent = self.agent
            t0 = world.time_ms
            events: list[str] = []
            while pending and pending[0].at_ms <= t0:
                ev = pending.pop(0)
                world.add_payload(ev.grams)
                events.append(f"payload:{ev.grams:g}g")
            res: StepResult = agent.step(world)
            events.extend(res.events)
            if world.reset_if_near_wall():
                events.append("reset")
            yield step_row(agent, tracker, thresholds, res, t0=t0, t_end=world.time_ms, events=events,
                           true_pose=list(world.true_pose()), payload_g=world.payload_g)
            if self.after_step is not None:
                self.after_step(res)
            if on_step is not None:
                on_step(world.time_ms)


def step_row(agent: Agent, tracker: SelectionTracker, thresholds: list[float], res: StepResult, *, t0: int,
             t_end: int, events: list[str], true_pose: list[float], payload_g: float) -> Row:
    """The trace row of step ``res`` of ``agent`` (after the step), from ``t0`` to ``t_end`` ms:
    what ``tinydsm run`` writes, and ``tinydsm hil`` with its firmware's keys added."""
    names = agent.kg.names
    pool = agent.kg.members(res.pool)
    n_max, h = tracker.record(res.step, res.selected, pool)
    slots = agent.slots
    # = agent.fitness_of(i) for every skill, and the pool's scheduler fields, as Q16.16 floats
    fit = [0.0 if slot is None else _FITNESS(slot.state)[0] / Q16_ONE for slot in slots]
    per_skill = {}
    for i in pool:
        slot = slots[i]
        assert slot is not None
        novelty, progress, difficulty, motivation = _SCHEDULE(slot.sched)
        per_skill[names[i]] = {"n": novelty / Q16_ONE, "p": progress / Q16_ONE, "d": difficulty / Q16_ONE,
                               "m": motivation / Q16_ONE, "f": fit[i]}
    return {
        "step": res.step,
        "t_ms": t0,
        "t_end_ms": t_end,
        "selected": names[res.selected],
        "learning": res.learning,
        "accepted": res.accepted,
        "f_new": q16_to_float(res.f_new),
        "pool": [names[i] for i in pool],
        "skills": per_skill,
        "E": experience(fit, thresholds, pool),
        "f_mean": mean_fitness(fit),
        "N_max": n_max,
        "H": h,
        "command": [[[q16_to_float(c.value), c.tau_ms] for c in a] for a in res.actions],
        "pose_start": _pose(res.start),
        "pose_end": _pose(res.end),
        "true_pose": true_pose,
        "payload_g": payload_g,
        "mem_in_use": agent.memory.in_use_bytes(),
        "events": events,
        # the step's interactions in integers, enough to replay it without the world
        "packets": [packet(p) for p in res.poses],
        **({"scalars": [[p.value, p.seq] for p in res.scalars]} if res.scalars else {}),
        "motor": action_ints(res.actions),
        "rng": list(agent.rng.state_words()),
        "image": image_digest(agent.memory.sram),
    }


def develop(robot: RobotConfig, experiment: ExperimentConfig,
            on_step: Callable[[int], None] | None = None, agent: str = "python") -> Iterator[Row]:
    """The rows of one development run of ``robot`` (see Development.rows)."""
    return Development(robot, experiment, agent).rows(on_step)
