"""A development with snapshots in flash and power cuts during them (``tinydsm run --power-cuts``).

The agent snapshots its image into a simulated flash (tinydsm/model/persist.py) as the policy says.
``cuts`` of those writes are cut: each after a gap of 1 to 3 snapshot writes drawn from the
seed, at a point drawn uniformly from every erase point and programmed byte of that write.
The run asks for N cuts and for the development to finish with what was kept, so it does not
stop at the experiment's minutes while cuts are still due or E is short of every skill: it goes
on, at most OVERTIME_MINUTES more, and the report gives how long past its minutes it ran. The
rows up to the minutes are the ones a run of that length makes (the same steps, then more).
After a cut the robot boots: the store's newest valid snapshot becomes the agent (a clean
start when there is none), the world goes on where it was (a power cut does not move the
robot). Each cut's cost is the steps since that snapshot's and the mean fitness they had
added. The snapshot's own 47 ms and the boot are not charged to the world's clock.
"""

from __future__ import annotations

import random
from dataclasses import asdict, dataclass, field, replace

from tinydsm.config.experiment import MAX_MINUTES, ExperimentConfig
from tinydsm.model.agent import Agent, StepResult
from tinydsm.model.errors import ImageError
from tinydsm.model.fixed import q16_to_float
from tinydsm.model.params import RobotConfig
from tinydsm.model.persist import (
    PAGE,
    SECTOR,
    Flash,
    PowerCut,
    PowerLost,
    SnapshotPolicy,
    Store,
    robot_geometry,
    save_points,
)
from tinydsm.protocol.log import boot_line

from .development import Development, Row
from .metrics import mean_fitness

__all__ = ["Cut", "PowerCutRun", "accepts_image", "completed_ms", "format_cuts", "MAX_POWER_CUTS", "OVERTIME_MINUTES"]

#: A cut comes after 1 to MAX_GAP snapshot writes (uniform).
MAX_GAP = 3
#: The most cuts one run takes (--power-cuts).
MAX_POWER_CUTS = 10_000
#: How long past the experiment's minutes a run may go on for its cuts and its completion.
OVERTIME_MINUTES = 60.0
_STREAM = 0x5043_5554  # "PCUT": the cut schedule's draws never share the agent's or the world's


def accepts_image(robot: RobotConfig, image: bytes) -> bool:
    """The image check of a snapshot: ``Agent.from_image`` takes it."""
    try:
        Agent.from_image(robot, image)
    except (ImageError, ValueError, IndexError):
        return False
    return True


@dataclass(frozen=True)
class Cut:
    """One power cut and what it cost."""

    at_ms: int  #: world time of the cut
    step: int  #: steps the agent had made when the power went
    write: int  #: which snapshot write (0-based) was cut
    op: str  #: "erase" or "program"
    point: int  #: pages erased, or the byte programmed, when it went
    #: the page of the slot (0 holds the header, programmed last) the cut operation began at
    page: int
    boot: str  #: the boot line
    restored_step: int  #: the step count of the image booted (0 for a clean start)
    steps_lost: int
    fitness_lost: float  #: mean fitness before the cut minus after the boot


@dataclass
class PowerCutRun:
    """``Development`` of ``robot`` with a flash store and ``cuts`` power cuts from ``seed``."""

    robot: RobotConfig
    experiment: ExperimentConfig
    cuts: int
    agent: str = "python"
    done: list[Cut] = field(default_factory=list)
    writes: int = 0  #: snapshot writes begun
    saved: int = 0  #: snapshot writes completed

    def __post_init__(self) -> None:
        # with no cut asked, the run is the experiment's (the wear figures' uninterrupted hour)
        cap = min(self.experiment.minutes + OVERTIME_MINUTES, MAX_MINUTES) if self.cuts else self.experiment.minutes
        self.dev = Development(self.robot, replace(self.experiment, minutes=cap), self.agent)
        self.end_ms = 0  #: world time of the last step run (past the minutes when cuts or E were due)
        #: the end of the step under way at the minutes, where a run without cuts stops too
        self.minutes_end_ms: int | None = None
        image = bytes(self.dev.agent.memory.sram)
        self.flash = Flash()
        self.store = Store(self.flash, robot_geometry(self.robot, len(image)), self.dev.agent.state.get("plan_hash"),
                           lambda img: accepts_image(self.robot, img))
        self.store.boot()
        self.policy = SnapshotPolicy(self.robot.persist.every_steps)
        self._rng = random.Random(self.experiment.seed ^ _STREAM)
        self._next_cut = self._gap() if self.cuts else -1
        self.dev.after_step = self._after_step

    def _gap(self) -> int:
        return self.writes + self._rng.randint(1, MAX_GAP) - 1

    def rows(self, on_step=None) -> list[Row]:
        """The development's rows: to the experiment's minutes, then on until every cut is made
        and E is every skill (or OVERTIME_MINUTES more have passed)."""
        out: list[Row] = []
        n = len(self.robot.skills)
        for row in self.dev.rows(on_step):
            out.append(row)
            self.end_ms = row["t_end_ms"]
            if self.minutes_end_ms is None and self.end_ms >= self.experiment.duration_ms:
                self.minutes_end_ms = self.end_ms
            if (self.end_ms >= self.experiment.duration_ms and len(self.done) >= self.cuts
                    and row["E"] == n):
                break
        return out

    @property
    def overtime_ms(self) -> int:
        """How long the run went on past the experiment's minutes."""
        return max(0, self.end_ms - self.experiment.duration_ms)

    def _after_step(self, res: StepResult) -> None:
        if not self.policy.due(res.events):
            return
        agent = self.dev.agent
        image = bytes(agent.memory.sram)
        cut, slot = None, self.store.target()  # the slot this save writes
        if self.writes == self._next_cut and len(self.done) < self.cuts:
            points = save_points(self.store)
            op, point = points[self._rng.randrange(len(points))]
            cut = PowerCut(op, point, self._rng.getrandbits(32))
        self.flash.arm(cut)
        self.flash.log = []
        self.writes += 1
        try:
            self.store.save(image)
        except PowerLost:
            op, offset = self.flash.log[-1]
            self._reboot(res, cut, op, (offset - self.store.geo.slot_offset(slot)) // PAGE)
            self._next_cut = self._gap()
            return
        finally:
            self.flash.arm(None)
        self.saved += 1
        self.policy.saved()

    def _reboot(self, res: StepResult, cut: PowerCut, op: str, page: int) -> None:
        before = self.dev.agent
        f_before = mean_fitness([q16_to_float(before.fitness_of(i)) for i in range(before.kg.n)])
        boot = self.store.boot()
        if boot.image is None:
            after = _agent(self.robot, self.agent, seed=self.experiment.seed)
        else:
            after = _agent(self.robot, self.agent, image=boot.image)
        self.dev.agent = after
        self.policy.saved()  # the booted image is the one in flash
        f_after = mean_fitness([q16_to_float(after.fitness_of(i)) for i in range(after.kg.n)])
        self.done.append(Cut(at_ms=self.dev.world.time_ms, step=before.step_count, write=self.writes - 1, op=op,
                             point=cut.point, page=page, boot=boot_line(boot), restored_step=after.step_count,
                             steps_lost=before.step_count - after.step_count, fitness_lost=f_before - f_after))

    def report(self) -> dict:
        return {"cuts": [asdict(c) for c in self.done], "cuts_asked": self.cuts, "writes": self.writes,
                "saved": self.saved, "steps_lost": sum(c.steps_lost for c in self.done),
                "slots": self.store.geo.slots, "store_offset": self.store.geo.offset,
                "minutes": self.experiment.minutes, "overtime_min": self.overtime_ms / 60_000,
                "overtime_cap_min": OVERTIME_MINUTES}


def _agent(robot: RobotConfig, kind: str, *, seed: int = 0, image: bytes | None = None):
    if kind == "native":
        from tinydsm.toolchain.native import NativeAgent

        return NativeAgent(robot, seed) if image is None else NativeAgent.from_image(robot, image)
    return Agent(robot, seed) if image is None else Agent.from_image(robot, image)


def completed_ms(robot: RobotConfig, rows: list[Row]) -> int | None:
    """The world time at which every skill was first learned (E = number of skills), or None."""
    n = len(robot.skills)
    return next((r["t_end_ms"] for r in rows if r["E"] == n), None)


def format_cuts(run: PowerCutRun, rows: list[Row]) -> str:
    """The cuts as a table, and whether development completed with what was kept."""
    boot_width = max([40, *(len(c.boot) for c in run.done)])
    lines = [f"power cuts: {len(run.done)} of {run.cuts} during {run.writes} snapshot writes "
             f"({run.saved} completed; {run.store.geo.slots} slots of {run.store.geo.slot_bytes} B)",
             f"   t min  step  write  {'cut at':<23}  {'boot':<{boot_width}} steps lost  f lost"]
    for c in run.done:
        where = (f"erased {c.point} of {SECTOR // PAGE} pages" if c.op == "erase"
                 else f"program page {c.page} byte {c.point}")
        f_lost = round(c.fitness_lost, 3) + 0.0  # -0.0004 rounds to 0.000, shown without a sign
        lines.append(f"  {c.at_ms / 60_000:6.2f} {c.step:5d} {c.write:6d}  {where:<23}  {c.boot:<{boot_width}} "
                     f"{c.steps_lost:10d}  {f_lost:6.3f}")
    done = completed_ms(run.robot, rows)
    n = len(run.robot.skills)
    if run.overtime_ms:
        complete = len(run.done) >= run.cuts and rows and rows[-1]["E"] == n
        if complete and run.end_ms == run.minutes_end_ms:  # nothing was due: the minutes' last step ran over
            why = f"in the step under way at them, as a run without cuts does (every cut made and E = {n} by then)"
        else:
            why = (f"until every cut was made and E = {n}" if complete
                   else f"until its cap of {OVERTIME_MINUTES:g} min more")
        lines.append(f"ran {run.overtime_ms / 60_000:.2f} min past its {run.experiment.minutes:g} min, {why}")
    lines.append(f"development completed (E = {n}) at {done / 60_000:.2f} min with what was kept" if done is not None
                 else f"development did not complete (E = {rows[-1]['E'] if rows else 0} of {n})")
    return "\n".join(lines)
