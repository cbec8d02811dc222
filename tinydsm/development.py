"""One development run: the agent in the world for a span of simulated time (Sec. V-A).

Between interactions the experiment's events are applied (a payload added at
its time, Sec. V-B) and a robot near a wall is put back in the middle, as a
person would; both are recorded in the trace. Each step gives one trace row.
"""

from __future__ import annotations

from typing import Callable, Iterator

from emulator.world import World

from .agent import Agent, StepResult
from .config import ExperimentConfig, RobotConfig
from .fixed import q16_to_float
from .kg import KnowledgeGraph
from .metrics import SelectionTracker, experience, mean_fitness
from .replay import action_ints, image_digest, packet
from .sas import PosePacket

__all__ = ["Development", "develop", "has_masterable_skills", "Row", "step_row"]

Row = dict


def has_masterable_skills(robot: RobotConfig) -> bool:
    """False when the body cannot develop anything (e.g. a robot with no motors)."""
    return KnowledgeGraph.from_robot(robot).pool(0) != 0


def _pose(p: PosePacket) -> list[float]:
    return [q16_to_float(p.x), q16_to_float(p.y), q16_to_float(p.psi)]


class Development:
    """The agent and its world for one experiment; ``rows()`` runs it."""

    def __init__(self, robot: RobotConfig, experiment: ExperimentConfig, agent: str = "python",
                 image: bytes | None = None) -> None:
        """``agent``: "python", the model, or "native", the C++ runtime (tinydsm.native).

        ``image``: a saved SRAM image to continue from (the agent's whole state; the
        world starts afresh from the experiment's seed). Raises ImageError for an image
        of another config.
        """
        self.robot, self.experiment = robot, experiment
        if agent == "native":
            from .native import NativeAgent  # builds the runtime for this config on first use

            self.agent: Agent = (NativeAgent(robot, experiment.seed) if image is None  # type: ignore[assignment]
                                 else NativeAgent.from_image(robot, image))
        else:
            self.agent = Agent(robot, experiment.seed) if image is None else Agent.from_image(robot, image)
        self.world = World(robot.world, experiment.seed)

    def rows(self, on_step: Callable[[int], None] | None = None) -> Iterator[Row]:
        """Run until the experiment's duration; yields one row per step.

        ``on_step(time_ms)`` is called after each step (for progress bars).
        """
        agent, world, robot, experiment = self.agent, self.world, self.robot, self.experiment
        tracker = SelectionTracker(agent.kg.n, experiment.health)
        thresholds = [q16_to_float(s.f_threshold) for s in robot.skills]
        pending = list(experiment.events)
        while world.time_ms < experiment.duration_ms:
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
            if on_step is not None:
                on_step(world.time_ms)


def step_row(agent: Agent, tracker: SelectionTracker, thresholds: list[float], res: StepResult, *, t0: int,
             t_end: int, events: list[str], true_pose: list[float], payload_g: float) -> Row:
    """The trace row of step ``res`` of ``agent`` (after the step), from ``t0`` to ``t_end`` ms:
    what ``tinydsm run`` writes, and ``tinydsm hil`` with its firmware's keys added."""
    names = agent.kg.names
    pool = agent.kg.members(res.pool)
    n_max, h = tracker.record(res.step, res.selected, pool)
    fit = [q16_to_float(agent.fitness_of(i)) for i in range(agent.kg.n)]
    per_skill = {}
    for i in pool:
        slot = agent.slots[i]
        assert slot is not None
        sc = slot.sched
        per_skill[names[i]] = {
            "n": q16_to_float(sc.get("novelty")), "p": q16_to_float(sc.get("progress")),
            "d": q16_to_float(sc.get("difficulty")), "m": q16_to_float(sc.get("motivation")),
            "f": fit[i],
        }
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
        "command": [[[q16_to_float(c.force), c.tau_ms] for c in a] for a in res.actions],
        "pose_start": _pose(res.start),
        "pose_end": _pose(res.end),
        "true_pose": true_pose,
        "payload_g": payload_g,
        "mem_in_use": agent.memory.in_use_bytes(),
        "events": events,
        # the step's interactions in integers, enough to replay it without the world
        "packets": [packet(p) for p in res.poses],
        "motor": action_ints(res.actions),
        "rng": list(agent.rng.state_words()),
        "image": image_digest(agent.memory.sram),
    }


def develop(robot: RobotConfig, experiment: ExperimentConfig,
            on_step: Callable[[int], None] | None = None, agent: str = "python") -> Iterator[Row]:
    """The rows of one development run of ``robot`` (see Development.rows)."""
    return Development(robot, experiment, agent).rows(on_step)
