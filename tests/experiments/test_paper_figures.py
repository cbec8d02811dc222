"""The package's copy of the paper's numbers, and the IM configurations built from it."""

from __future__ import annotations

from pathlib import Path

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.model.fixed import q16_from_float
from tinydsm.experiments.paper import IM_CONFIG_NAMES, figures, with_im_config

SHARED = Path(__file__).resolve().parents[3] / "shared" / "paper" / "paper-figures.toml"
PACKAGED = Path(__file__).resolve().parents[2] / "tinydsm" / "data" / "paper_figures.toml"


@pytest.mark.skipif(not SHARED.exists(), reason=f"the transcription {SHARED} is not beside this checkout")
def test_packaged_paper_figures_are_the_shared_transcription_unchanged():
    assert PACKAGED.read_bytes() == SHARED.read_bytes()


def test_every_configuration_of_table_im_configs_is_known_in_the_paper_order():
    assert tuple(figures()["im"]["configs"]) == IM_CONFIG_NAMES


@pytest.mark.parametrize("name", IM_CONFIG_NAMES)
def test_an_im_configuration_sets_every_parameter_and_every_threshold(name):
    c = figures()["im"]["configs"][name]
    robot = with_im_config(load_robot(), name)
    assert robot.im.gamma == q16_from_float(c["gamma"]) and robot.im.beta == q16_from_float(c["beta"])
    assert robot.im.N_limit == q16_from_float(c["N_limit"]) and robot.im.p_post == q16_from_float(c["p_post"])
    assert {s.f_threshold for s in robot.skills} == {q16_from_float(c["f_thr"])}
    # p_post is Appendix A's p_offset by default: it sets both branches of the progress
    assert robot.im.p_offset == robot.im.p_post


def test_p_post_can_set_the_post_threshold_parameter_alone():
    base = load_robot()
    robot = with_im_config(base, "high_postslope", "post")
    assert robot.im.p_post == q16_from_float(35.0) and robot.im.p_offset == base.im.p_offset
    assert with_im_config(base, "high_postslope").im.p_offset == q16_from_float(35.0)
    # the other rows have p_post = p_offset = 20, so both roles give the same robot
    assert with_im_config(base, "high_exploit", "post") == with_im_config(base, "high_exploit")
