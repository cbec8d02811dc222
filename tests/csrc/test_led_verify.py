"""Lighting skills (a brightness sensor, a latched LED) develop identically in the model and the
C++ runtime: examples/led-robot.toml and examples/millirobot-led.toml in lockstep, in the
simulated light (sim/light.py, World.for_robot) and in the test double of an LED
(tests/led_world.py), the images compared after every step."""

from __future__ import annotations

from pathlib import Path

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.model.agent import Agent
from tinydsm.toolchain.verify import lockstep

from tests.led_world import FixedReading, LedWorld

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("world", ["light", "double"])
@pytest.mark.parametrize("name, minutes", [("led-robot", 2.0), ("millirobot-led", 3.0)])
def test_the_lighting_robots_are_identical_in_cpp(name, minutes, world):
    robot = load_robot(EXAMPLES / f"{name}.toml")
    run = lockstep(robot, 3, minutes, world=LedWorld(robot, 3) if world == "double" else None)
    assert run.divergence is None, run.divergence
    assert run.steps > 50


def test_a_bad_brightness_reading_is_refused_in_both():
    """A packet outside the type's [0, 4095] counts never reaches the reasoner, in C++ as in Python."""
    robot = load_robot(EXAMPLES / "led-robot.toml")

    class Glare(LedWorld):
        def read_scalar(self, sensor):
            p = super().read_scalar(sensor)
            return type(p)(5000 << 16, p.seq) if p.seq % 7 == 3 else p

    run = lockstep(robot, 4, 1.0, world=Glare(robot, 4))
    assert run.divergence is None, run.divergence
    agent, world = Agent(robot, 4), Glare(robot, 4)
    events = [e for _ in range(40) for e in agent.step(world).events]
    assert "bad_pose:LB" in events and agent.state.get("bad_poses") > 0


@pytest.mark.parametrize("end, by", [("lo", -1), ("lo", 0), ("hi", 0), ("hi", 1)])
def test_a_scalar_packet_is_taken_up_to_both_ends_of_its_range_and_refused_past_them_in_both(end, by):
    """agent.cpp read_scalar's lo <= value <= hi is the model's: every packet at an end of the
    brightness type's range, or one past it, in lockstep (the model's side of it:
    tests/model/test_lighting.py)."""
    robot = load_robot(EXAMPLES / "led-robot.toml")
    field = robot.sensor_type("light").packet[0]
    value = getattr(field, end) + by
    run = lockstep(robot, 3, 0.2, world=FixedReading(robot, 3, value))
    assert run.divergence is None, run.divergence
    agent = Agent(robot, 3)
    agent.step(FixedReading(robot, 3, value))
    assert (agent.state.get("bad_poses") == 0) == (by == 0) and run.steps > 1


@pytest.mark.parametrize("value, ok", [(1 << 16, True), (0, True), (-1, False), ((1 << 16) + 1, False)])
def test_an_led_command_outside_its_duty_range_is_refused_in_both(value, ok):
    """The CommandBuffer holds each actuator's last command within its type's range (0 included)."""
    from tinydsm.model.errors import ImageError
    from tinydsm.toolchain import native_build

    robot = load_robot(EXAMPLES / "led-robot.toml")
    agent = Agent(robot, 1)
    agent.cmd_buf.set("value", value, 0)
    image = bytes(agent.memory.sram)
    native = native_build.load(robot)
    buf = native.ffi.from_buffer("uint8_t[]", bytearray(image))
    assert (native.lib.dsm_check_image(buf, len(image)) == 0) == ok
    if ok:
        Agent.from_image(robot, image)
    else:
        with pytest.raises(ImageError, match="sas/command.value"):
            Agent.from_image(robot, image)


SERVO = """name = "arm"

[types.sensors.lux]
source = "adc"
reasoner = "scalar"
packet = { b = { format = "q16", range = [0.0, 4095.0] } }

[types.actuators.servo]
hold = "latch"
command = { angle = { format = "q16", range = [-180.0, 180.0] }, tau_ms = { format = "int", range = [0, 2000] } }

[sas]
sensors = ["light"]
actuators = ["joint"]

[kg.sensors]
light = "lux"

[kg.actuators]
joint = "servo"

[[skills]]
name = "REACH"
sensors = ["light"]
actuators = ["joint"]
learn = { a = [-90.0, 90.0] }
constants = { target = 2800.0, range = 1000.0 }
command = { joint = { angle = "a", tau_ms = 300 } }
fitness = { t = ["target"], r = ["range"], o = ["b"] }
"""


class ServoWorld:
    """A world of the user's own (docs/skills.md, "A type of your own"): an arm on a servo turns a
    light sensor towards a lamp at -30 degrees; the sensor reads 3000 (1 - |angle + 30| / 180)
    counts, give or take 2. The angle latches, as the servo type says."""

    def __init__(self, seed: int) -> None:
        from tinydsm.model.rng import STREAM_WORLD, Rng

        self.angle, self.time_ms, self._seq, self._rng = 0, 0, 0, Rng(seed, STREAM_WORLD)

    def read_scalar(self, sensor: int):
        from tinydsm.model.sas import ScalarPacket

        b = int(3000 * max(0.0, 1 - abs(self.angle / 65536 + 30) / 180)) + self._rng.below(5) - 2
        self._seq += 1
        return ScalarPacket(max(0, min(4095, b)) << 16, self._seq - 1)

    def read_pose(self):
        raise RuntimeError("no pose sensor")

    def execute(self, action) -> None:
        self.angle = action[0].value
        self.time_ms += max(c.tau_ms for c in action) + 50

    def reset_if_near_wall(self) -> bool:
        return False

    def add_payload(self, grams: float) -> None:
        pass


def _servo(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(SERVO)
    return load_robot(path)


@pytest.mark.parametrize("learner", ["sa", "q", "random"])
def test_users_types_in_a_world_of_their_own_are_identical_in_cpp(tmp_path, learner):
    """A sensor and an actuator of the user's types: the simulated world refuses them
    (docs/skills.md); assert_identical takes the user's world. The sensor is read as its type's
    reasoner says (a scalar), never as the pose."""
    from tinydsm.model.errors import ConfigError
    from tinydsm.sim.world import World
    from tinydsm.toolchain.verify import assert_identical

    robot = _servo(tmp_path).with_learner(learner)
    with pytest.raises(ConfigError, match="of type 'servo' .*which the simulated world has no model of"):
        World.for_robot(robot, 1)
    world = ServoWorld(2)
    angles: list[int] = []
    execute = world.execute
    world.execute = lambda action: (angles.append(action[0].value), execute(action))
    run = assert_identical(robot, seed=2, minutes=2.0, world=world)
    assert run.steps > 100
    assert min(angles) < 0  # negative Q16.16 commands of a type of its own


def test_the_image_of_a_users_actuator_type_is_checked_against_its_own_range(tmp_path):
    """A servo's -30 degrees lies outside a motor's [-1, 1]: the image check of both sides holds the
    CommandBuffer to the servo's [-180, 180], so the image resumes and a snapshot of it is written."""
    from tinydsm.experiments.power_cuts import accepts_image
    from tinydsm.toolchain import native_build

    robot = _servo(tmp_path)
    agent, world = Agent(robot, 2), ServoWorld(2)
    while world.angle > -(1 << 16):
        agent.step(world)
    image = bytes(agent.memory.sram)
    assert Agent.from_image(robot, image).step_count == agent.step_count and accepts_image(robot, image)
    native = native_build.load(robot)
    assert native.lib.dsm_check_image(native.ffi.from_buffer("uint8_t[]", bytearray(image)), len(image)) == 0


@pytest.mark.parametrize("value, ok", [(0, True), (5 << 16, True), (-1, False), ((170 << 16) + 1, False)])
def test_a_users_actuator_whose_range_excludes_0_holds_0_and_its_range_in_both(tmp_path, value, ok):
    """A servo whose angle range is [10, 170] degrees: its CommandBuffer entry starts at 0 (the
    zeroed image), so both image checks take [min(lo, 0), max(hi, 0)], 0 up to 170 degrees
    (image_check.sas; the generator's ActuatorSpec row, codegen/config.py)."""
    from tinydsm.model.errors import ImageError
    from tinydsm.toolchain import native_build

    path = tmp_path / "arm.toml"
    path.write_text(SERVO.replace("range = [-180.0, 180.0]", "range = [10.0, 170.0]")
                    .replace("learn = { a = [-90.0, 90.0] }", "learn = { a = [20.0, 160.0] }"))
    robot = load_robot(path)
    assert robot.actuator_type("joint").command[0].lo == 10 << 16
    agent = Agent(robot, 1)
    agent.cmd_buf.set("value", value, 0)
    image = bytes(agent.memory.sram)
    native = native_build.load(robot)
    assert (native.lib.dsm_check_image(native.ffi.from_buffer("uint8_t[]", bytearray(image)), len(image)) == 0) == ok
    if ok:
        Agent.from_image(robot, image)
    else:
        with pytest.raises(ImageError, match="sas/command.value"):
            Agent.from_image(robot, image)


def test_the_store_of_a_robot_with_users_types_is_identical_in_cpp(tmp_path):
    """assert_store_identical takes the user's world as assert_identical does: the servo robot's
    snapshots (servo commands beyond a motor's range among them) go through both stores, a cut one too."""
    from tinydsm.experiments.store_lockstep import assert_store_identical

    robot = _servo(tmp_path)
    for writes, cut in ((3, None), (5, (1, 17)), (4, (0, 8))):
        assert assert_store_identical(robot, writes, cut, world=ServoWorld(3)) > writes


class Blackout(LedWorld):
    """The LED double until its ``after``-th brightness packet, every packet 0 from then on."""

    def __init__(self, robot, seed: int, after: int) -> None:
        super().__init__(robot, seed)
        self.after, self.reads = after, 0

    def read_scalar(self, sensor: int):
        p = super().read_scalar(sensor)
        self.reads += 1
        return type(p)(0, p.seq) if self.reads > self.after else p


def test_a_base_recheck_of_a_scalar_skill_reads_its_sensor_in_both(tmp_path):
    """recheck_base_after = 1 on the LED robot whose SHORT learns its tau on LB's duty (a base
    skill and a learner, as a move skill has): once the light fails, SHORT's f = 0 execution
    re-assesses LB, the end read by SHORT's brightness sensor as the start was (the robot has
    no pose sensor; agent.py and agent.cpp, _recheck_base), in lockstep."""
    text = (EXAMPLES / "led-robot.toml").read_text()
    short = 'command = { led = { duty = "LB.duty", tau_ms = 300 } }'
    assert text.count(short) == 1
    path = tmp_path / "led-recheck.toml"
    path.write_text(text.replace(short, 'learn = { tau = [100, 900] }\ncommand = { led = { duty = "LB.duty", tau_ms = "tau" } }')
                    + "\n[assessment]\nrecheck_base_after = 1\n")
    robot = load_robot(path)
    names = [s.name for s in robot.skills]
    lb, short_i = names.index("LB"), names.index("SHORT")
    assert robot.skills[short_i].base == "LB" and robot.skills[short_i].learner != "none"
    agent, world = Agent(robot, 3), Blackout(robot, 3, 600)
    for _ in range(400):
        res = agent.step(world)
        if res.selected == short_i and res.executed >> lb & 1:
            break
    assert res.selected == short_i and res.executed >> lb & 1, "SHORT never re-assessed LB"
    run = lockstep(robot, 3, 20.0, world=Blackout(robot, 3, 600))
    assert run.divergence is None, run.divergence
    assert run.steps > agent.step_count


def test_a_sequence_of_more_actions_than_the_default_buffers_is_identical_in_cpp():
    """SOS repeated 15 times: 270 actions in one step. The C++ side's replay buffer is sized
    from the robot (config.mailbox.target_mailbox, as the target image's mailbox is), not a fixed 256
    that made the step fail with ACTIONS_FULL, a divergence the runtime never had."""
    import tomllib

    from tinydsm.config.mailbox import target_mailbox
    from tinydsm.config.experiment import load_experiment
    from tinydsm.config.robot import parse_robot
    from tinydsm.experiments.development import Development

    doc = tomllib.loads((EXAMPLES / "led-robot.toml").read_text())
    next(s for s in doc["skills"] if s["name"] == "SOS")["repeat"] = 15
    robot = parse_robot(doc)
    assert target_mailbox(robot)[1] == 270
    rows = Development(robot, load_experiment(minutes=3.0, seed=1)).rows()
    assert [len(r["command"]) for r in rows if r["selected"] == "SOS"][:1] == [270]
    run = lockstep(robot, 1, 3.0)
    assert run.divergence is None, run.divergence


def test_an_assessment_at_f_thr_exactly_is_a_pass_of_the_mastery_history_in_both():
    """m of n: an assessment at f = f_thr counts as a pass (assessment.history_push's f >= f_thr).
    The LED double's readings are whole ADC counts, so its lighting skills' fitnesses repeat
    exactly: with f_thr set to one of them (65012 of 65536, from this world's own run), such
    assessments occur, and the two sides' histories, masks and images stay equal."""
    import dataclasses

    from tinydsm.model.assessment import AssessmentConfig

    base = load_robot(EXAMPLES / "led-robot.toml")
    f_thr = 65012
    robot = dataclasses.replace(base, assessment=AssessmentConfig(mastery_passes=2, mastery_window=3),
                                skills=tuple(dataclasses.replace(s, f_threshold=f_thr) for s in base.skills))
    agent, world = Agent(robot, 1), LedWorld(robot, 1)
    at_thr = sum(res.accepted and res.f_new == f_thr for res in (agent.step(world) for _ in range(100)))
    assert at_thr, "no assessment at f_thr exactly"
    run = lockstep(robot, 1, 1.0, world=LedWorld(robot, 1))
    assert run.divergence is None, run.divergence
    assert run.steps >= 100
