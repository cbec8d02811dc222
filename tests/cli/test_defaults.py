"""A default the command line shows is the one its dataclass takes, read from one definition
(tinydsm/link/defaults.py, tinydsm/sim/defaults.py, tinydsm/config/experiment.py), not a copy
beside it: a probe changes each definition and both ends must follow. And the parsers read them
without importing what the dataclasses' modules import (numpy, pymunk, serial, OpenCV)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: Run in a fresh interpreter: every definition is changed before its readers are imported (the
#: experiment's after its own module, which defines ExperimentConfig beside them), then each
#: parser's default and each dataclass's is printed.
_PROBE = r"""
import dataclasses, inspect, json
import tinydsm.config.experiment as experiment
import tinydsm.link.defaults as link
import tinydsm.sim.defaults as sim

minutes_object = experiment.DEFAULT_MINUTES
experiment.DEFAULT_MINUTES, experiment.DEFAULT_SEED = 14.5, 7919
link.SETTLE_MS, link.REPLAY_RATE_HZ = 151, 29.5
link.MARKER_DICTIONARY, link.MARKER_ID, link.MARKER_MM = "DICT_6X6_250", 7, 26.5
link.WORLD_MARKER_MM, link.WORLD_MARKER_POSE = 121.5, (1.5, -2.5, 90.0)
link.BOARD_SQUARES, link.BOARD_SQUARE_MM, link.BOARD_MARKER_MM = (9, 4), 31.5, 23.5
link.BOARD_DICTIONARY = "DICT_4X4_100"
sim.DEFAULT_RATE_HZ = 99

from tinydsm.hil.faults import LinkFaults
LinkFaults.rate = 0.125  # hil --link-faults reads the dataclass's own default (faults.py is light)

from tinydsm.cli import build_parser
from tinydsm.link.aruco import MarkerSetup
from tinydsm.link.calibrate import BoardSpec
from tinydsm.link.session import LinkSettings
from tinydsm.sim.camera import SimCamera

def parsed(*argv):
    return vars(build_parser([argv[0]]).parse_args(list(argv)))

def link_rate(*argv):  # link's --rate when not given: run() gives it (by --emulator), then stops at no --port
    from tinydsm.model.errors import UsageError

    args = build_parser(["link"]).parse_args(["link", "--source", "sim", *argv])
    try:
        args._run(args)
    except UsageError as exc:
        assert "--port" in str(exc), exc
    return args.rate

m, b, s = MarkerSetup(), BoardSpec(), LinkSettings()
print(json.dumps({
    "link": {k: parsed("link")[k] for k in ("settle_ms", "dictionary", "marker_id", "marker_mm", "world_marker_mm",
                                              "world_marker_at", "minutes", "seed")},
    "calibrate": {k: parsed("link", "calibrate")[k] for k in ("squares", "square_mm", "marker_mm", "dictionary")},
    "hil": {k: parsed("hil")[k] for k in ("rate", "link_faults")},
    "link_rate": [link_rate(), link_rate("--emulator", "board.sock")],
    "learners": parsed("learners")["minutes"], "square": [parsed("square")[k] for k in ("minutes", "seed")],
    "MarkerSetup": [m.dictionary, m.robot_id, m.robot_mm, m.world_mm, list(m.world_pose)],
    "BoardSpec": [list(b.squares), b.square_mm, b.marker_mm, b.dictionary],
    "LinkSettings": [s.settle_ms, s.rate_hz],
    "SimCamera": inspect.signature(SimCamera).parameters["rate_hz"].default,
    # ExperimentConfig was made before the change: its default must be the definition's object (a float,
    # not a cached small int, so a copy of it would be another object)
    "ExperimentConfig": dataclasses.fields(experiment.ExperimentConfig)[0].default is minutes_object,
}))
"""


def test_each_default_is_read_from_its_one_definition():
    out = subprocess.run([sys.executable, "-c", _PROBE], cwd=ROOT, capture_output=True, text=True, check=True)
    got = json.loads(out.stdout)
    assert got["link"] == {"settle_ms": 151, "dictionary": "DICT_6X6_250", "marker_id": 7, "marker_mm": 26.5,
                           "world_marker_mm": 121.5, "world_marker_at": "1.5,-2.5,90", "minutes": 14.5, "seed": 7919}
    assert got["calibrate"] == {"squares": "9x4", "square_mm": 31.5, "marker_mm": 23.5, "dictionary": "DICT_4X4_100"}
    assert got["hil"] == {"rate": 99, "link_faults": 0.125}
    assert got["link_rate"] == [29.5, 99.0]  # sim alone: a camera's; on an emulated board: hil's
    assert got["learners"] == 14.5 and got["square"] == [14.5, 7919]
    assert got["MarkerSetup"] == ["DICT_6X6_250", 7, 26.5, 121.5, [1.5, -2.5, 90.0]]
    assert got["BoardSpec"] == [[9, 4], 31.5, 23.5, "DICT_4X4_100"]
    assert got["LinkSettings"] == [151, 29.5]
    assert got["SimCamera"] == 99
    assert got["ExperimentConfig"] is True

