"""Lighting skills in the model: a scalar sensor read and reasoned (b, db), an LED commanded in
every action, LB learning its duty and SOS built on it (examples/led-robot.toml), in the test
double of an LED (tests/led_world.py; the light model is the world's, tinydsm/sim)."""

from __future__ import annotations

from pathlib import Path

from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import has_masterable_skills
from tinydsm.model.agent import Agent
from tinydsm.model.reasoner import observe_scalar
from tinydsm.model.sas import Command

from tests.led_world import FixedReading, LedWorld

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
LED_ROBOT = load_robot(EXAMPLES / "led-robot.toml")


def _learned_at(robot, seed: int, minutes: float) -> dict[str, int]:
    """The simulated ms at which each skill was first learned."""
    agent, world = Agent(robot, seed), LedWorld(robot, seed)
    at: dict[str, int] = {}
    while world.time_ms < minutes * 60_000:
        res = agent.step(world)
        world.reset_if_near_wall()
        for e in res.events:
            kind, _, name = e.partition(":")
            if kind == "learned":
                at.setdefault(name, world.time_ms)
    return at


def test_the_scalar_reasoner_is_the_end_value_and_its_change():
    assert observe_scalar(100 << 16, 350 << 16) == type(observe_scalar(0, 0))(350 << 16, 250 << 16)


def test_a_robot_with_an_led_and_no_motor_has_masterable_skills():
    assert has_masterable_skills(LED_ROBOT)


def test_lb_learns_its_duty_and_sos_follows_it():
    """The test double's LED: LB within 5 simulated minutes on every one of 10 seeds, SOS after it."""
    for seed in range(1, 11):
        at = _learned_at(LED_ROBOT, seed, 5.0)
        assert "LB" in at, seed
        assert "SOS" in at and at["SOS"] > at["LB"], (seed, at)


def test_an_action_commands_every_actuator_and_the_led_rests_in_a_motion_skill():
    robot = load_robot(EXAMPLES / "millirobot-led.toml")
    agent, world = Agent(robot, 2), LedWorld(robot, 2)
    widths, led_in_motion = set(), set()
    for _ in range(60):
        res = agent.step(world)
        world.reset_if_near_wall()
        widths |= {len(a) for a in res.actions}
        if robot.skills[res.selected].sensors == ("pose",):
            led_in_motion |= {a[2] for a in res.actions}
    assert widths == {3} and led_in_motion == {Command(0, 0)}


def test_the_lb_reading_sees_the_led_still_lit():
    """Latched: LB's end reading follows its own duty (the double's brightness is monotone in it)."""
    agent, world = Agent(LED_ROBOT, 5), LedWorld(LED_ROBOT, 5)
    for _ in range(20):
        res = agent.step(world)
        if LED_ROBOT.skills[res.selected].name == "LB":
            (cmd,) = res.actions[-1]
            b = agent.slots[res.selected].fit.get("o", 0) >> 16
            assert abs(b - world.ambient - world.span * cmd.value ** 2 // (1 << 32)) <= 2


def test_an_sos_lasts_what_docs_paper_notes_md_says():
    """docs/paper-notes.md, "Lighting skills": the 18 pulses and gaps of SOS last 7.2 s of light
    and dark (under 10 s), and one SOS takes 25.2 s in the simulated world (each step adds its
    turnaround)."""
    from tinydsm.config.experiment import load_experiment
    from tinydsm.experiments.development import Development
    from tinydsm.model.program import CONST

    taus = {s.name: s.program.commands[0][1] for s in LED_ROBOT.skills if s.program.commands}
    assert all(kind == CONST for kind, _ in taus.values())
    sos = LED_ROBOT.skill("SOS")
    signal_ms = sum(taus[step][1] for step in sos.steps) * sos.repeat
    rows = [r for r in Development(LED_ROBOT, load_experiment(minutes=2.0, seed=1)).rows() if r["selected"] == "SOS"]
    took = {r["t_end_ms"] - r["t_ms"] for r in rows}
    assert len(sos.steps) == 18 and len(took) == 1
    overhead = LED_ROBOT.world.overhead_ms
    assert took == {signal_ms + len(sos.steps) * overhead}
    text = " ".join((EXAMPLES.parent / "docs" / "paper-notes.md").read_text().split())
    assert f"an SOS of {len(sos.steps)} steps to stay under 10 s: {signal_ms / 1000:.1f} s of light and dark" in text
    assert (f"(`overhead_ms`, {overhead:,.0f} ms), so one SOS there takes {took.pop() / 1000:.1f} s") in text


def test_a_scalar_packet_is_taken_up_to_both_ends_of_its_range_and_refused_past_them():
    field = LED_ROBOT.sensor_type("light").packet[0]
    for value, ok in ((field.lo - 1, False), (field.lo, True), (field.hi, True), (field.hi + 1, False)):
        agent = Agent(LED_ROBOT, 3)
        res = agent.step(FixedReading(LED_ROBOT, 3, value))
        assert (agent.state.get("bad_poses") == 0) == ok and (f"bad_pose:{res.names[res.selected]}" in res.events) != ok
        assert [agent.pose_buf.get("valid", row) for row in (0, 2)] == [int(ok)] * 2, value
