"""Robot configs of bodies that lack what some skills need, for the tests."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: Two skills for a camera the body does not have: AMC reads it, MC requires AMC.
CAMERA_SKILLS = '''
[[skills]]
name = "AMC"
kind = "atomic_linear"
sensors = ["pose", "cam"]
actuators = ["m1", "m2"]
tau_ms = 500
min_distance_mm = 20.0
psi_range_deg = 10.0

[[skills]]
name = "MC"
kind = "move_linear"
requires = ["AMC"]
sensors = ["pose"]
actuators = ["m1", "m2"]
distance_mm = 50.0
'''


def camera_less(folder: Path) -> Path:
    """The millirobot with a camera skill (and one built on it) for a camera it lacks:
    seven skills, five developable."""
    text = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
    for old, new in (('name = "millirobot"', 'name = "camera_less"'),
                     ('[kg.sensors]\npose = "pose"\n', '[kg.sensors]\npose = "pose"\ncam = "camera"\n'),
                     ("\n[learner]", CAMERA_SKILLS + "\n[learner]")):
        assert old in text
        text = text.replace(old, new, 1)
    path = folder / "camera_less.toml"
    path.write_text(text)
    return path
