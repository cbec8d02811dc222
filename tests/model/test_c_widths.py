"""Callers' bounds that keep each fixed-point function inside its C domain (docs/fixed-point.md).

The functions' own contracts are tested in test_fixed.py, test_fitness.py,
test_rng.py and test_reasoner.py; here the config caps are pushed to their
limits and the values they allow are fed through the int32/int64 C ports
(tests/model/c_ints.py): the motivation product n * p * d for q48_mul, and the
n of every below() call and the signed sums formed with its result.
"""

from __future__ import annotations

import copy
import dataclasses
import tomllib
from importlib import resources

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from tests.model.c_ints import INT32_MAX, INT32_MIN, c_q48_mul, i32
from tinydsm.config.robot import IM_MAX, MAX_SKILLS, parse_robot
from tinydsm.model.params import SKILL_KINDS
from tinydsm.model.errors import ConfigError
from tinydsm.model.fixed import Q16_ONE
from tinydsm.model.learners.proposal import half_width
from tinydsm.model.learners.qlearning import n_actions
from tinydsm.model.motivation import difficulty, motivation, novelty_next, progress
from tinydsm.model.rng import BELOW_MAX
from tinydsm.model.sas import FORCE_MAX
from tinydsm.model.skills import param_ranges

BUILTIN = tomllib.loads(resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text())
IM_CAP = IM_MAX  # the cap _parse_im puts on every IM magnitude


def robot_with(**im: float):
    d = copy.deepcopy(BUILTIN)
    d["im"].update(im)
    return parse_robot(d)


CAPPED = robot_with(N_init=IM_CAP, N_limit=IM_CAP, p_scale=IM_CAP, p_offset=IM_CAP, p_post=IM_CAP,
                    progress_min=IM_CAP).im
#: the largest |progress|: p_scale + p_offset below the threshold, 1 - p_post past it (literal)
P_WORST = CAPPED.p_scale + CAPPED.p_offset
P_MOST_NEGATIVE = Q16_ONE - CAPPED.p_post
N_WORST = max(CAPPED.N_init, CAPPED.N_limit)
D_WORST = difficulty([Q16_ONE] * MAX_SKILLS)  # every prerequisite fully learned


@pytest.mark.parametrize("key", ["N_init", "N_limit", "p_scale", "p_offset", "p_post", "progress_min"])
def test_every_im_magnitude_is_capped(key):
    with pytest.raises(ConfigError) as info:
        robot_with(**{key: IM_CAP + 0.5})
    assert info.value.key == f"im.{key}"


def test_the_motivation_of_the_caps_fits_q48_mul_in_int64():
    assert D_WORST < 16 * Q16_ONE  # log2(2 + 65,534): every prerequisite of the largest KG
    for p in (P_WORST, P_MOST_NEGATIVE):
        np_ = c_q48_mul(N_WORST, p)  # raises CWidthError where C would overflow
        assert c_q48_mul(np_, D_WORST) == motivation(N_WORST, p, D_WORST)
        assert abs(N_WORST * p) < 1 << 60  # margins: n * p < 2^60 ...
        assert abs(np_ * D_WORST) < 1 << 62  # ... and (n * p) * d < 2^62, where 2^63 - 2^15 is the limit


thresholds = st.integers(1, Q16_ONE)
fitnesses = st.integers(0, Q16_ONE)


@given(fitnesses, thresholds, st.sampled_from(["complement", "literal", "slope"]))
@example(Q16_ONE - 1, Q16_ONE, "complement").via("just below the threshold: p_scale + p_offset")
@example(Q16_ONE, 1, "literal").via("f = 1: 1 - p_post")
def test_progress_of_the_caps_stays_within_the_stated_bound(f, thr, post):
    im = dataclasses.replace(CAPPED, progress_post=post, progress_min=INT32_MIN)
    assert P_MOST_NEGATIVE <= progress(f, thr, im) <= P_WORST
    assert P_WORST < INT32_MAX  # q16_add below the threshold never saturates


@given(st.integers(0, N_WORST), st.booleans(), st.integers(0, Q16_ONE), st.integers(0, Q16_ONE))
@example(N_WORST, False, Q16_ONE, 0)
def test_novelty_never_leaves_0_to_its_largest_config_value(n, executed, beta, gamma):
    for limit in (CAPPED.N_limit, 0):
        im = dataclasses.replace(CAPPED, N_limit=limit, beta=beta, gamma=gamma)
        assert 0 <= novelty_next(n, executed, im) <= N_WORST


# --- below(): every caller's n, and the sums formed with the draw ------------------------------

#: The widest learned parameter a config allows: a force in [-1, 1], or tau in [0, 8000] ms.
WIDEST_SPAN = max(2 * FORCE_MAX, 8000)


def test_param_ranges_of_every_kind_are_at_most_the_widest_span():
    robot = parse_robot(BUILTIN)
    for spec in robot.skills:
        for lo, hi in param_ranges(spec):
            assert hi - lo <= WIDEST_SPAN and max(abs(lo), abs(hi)) <= max(FORCE_MAX, 8000)


@given(st.integers(0, Q16_ONE), st.integers(1, Q16_ONE), st.integers(1, Q16_ONE))
@example(0, Q16_ONE, Q16_ONE).via("the caps: gain = step_min = 1, f = 0")
def test_learner_draws_stay_in_uint32_and_their_sums_in_int32(f_cur, gain, step_min):
    for lo, hi in ((-FORCE_MAX, FORCE_MAX), (0, 8000)):
        w = half_width(lo, hi, f_cur, gain, step_min)
        assert 1 <= w <= hi - lo
        n_sa, n_random = 2 * w + 1, hi - lo + 1  # annealing's below(2w + 1), random's below(hi - lo + 1)
        assert n_sa <= (1 << 18) + 1 <= BELOW_MAX and n_random <= BELOW_MAX
        for cur in (lo, hi):  # SA: cur + (int32)below(2w + 1) - w, every term and sum an int32
            for draw in (0, n_sa - 1):
                i32(i32(cur + i32(draw)) - w)
            for draw in (0, w - 1):  # Q: cur + d * (1 + (int32)below(w)), d in {-1, +1}
                i32(cur + i32(1 + draw))
                i32(cur - i32(1 + draw))


def test_the_other_draws_are_small():
    # the argmax tie break draws below(ties <= MAX_SKILLS); the Q-table below(n_actions) and its ties
    assert max(n_actions(k) for k in SKILL_KINDS.values() if k) == 8 <= BELOW_MAX


def test_q_alpha_is_capped_at_one():
    d = copy.deepcopy(BUILTIN)
    d.setdefault("learner", {}).setdefault("q", {})["alpha"] = 1.5
    with pytest.raises(ConfigError) as info:
        parse_robot(d)
    assert info.value.key == "learner.q.alpha"
