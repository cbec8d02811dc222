"""The link's lockstep (tinydsm/link/lockstep.py) on a lighting robot's lines: the act line's
one command per actuator and the scalar lines' packets, which the model's reads take in turn.

The firmware here is the model itself behind the log lines (as tests/link/fake_firmware.py
is for the pose link): a development of examples/led-robot.toml in its light world, each
read and action printed as the firmware prints it, parsed back and replayed into a fresh
agent."""

from __future__ import annotations

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.link.lockstep import Attempt, Divergence, check_acts, check_step, model_step
from tinydsm.model.agent import Agent
from tinydsm.protocol.log import parse_line, render_line
from tinydsm.protocol.pwm import duty_level
from tinydsm.sim.world import World

ROBOT = load_robot("examples/led-robot.toml")
TOP = 6250


class _Printing:
    """The world's IO, each read and action printed as a line (the firmware's order)."""

    def __init__(self, agent: Agent, world: World, lines: list[str]) -> None:
        self.agent, self.world, self.lines, self.k = agent, world, lines, 0

    def read_pose(self):
        raise AssertionError("a lighting robot reads no pose")

    def read_scalar(self, sensor: int):
        p = self.world.read_scalar(sensor)
        self.lines.append(render_line("scalar", step=self.agent.step_count, sensor=sensor, seq=p.seq, value=p.value))
        return p

    def execute(self, action) -> None:
        cmds = {f"{n}{i}": v for i, c in enumerate(action)
                for n, v in zip(("force", "tau", "duty"), (c.value, c.tau_ms, duty_level(c.value, TOP)))}
        self.lines.append(render_line("act", step=self.agent.step_count, k=self.k, **cmds))
        self.k += 1
        self.world.execute(action)


def _steps(n: int):
    """n steps of the robot: each step's lines and its result."""
    agent, world = Agent(ROBOT, 1), World.for_robot(ROBOT, 1)
    for _ in range(n):
        lines: list[str] = []
        res = agent.step(_Printing(agent, world, lines))
        yield [parse_line(t) for t in lines], res


def _attempt(lines) -> Attempt:
    a = Attempt(n_actuators=len(ROBOT.sas_actuators))
    for line in lines:
        if line.tag == "scalar":
            a.scalar(line["step"], line)
        else:
            a.act(line)
    return a


def test_the_model_fed_the_scalar_lines_makes_the_firmware_s_steps():
    model = Agent(ROBOT, 1)
    for lines, res in _steps(40):
        assert sum(line.tag == "scalar" for line in lines) >= 2
        attempt = _attempt(lines)
        step = model.step_count
        mine, actions = model_step(ROBOT, model, attempt)
        check_acts(step, attempt, actions)
        assert (mine.step, mine.selected, mine.f_new) == (res.step, res.selected, res.f_new)
        check_step(step, parse_line(render_line(
            "step", step=res.step, skill=res.selected, f=res.f_new, learning=int(res.learning),
            accepted=int(res.accepted), actions=len(res.actions), force0=0, tau0=0, duty0=0, frames_ok=0, bad_crc=0,
            bad_length=0, skipped=0, overruns=0)), mine, 0)


def test_a_missing_scalar_line_or_an_act_line_of_another_width_is_a_divergence():
    lines, _ = next(_steps(1))
    last = max(i for i, line in enumerate(lines) if line.tag == "scalar")
    attempt = _attempt(lines[:last] + lines[last + 1:])  # the step's end reading not reported
    with pytest.raises(Divergence, match="scalar reads"):
        model_step(ROBOT, Agent(ROBOT, 1), attempt)
    wide = parse_line(render_line("act", step=0, k=0, force0=1, tau0=2, duty0=3, force1=4, tau1=5, duty1=6))
    with pytest.raises(Divergence, match="act line's commands is 2, the model's 1"):
        Attempt(n_actuators=1).act(wide)
