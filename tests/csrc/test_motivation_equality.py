"""The C++ intrinsic motivation (csrc/src/motivation.cpp) is tinydsm/model/motivation.py bit for
bit: novelty, progress (each post-threshold variant, the threshold itself, progress_min),
difficulty, the Q48.16 product m = n * p * d over the config caps, and selection, ties
included, with the rng state after it."""

from __future__ import annotations

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from tinydsm.config.robot import IM_MAX
from tinydsm.model.params import PROGRESS_POST, ImParams
from tinydsm.model.fixed import Q16_MAX, Q16_MIN, Q16_ONE
from tinydsm.model.motivation import difficulty, motivation, novelty_next, progress, select
from tinydsm.model.rng import Rng

from .units import im_params, rng_of

CAP = int(IM_MAX) * Q16_ONE
INT64_MIN, INT64_MAX = -(1 << 63), (1 << 63) - 1
unit = st.integers(0, Q16_ONE) | st.sampled_from([0, 1, Q16_ONE - 1, Q16_ONE])
thresholds = st.integers(1, Q16_ONE) | st.sampled_from([1, Q16_ONE])
magnitudes = st.integers(0, CAP) | st.sampled_from([0, CAP])

ims = st.builds(
    ImParams, N_init=magnitudes, N_limit=st.integers(1, CAP), beta=unit, gamma=unit, p_scale=magnitudes,
    p_offset=magnitudes, p_post=magnitudes, f_threshold=thresholds, progress_post=st.sampled_from(PROGRESS_POST),
    progress_min=st.integers(Q16_MIN, CAP) | st.just(Q16_MIN))
DEFAULT = ImParams(N_init=50 * Q16_ONE, N_limit=100 * Q16_ONE, beta=6554, gamma=197, p_scale=80 * Q16_ONE,
                   p_offset=20 * Q16_ONE, p_post=20 * Q16_ONE, f_threshold=62259, progress_post="complement")


@given(ims, magnitudes, st.booleans())
@example(DEFAULT, 0, False)
@example(DEFAULT, 100 * Q16_ONE, False)  # at N_limit: no growth
@example(DEFAULT, CAP, True)
def test_novelty_next(native, im, n, executed):
    assert native.lib.dsm_novelty_next(n, executed, im_params(native, im)) == novelty_next(n, executed, im)


@given(ims, unit, thresholds)
@example(DEFAULT, 62259, 62259)  # f at the threshold: the post-threshold branch
@example(DEFAULT, 62258, 62259)
@example(DEFAULT, Q16_ONE, 62259)
@example(DEFAULT, 0, 1)
def test_progress_every_variant(native, im, f, f_threshold):
    c = im_params(native, im)
    assert native.lib.dsm_progress(f, f_threshold, c) == progress(f, f_threshold, im)


@given(st.lists(unit, max_size=40) | st.lists(st.integers(Q16_MIN, Q16_MAX), max_size=8))
@example([])
@example([Q16_ONE] * 32)
@example([Q16_MAX, Q16_MAX])  # the sum saturates
@example([Q16_MIN])  # 2 + INT32_MIN: log2 of a negative is Q16_MIN
def test_difficulty(native, pred):
    c = native.ffi.new("int32_t[]", pred or [0])
    assert native.lib.dsm_difficulty(c, len(pred)) == difficulty(pred)


@given(magnitudes, st.integers(-2 * CAP, 2 * CAP), st.integers(0, 16 * Q16_ONE))
@example(CAP, 2 * CAP, 16 * Q16_ONE)  # the caps' worst case
@example(CAP, -2 * CAP, 16 * Q16_ONE)
@example(1, -Q16_ONE // 2, Q16_ONE)  # -0.5 ulp rounds up, to 0
@example(0, 0, 0)
def test_motivation_over_the_config_caps(native, n, p, d):
    assert native.lib.dsm_motivation(n, p, d) == motivation(n, p, d)


@given(st.integers(Q16_MIN, Q16_MAX), st.integers(Q16_MIN, Q16_MAX), st.integers(Q16_MIN, Q16_MAX))
@example(Q16_MIN, Q16_MIN, Q16_MIN)
@example(Q16_MAX, Q16_MAX, Q16_MAX)
def test_motivation_beyond_the_caps_saturates_where_the_model_raises(native, n, p, d):
    got = native.lib.dsm_motivation(n, p, d)
    try:
        expected = motivation(n, p, d)
    except ValueError:
        assert got in (INT64_MIN, INT64_MAX)
        return
    assert got == expected


words = st.tuples(*[st.integers(0, (1 << 32) - 1)] * 4).filter(any)


@st.composite
def pools(draw):
    count = draw(st.integers(1, 40))
    candidates = draw(st.lists(st.integers(0, 0xFFFE), min_size=count, max_size=count, unique=True))
    # few distinct values, so ties are common; sorted candidates as the KG orders them
    levels = draw(st.lists(st.integers(INT64_MIN, INT64_MAX) | st.integers(-3, 3), min_size=1, max_size=4))
    m = draw(st.lists(st.sampled_from(levels), min_size=count, max_size=count))
    return sorted(candidates), m


@given(pools(), words)
@example(([3], [0]), (1, 2, 3, 4))
@example(([1, 2, 3], [5, 5, 5]), (1, 2, 3, 4))  # a three-way tie: one draw
@example(([1, 2, 3], [INT64_MIN, INT64_MIN, INT64_MAX]), (9, 8, 7, 6))  # no tie: no draw
def test_select_with_ties_draws_alike(native, pool, state):
    candidates, m = pool
    py = Rng(0)
    py.s = list(state)
    c = rng_of(native, state)
    got = native.lib.dsm_select(native.ffi.new("uint16_t[]", candidates), native.ffi.new("int64_t[]", m),
                                len(m), c)
    assert got == select(candidates, m, py)
    assert tuple(c.s) == py.state_words()


def test_select_of_an_empty_pool_returns_no_skill_and_draws_nothing(native):
    with pytest.raises(ValueError):
        select([], [], Rng(1))
    c = rng_of(native, (1, 2, 3, 4))
    assert native.lib.dsm_select(native.ffi.new("uint16_t[1]"), native.ffi.new("int64_t[1]"), 0, c) == 0xFFFF
    assert tuple(c.s) == (1, 2, 3, 4)
