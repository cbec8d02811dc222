"""The paper's reported numbers (data/paper_figures.toml, transcribed from the paper once).

Used for side-by-side tables and for the IM configurations of Table im_configs.
"""

from __future__ import annotations

import dataclasses
import tomllib
from functools import lru_cache
from importlib import resources
from typing import Any

from tinydsm.model.errors import UsageError
from tinydsm.model.fixed import q16_from_float
from tinydsm.model.params import RobotConfig

__all__ = ["figures", "IM_CONFIG_NAMES", "P_POST_ROLES", "with_im_config"]


@lru_cache(maxsize=1)
def figures() -> dict[str, Any]:
    text = resources.files("tinydsm").joinpath("data/paper_figures.toml").read_text()
    return tomllib.loads(text)


#: Table im_configs, in the paper's row order.
IM_CONFIG_NAMES = ("baseline", "high_explore", "high_exploit", "high_Nlimit", "lower_fthr", "high_postslope")


#: What the p_post column of Table im_configs sets (docs/paper-notes.md): "offset", the
#: p_offset of Appendix A, which appears in both branches of the progress; or "post", the
#: post-threshold parameter alone, p_offset staying at the robot's value.
P_POST_ROLES = ("offset", "post")


def with_im_config(robot: RobotConfig, name: str, p_post_role: str = "offset") -> RobotConfig:
    """The robot with one IM configuration of Table im_configs applied (f_thr to every skill)."""
    if p_post_role not in P_POST_ROLES:
        raise UsageError("--p-post", p_post_role, f"unknown role; choose one of {', '.join(P_POST_ROLES)}")
    configs = figures()["im"]["configs"]
    if name not in configs:
        raise UsageError("--configs", name, f"unknown IM configuration; choose from {', '.join(IM_CONFIG_NAMES)}")
    c = configs[name]
    q = lambda k: q16_from_float(float(c[k]))  # noqa: E731
    im = dataclasses.replace(robot.im, N_init=q("N_init"), N_limit=q("N_limit"), beta=q("beta"),
                             gamma=q("gamma"), f_threshold=q("f_thr"), p_post=q("p_post"))
    if p_post_role == "offset":
        im = dataclasses.replace(im, p_offset=q("p_post"))
    skills = tuple(dataclasses.replace(s, f_threshold=q("f_thr")) for s in robot.skills)
    return dataclasses.replace(robot, im=im, skills=skills)
