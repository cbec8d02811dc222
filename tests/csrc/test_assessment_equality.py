"""The C++ assessment units (csrc/src/assessment.hpp) are tinydsm/model/assessment.py bit for
bit: the mastery history's push over every window, the m-of-n rule, the re-assessment test, the
median of k fitnesses, and a move skill's count of failing executions and its base's recheck."""

from __future__ import annotations

from hypothesis import example, given
from hypothesis import strategies as st

from tinydsm.model.assessment import fails_next, mastered, needs_base_recheck, needs_reassessment
from tinydsm.model.fixed import Q16_MAX, Q16_MIN, Q16_ONE

from tests.csrc import c_models as cm

u32 = st.integers(0, (1 << 32) - 1)
fitnesses = st.integers(0, Q16_ONE) | st.integers(Q16_MIN, Q16_MAX)


@given(u32, st.integers(0, 255), st.integers(0, 40))
@example(0xFFFF_FFFF, 1, 32)
@example(0xFFFF_FFFF, 0, 31)
@example(5, 1, 0)
def test_history_push(native, history, passed, window):
    assert native.lib.dsm_history_push(history, passed, window) == cm.history_push(history, passed, window)


@given(u32, st.integers(0, 40))
@example(0, 1)
@example(1, 1)  # one pass, in bit 0
@example(0xFFFF_FFFF, 32)
@example(0xFFFF_FFFF, 33)
def test_mastered(native, history, passes):
    assert native.lib.dsm_mastered(history, passes) == int(mastered(history, passes))


@given(fitnesses, fitnesses, st.integers(0, 12))
@example(Q16_ONE, Q16_ONE, 3)  # equal: executed again
@example(Q16_ONE - 1, Q16_ONE, 3)
@example(Q16_ONE, 0, 1)  # k = 1: the paper's single assessment
def test_needs_reassessment(native, f_first, f_cur, k):
    assert native.lib.dsm_needs_reassessment(f_first, f_cur, k) == int(needs_reassessment(f_first, f_cur, k))


@given(st.lists(fitnesses, min_size=9, max_size=9), st.integers(0, 12))
@example([3, 1, 2, 0, 0, 0, 0, 0, 0], 3)
@example([Q16_MAX, Q16_MIN, 0, 0, 0, 0, 0, 0, 0], 2)  # even: refused
def test_median_fitness(native, fs, k):
    arr = native.ffi.new("int32_t[]", fs)
    assert native.lib.dsm_median_fitness(arr, k) == cm.median_fitness(fs, k)
    assert list(arr) == fs  # the caller's fitnesses are left as they were


@given(u32, fitnesses)
@example(254, 0)
@example(255, 0)  # saturates at the uint8 count's top
@example(0xFFFF_FFFF, 0)
@example(7, 1)  # a scored execution resets the count
def test_fails_next(native, fails, f_new):
    assert native.lib.dsm_fails_next(fails, f_new) == fails_next(fails, f_new)


@given(u32, st.integers(0, 300))
@example(0, 0)  # r = 0: off
@example(1, 1)
@example(0, 1)
def test_needs_base_recheck(native, fails, after):
    assert native.lib.dsm_needs_base_recheck(fails, after) == int(needs_base_recheck(fails, after))
