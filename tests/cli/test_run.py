"""``tinydsm run``: the trace, the plot and the summary of one development run."""

from __future__ import annotations

import contextlib
import io
import json
from importlib import resources

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tinydsm.cli import main
from tinydsm.cli.commands.common import RESULTS_MANIFEST

pytestmark = pytest.mark.slow


def test_run_writes_a_trace_row_per_interaction_a_plot_and_a_summary(tmp_path, capsys):
    assert main(["run", "--minutes", "3", "--seed", "5", "--learner", "q", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    rows = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
    assert rows and [r["step"] for r in rows] == list(range(len(rows)))
    first = rows[0]
    for key in ("t_ms", "selected", "skills", "E", "command", "pose_start", "pose_end", "true_pose",
                "events", "mem_in_use", "N_max", "H", "f_mean"):
        assert key in first
    assert set(first["skills"]["AML"]) == {"n", "p", "d", "m", "f"}
    assert any("discovered:AML" in e for e in first["events"])
    assert all(a["t_ms"] < b["t_ms"] for a, b in zip(rows, rows[1:]))
    assert (tmp_path / "development.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["learner"] == "q" and summary["steps"] == len(rows)
    assert "discovered" in out and "reached f_thr" in out


def test_run_of_a_robot_without_motors_has_no_masterable_skills(tmp_path, capsys):
    cfg = tmp_path / "still.toml"
    text = (__import__("importlib.resources", fromlist=["files"]).files("tinydsm")
            .joinpath("configs/millirobot.toml").read_text())
    cfg.write_text(text.replace('actuators = ["m1", "m2"]\n\n# The generic', 'actuators = []\n\n# The generic', 1))
    assert main(["run", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 0
    assert "no masterable skills" in capsys.readouterr().out
    assert not (tmp_path / "o").exists()


THREE_MOTORS = """name = "tribot"
[sas]
sensors = ["pose"]
actuators = ["m1", "m2", "m3"]
[kg.sensors]
pose = "pose"
[kg.actuators]
m1 = "motor"
m2 = "motor"
m3 = "motor"
[[skills]]
name = "AML"
kind = "atomic_linear"
sensors = ["pose"]
actuators = ["m1", "m2"]
"""
LAMP = THREE_MOTORS.replace('m3 = "motor"', 'm3 = "lamp"').replace("[sas]", """[types.actuators.lamp]
hold = "latch"
command = { duty = { format = "q16", range = [0.0, 1.0] }, tau_ms = { format = "int", range = [0, 8000] } }
[sas]""")
SONAR = """name = "sonarbot"
[types.sensors.sonar]
source = "adc"
reasoner = "scalar"
packet = { d = { format = "q16", range = [0.0, 4095.0] } }
[sas]
sensors = ["pose", "range"]
actuators = ["m1", "m2"]
[kg.sensors]
pose = "pose"
range = "sonar"
[kg.actuators]
m1 = "motor"
m2 = "motor"
[[skills]]
name = "AML"
kind = "atomic_linear"
sensors = ["pose"]
actuators = ["m1", "m2"]
"""


@pytest.mark.parametrize("text, problem", [
    (THREE_MOTORS, "sas.actuators: the simulated body drives two wheels, so it takes at most 2 motors, got 3"),
    (LAMP, "sas.actuators[2] = 'm3': actuator m3 is of type 'lamp' (kg.actuators), which the simulated world "
           "has no model of (it simulates motor, led)"),
    (SONAR, "sas.sensors[1] = 'range': sensor range is of type 'sonar' (kg.sensors), which the simulated world "
            "has no model of (it simulates pose, brightness)"),
])
@pytest.mark.parametrize("command", [["run", "--minutes", "1"], ["verify", "--minutes", "1"]])
def test_a_body_the_world_cannot_simulate_is_refused_with_one_line(tmp_path, capsys, text, problem, command):
    """A user's robot that generate builds firmware for (three motors, a type of its own) but the
    simulated world cannot carry is bad input for the commands that run it in the world."""
    cfg = tmp_path / "robot.toml"
    cfg.write_text(text)
    assert main([*command, "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err == f"tinydsm {command[0]}: error: {problem}\n"
    assert not (tmp_path / "o").exists()


def test_run_over_the_pool_says_so_and_records_the_scope(tmp_path, capsys):
    assert main(["run", "--minutes", "2", "--health", "pool", "--out", str(tmp_path / "pool")]) == 0
    assert "(Nmax over the pool, H over the skills discovered so far)" in capsys.readouterr().out
    assert main(["run", "--minutes", "2", "--out", str(tmp_path / "kg")]) == 0
    assert "over the pool" not in capsys.readouterr().out
    pool, kg = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("pool", "kg"))
    assert (pool["health"], kg["health"]) == ("pool", "kg")
    # the same decisions: only the health metrics differ
    trace = {d: [json.loads(x) for x in (tmp_path / d / "trace.jsonl").read_text().splitlines()]
             for d in ("pool", "kg")}
    assert [r["selected"] for r in trace["pool"]] == [r["selected"] for r in trace["kg"]]
    assert all(k["N_max"] >= p["N_max"] for p, k in zip(trace["pool"], trace["kg"]))
    assert any(k["N_max"] > p["N_max"] for p, k in zip(trace["pool"], trace["kg"]))


def test_an_experiment_file_sets_the_health_scope(tmp_path, capsys):
    exp = tmp_path / "exp.toml"
    exp.write_text('minutes = 1\nhealth = "pool"\n')
    assert main(["run", "--experiment", str(exp), "--out", str(tmp_path / "o")]) == 0
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["health"] == "pool"
    exp.write_text('minutes = 1\nhealth = "everything"\n')
    assert main(["run", "--experiment", str(exp), "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "health" in err and "everything" in err and "Traceback" not in err
    assert not (tmp_path / "bad").exists()


def test_the_native_agent_writes_the_same_trace_and_image(tmp_path):
    for agent in ("python", "native"):
        assert main(["run", "--minutes", "2", "--agent", agent, "--out", str(tmp_path / agent)]) == 0
    for name in ("trace.jsonl", "image.bin"):
        assert (tmp_path / "python" / name).read_bytes() == (tmp_path / "native" / name).read_bytes()


def test_a_run_resumed_from_its_image_continues_from_its_step(tmp_path):
    assert main(["run", "--minutes", "2", "--out", str(tmp_path / "a")]) == 0
    steps = len((tmp_path / "a" / "trace.jsonl").read_text().splitlines())
    image = tmp_path / "a" / "image.bin"
    for agent in ("python", "native"):
        assert main(["run", "--minutes", "1", "--resume", str(image), "--agent", agent,
                     "--out", str(tmp_path / f"b-{agent}")]) == 0
    rows = [json.loads(line) for line in (tmp_path / "b-python" / "trace.jsonl").read_text().splitlines()]
    assert rows[0]["step"] == steps  # the image's step counter goes on
    assert (tmp_path / "b-python" / "trace.jsonl").read_bytes() == (tmp_path / "b-native" / "trace.jsonl").read_bytes()


@pytest.mark.parametrize("corrupt, key", [
    (lambda b: b[:-8], "image"),  # another size
    (lambda b: b[:4] + bytes([b[4] ^ 1]) + b[5:], "image.version"),
    (lambda b: bytes(len(b)), "image.magic"),
])
def test_an_image_of_another_size_or_version_is_refused_with_one_line(tmp_path, capsys, corrupt, key):
    assert main(["run", "--minutes", "0.2", "--out", str(tmp_path / "a")]) == 0
    bad = tmp_path / "bad.bin"
    bad.write_bytes(corrupt((tmp_path / "a" / "image.bin").read_bytes()))
    capsys.readouterr()
    assert main(["run", "--resume", str(bad), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"tinydsm run: error: --resume = '{bad}': {key} = ")
    assert not (tmp_path / "b").exists()


def test_an_image_of_another_config_is_refused(tmp_path, capsys):
    assert main(["run", "--minutes", "0.2", "--out", str(tmp_path / "a")]) == 0
    other = tmp_path / "other.toml"  # the same layout, another threshold: only the plan hash differs
    other.write_text(resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
                     .replace("f_threshold = 0.95", "f_threshold = 0.9"))
    capsys.readouterr()
    assert main(["run", "--config", str(other), "--resume", str(tmp_path / "a" / "image.bin"),
                 "--out", str(tmp_path / "b")]) == 2
    assert "image.plan_hash" in capsys.readouterr().err


# --- a corrupt image: one line naming the record and field, exit 2, nothing written ---------


@pytest.fixture(scope="module")
def saved_images(tmp_path_factory):
    """Two runs' images, after 3 min (learners held) and 8 min (move skills created), each with
    the model's view of where its records are."""
    from tinydsm.model.agent import Agent
    from tinydsm.config.robot import load_robot

    images = []
    for minutes in ("3", "8"):
        out = tmp_path_factory.mktemp("saved")
        assert main(["run", "--minutes", minutes, "--out", str(out)]) == 0
        image = (out / "image.bin").read_bytes()
        images.append((image, Agent.from_image(load_robot(), image)))
    return images


@pytest.fixture(scope="module")
def saved_image(saved_images):
    return saved_images[-1]


def _at(agent, what: str) -> tuple[int, int] | None:
    """(offset, size) of the field ``what``, e.g. "AML/state.fitness" or "agent/kg.edge_start[1]";
    None when the image holds no such record."""
    record, field = what.split(".")
    if record.startswith("LIVE/"):  # a skill whose learner is held
        live = [s.spec.name for s in agent.slots if s is not None and s.learner is not None]
        if not live:
            return None
        record = live[0] + record[4:]
    index = int(field[field.index("[") + 1:-1]) if "[" in field else 0
    field = field.split("[")[0]
    if "/" in record and record.split("/")[0] in agent.kg.names:
        name, part = record.split("/")
        slot = agent.slots[agent.kg.names.index(name)]
        if slot is None:
            return None
        rec = getattr(slot, part)
    else:
        rec = {"agent/state": agent.state, "agent/kg": agent.kg_rec, "agent/kg_work": agent.kg_work,
               "sas/command": agent.cmd_buf, "agent/skills": agent.table}[record]
    f = rec.layout.field(field)
    return rec.base + f.offset + index * f.type.size, f.type.size


#: (field, value written, what the one line must name)
CORRUPTIONS = [
    ("AML/state.fitness", -20223, "skill:AML/state.fitness"),  # the fitness of a run that "succeeded"
    ("AML/state.params[0]", 70_000, "skill:AML/state.params[0]"),  # a force past 1
    ("ML/state.params[0]", 9_000, "skill:ML/state.params"),  # a tau past its range (k = 1: no index)
    ("agent/kg.edge_start[1]", 7, "agent/kg.edge_start[1]"),
    ("agent/kg_work.visited[0]", 1, "agent/kg_work.visited[0]"),
    ("sas/command.tau_ms[1]", 9_000, "sas/command.tau_ms[1]"),
    ("ML/sched.novelty", -1, "skill:ML/scheduler.novelty"),
    ("LIVE/learner.temperature", 0, "/learner.temperature"),
    ("agent/state.rng[0]", 0, None),  # with the three others zeroed below
]


@pytest.mark.parametrize("agent", ["python", "native"])
@pytest.mark.parametrize("what, value, key", CORRUPTIONS)
def test_a_corrupt_image_is_refused_with_one_line_naming_the_field(tmp_path, capsys, saved_images, agent, what,
                                                                 value, key):
    image, view = next((i, v) for i, v in reversed(saved_images) if _at(v, what) is not None)
    bad = bytearray(image)
    at, size = _at(view, what)
    bad[at:at + size] = (value % (1 << 8 * size)).to_bytes(size, "little")
    if what.startswith("agent/state.rng"):
        bad[at:at + 16] = bytes(16)
        key = "agent/state.rng"
    path = tmp_path / "bad.bin"
    path.write_bytes(bytes(bad))
    capsys.readouterr()
    assert main(["run", "--minutes", "0.2", "--resume", str(path), "--agent", agent,
                 "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and (f"image.{key}" in err[0] if key[0] != "/" else key in err[0]), err
    assert not (tmp_path / "b").exists()


def test_a_handle_pointing_outside_the_image_is_refused(tmp_path, capsys, saved_image):
    image, view = saved_image
    bad = bytearray(image)
    at = view.table.base  # skill 0s state handle  # ML's state handle: the first field of its SkillHandle
    bad[at:at + 4] = (len(image) + 64).to_bytes(4, "little")
    (tmp_path / "bad.bin").write_bytes(bytes(bad))
    for agent in ("python", "native"):
        capsys.readouterr()
        assert main(["run", "--resume", str(tmp_path / "bad.bin"), "--agent", agent,
                     "--out", str(tmp_path / "b")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "image.agent/skills.skill[0].state (AML)" in err[0], err
    assert not (tmp_path / "b").exists()


def test_a_runtime_refusal_during_a_resumed_run_is_one_line_too(tmp_path, capsys, saved_image, monkeypatch):
    """Were a step of the runtime to refuse an image both checks passed, the run says so in one
    line, exit 2, and writes nothing."""
    from tinydsm.toolchain import native

    def refuse(self, io):
        raise native.NativeError(72, "dsm_step")

    monkeypatch.setattr(native.NativeAgent, "step", refuse)
    path = tmp_path / "image.bin"
    path.write_bytes(saved_image[0])
    capsys.readouterr()
    assert main(["run", "--minutes", "0.2", "--resume", str(path), "--agent", "native",
                 "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--resume" in err[0] and "runtime code 72 (CORRUPT)" in err[0], err
    assert not (tmp_path / "b").exists()


@settings(max_examples=6, deadline=None)
@given(flips=st.lists(st.tuples(st.integers(0, 10**6), st.integers(1, 255)), min_size=1, max_size=3),
       agent=st.sampled_from(["python", "native"]))
def test_byte_flips_give_exit_2_with_one_line_or_a_run(tmp_path_factory, saved_image, flips, agent):
    image, _ = saved_image
    tmp = tmp_path_factory.mktemp("flips")
    bad = bytearray(image)
    for at, x in flips:
        bad[at % len(bad)] ^= x
    (tmp / "bad.bin").write_bytes(bytes(bad))
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["run", "--minutes", "0.1", "--resume", str(tmp / "bad.bin"), "--agent", agent,
                   "--out", str(tmp / "b")])
    if rc == 2:
        lines = err.getvalue().strip().splitlines()
        assert len(lines) == 1 and "image" in lines[0], lines
        assert not (tmp / "b").exists()
    else:
        assert rc == 0 and (tmp / "b" / "image.bin").exists()


@pytest.mark.parametrize("cuts", ["0", "1"])
def test_the_wrote_line_names_every_file_the_run_wrote(tmp_path, capsys, cuts):
    out = tmp_path / "o"
    assert main(["run", "--minutes", "0.5", "--power-cuts", cuts, "--out", str(out)]) == 0
    line = capsys.readouterr().out.splitlines()[-1]
    assert line.startswith("wrote ")
    assert sorted(line.removeprefix("wrote ").split(", ")) == sorted(
        str(p) for p in out.iterdir() if p.name != RESULTS_MANIFEST)
