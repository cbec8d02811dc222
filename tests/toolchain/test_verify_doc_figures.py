"""The figures docs/verify.md quotes: verify's defaults, hypothesis's deadline, the cut points of
`assert_store_identical`, and the slots of its own example robot, each read from the definition it
quotes. (The example run as written: test_verify.py; the target's costs: test_verify_target.py.)"""

from __future__ import annotations

import re
from pathlib import Path

from tinydsm.config.robot import load_robot
from tinydsm.model import persist

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "verify.md").read_text()
TEXT = " ".join(DOC.split())


def test_the_command_lines_comments_are_verify_s_defaults():
    from tinydsm.cli import build_parser
    from tinydsm.config.experiment import ExperimentConfig

    verify = next(a for a in build_parser(["verify"])._actions if a.dest == "command").choices["verify"]
    default = {a.dest: a.default for a in verify._actions}
    minutes = ExperimentConfig().minutes if default["minutes"] is None else default["minutes"]
    assert (f"tinydsm verify --config myrobot.toml # seed {default['first_seed']}, {minutes:g} simulated minutes"
            in TEXT and default["seeds"] == 1)
    assert f"--seeds 10 --minutes 5 # seeds {default['first_seed']} to 10" in TEXT


def test_hypothesis_s_default_deadline_is_the_one_quoted():
    from hypothesis import settings

    ms = settings.get_profile("default").deadline.total_seconds() * 1000  # the suite loads its own profile
    assert f"so hypothesis's default deadline ({ms:g} ms) would fail it as flaky" in TEXT


def test_a_cut_s_points_are_the_store_s():
    pages = persist.SECTOR // persist.PAGE
    assert persist.ERASE_POINTS == pages + 1
    assert (f"cut after `point` pages of an erase (0 to {pages}) or at byte `point` of a program "
            f"(0 to {persist.PAGE - 1})") in TEXT


def test_the_example_robot_s_slots_are_its_geometry(tmp_path):
    from tinydsm.model.agent import memory_map

    (toml,) = re.findall(r"```toml\n(.*?)```", DOC, re.S)
    (tmp_path / "myrobot.toml").write_text(toml)
    robot = load_robot(tmp_path / "myrobot.toml")
    image = len(memory_map(robot).sram)
    g = persist.robot_geometry(robot, image)
    words = {3: "three", 4: "four", 5: "five", 6: "six"}
    assert (f"`{robot.name}`'s {image}-byte image makes {g.slot_bytes}-byte slots, {words[g.per_group]} to a sector "
            f"(`tinydsm.model.persist.robot_geometry`), which leaves the last "
            f"{persist.SECTOR - g.per_group * g.slot_bytes} bytes of each sector unused") in TEXT
    assert f"`{robot.name}, seed 17: diverged at step 12: ...`" in TEXT and f"store of {robot.name}: write 3:" in TEXT
