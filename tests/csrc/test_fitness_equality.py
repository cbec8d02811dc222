"""The C++ fitness (csrc/src/fitness.cpp) is tinydsm/model/fitness.py bit for bit: each error
over all int32 t, o and r >= 0 (the clamp, r = 0, exact halves), and the scalar fitness of
1 to 16 observations."""

from __future__ import annotations

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from tinydsm.config.robot import MAX_OBSERVATIONS
from tinydsm.model.fitness import E_CLAMP, error, error_vector, fitness
from tinydsm.model.fixed import Q16_MAX, Q16_MIN, Q16_ONE

int32s = st.integers(Q16_MIN, Q16_MAX)
small = st.integers(-200 * Q16_ONE, 200 * Q16_ONE)
values = int32s | small
ranges = st.integers(0, Q16_MAX) | st.integers(0, 50 * Q16_ONE) | st.sampled_from([0, 1, 2])


@given(values, ranges, values)
@example(0, 0, 0)  # r = 0, o = t: 0
@example(0, 0, 1)  # r = 0, o != t: the clamp
@example(Q16_MIN, 1, Q16_MAX)  # |o - t| = 2^32 - 1
@example(Q16_MAX, Q16_MAX, Q16_MIN)
@example(0, 2 * Q16_ONE, 1)  # an exact half: away from zero
@example(0, Q16_ONE, 16)  # just under the clamp ...
@example(0, 1, 16)  # ... and at it
@example(0, 1, 15)
def test_error_over_its_domain(native, t, r, o):
    assert native.lib.dsm_fitness_error(t, r, o) == error(t, r, o)


def test_a_negative_range_is_refused_by_the_model_and_clamped_by_the_runtime(native):
    with pytest.raises(ValueError):
        error(0, -1, 5)
    assert native.lib.dsm_fitness_error(0, -1, 5) == E_CLAMP


vectors = st.integers(1, MAX_OBSERVATIONS).flatmap(lambda n: st.tuples(
    st.lists(values, min_size=n, max_size=n), st.lists(ranges, min_size=n, max_size=n),
    st.lists(values, min_size=n, max_size=n)))


@given(vectors)
@example(([0] * 16, [1] * 16, [Q16_MAX] * 16))  # every error at the clamp: the largest sum
@example(([0], [Q16_ONE], [0]))  # f = 1 exactly
@example(([0], [Q16_ONE], [Q16_ONE]))  # the norm at 1.0 exactly: f = 0
@example(([0], [Q16_ONE], [6 * Q16_ONE // 5]))  # 1.2: beyond 1.0, the mean square below 2 (1 + 1/n)
@example(([0] * 16, [Q16_ONE] * 16, [Q16_ONE + 1] * 16))  # every error one ulp past 1.0
@example(([10 * Q16_ONE, 0, 0], [10 * Q16_ONE, 5 * Q16_ONE // 2, 10 * Q16_ONE], [11 * Q16_ONE, -Q16_ONE, 0]))
def test_fitness_of_1_to_16_observations(native, tro):
    t, r, o = tro
    n = len(t)
    ct, cr, co = (native.ffi.new("int32_t[]", v) for v in (t, r, o))
    out = native.ffi.new("int32_t[]", n)
    native.lib.dsm_error_vector(ct, cr, co, n, out)
    assert list(out) == error_vector(t, r, o)
    f = native.lib.dsm_fitness(ct, cr, co, n)
    assert f == fitness(t, r, o)
    assert 0 <= f <= Q16_ONE


def test_no_observations_give_0_where_the_model_divides_by_zero(native):
    with pytest.raises(ZeroDivisionError):
        fitness([], [], [])
    empty = native.ffi.new("int32_t[1]")
    assert native.lib.dsm_fitness(empty, empty, empty, 0) == 0
