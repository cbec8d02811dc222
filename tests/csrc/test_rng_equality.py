"""The C++ PRNG (csrc/src/rng.cpp) draws the stream of tinydsm/model/rng.py, bit for bit:
seeding, outputs, below() over its whole domain, and the Q16.16 draws."""

from __future__ import annotations

from hypothesis import example, given
from hypothesis import strategies as st

from tinydsm.model import rng as rng_module
from tinydsm.model.rng import STREAM_AGENT, STREAM_WORLD, Rng, splitmix64

from tests.model.test_rng import REJECTING_NS, rng_whose_next_draw_is

M32 = (1 << 32) - 1
M64 = (1 << 64) - 1
seeds = st.integers(0, M64)
streams = st.integers(0, M32)
#: below's domain is [1, 2^32 - 1]; the edges and the worst rejection cases are drawn often.
ns = st.integers(1, M32) | st.sampled_from([1, 2, 3, 7, 1 << 31, (1 << 31) + 1, 3 << 30, M32 - 1, M32])


def c_rng(native, seed: int, stream: int):
    r = native.ffi.new("dsm_rng *")
    native.lib.dsm_rng_seed(r, seed, stream)
    return r


def words(r) -> tuple[int, ...]:
    return tuple(r.s)


@given(seeds, streams)
@example(0, STREAM_AGENT)
@example(0, STREAM_WORLD)
@example(M64, M32)
def test_seeding_and_stream_are_identical(native, seed, stream):
    py, c = Rng(seed, stream), c_rng(native, seed, stream)
    assert words(c) == py.state_words()
    out = native.ffi.new("uint32_t[64]")
    native.lib.dsm_rng_fill_u32(c, out, 64)
    assert list(out) == [py.next_u32() for _ in range(64)]
    assert words(c) == py.state_words()
    assert native.lib.dsm_rng_next_u32(c) == py.next_u32()


@given(seeds)
def test_splitmix64_is_identical(native, state):
    c_state = native.ffi.new("uint64_t *", state)
    for _ in range(4):
        state, out = splitmix64(state)
        assert native.lib.dsm_splitmix64(c_state) == out
        assert c_state[0] == state


def test_the_all_zero_state_is_replaced_on_both_sides(native, monkeypatch):
    monkeypatch.setattr(rng_module, "splitmix64", lambda state: (state, 0))
    c = native.ffi.new("dsm_rng *")
    native.lib.dsm_rng_from_splitmix(c, 0, 0)
    assert words(c) == Rng(0).state_words() == (1, 0, 0, 0)


@given(st.integers(0, M64), st.integers(0, M64))
def test_any_splitmix_outputs_give_the_python_words(native, a, b):
    c = native.ffi.new("dsm_rng *")
    native.lib.dsm_rng_from_splitmix(c, a, b)
    expected = (a & M32, a >> 32, b & M32, b >> 32)
    assert words(c) == (expected if any(expected) else (1, 0, 0, 0))


@given(seeds, ns)
def test_below_is_identical_over_its_whole_domain(native, seed, n):
    py, c = Rng(seed), c_rng(native, seed, STREAM_AGENT)
    out = native.ffi.new("uint32_t[32]")
    native.lib.dsm_rng_fill_below(c, n, out, 32)
    assert list(out) == [py.below(n) for _ in range(32)]
    assert words(c) == py.state_words()  # the same number of rejections
    assert native.lib.dsm_rng_below(c, n) == py.below(n)


def test_below_takes_the_draw_at_its_threshold_and_rejects_the_one_under_it(native):
    for n in REJECTING_NS:
        for first in ((1 << 32) % n, (1 << 32) % n - 1):  # the threshold, the largest rejected draw
            py = rng_whose_next_draw_is(first)
            c = native.ffi.new("dsm_rng *", {"s": list(py.state_words())})
            assert native.lib.dsm_rng_below(c, n) == py.below(n), (n, first)
            assert words(c) == py.state_words()


def test_below_0_is_outside_the_domain_returns_0_and_draws_nothing(native):
    c = c_rng(native, 5, STREAM_AGENT)
    before = words(c)
    assert native.lib.dsm_rng_below(c, 0) == 0
    assert words(c) == before


@given(seeds)
def test_q16_unit_is_identical(native, seed):
    py, c = Rng(seed), c_rng(native, seed, STREAM_AGENT)
    assert [native.lib.dsm_rng_q16_unit(c) for _ in range(8)] == [py.q16_unit() for _ in range(8)]


@st.composite
def q16_ranges(draw):
    lo = draw(st.integers(-(1 << 31), (1 << 31) - 1))
    top = min((1 << 31) - 1, lo + M32 - 1)  # hi - lo <= 2^32 - 2: the width fits below()
    hi = draw(st.integers(lo, top) | st.sampled_from([lo, top]))
    return lo, hi


@given(seeds, q16_ranges())
def test_q16_range_is_identical(native, seed, bounds):
    lo, hi = bounds
    py, c = Rng(seed), c_rng(native, seed, STREAM_AGENT)
    assert [native.lib.dsm_rng_q16_range(c, lo, hi) for _ in range(8)] == [py.q16_range(lo, hi) for _ in range(8)]
    assert words(c) == py.state_words()


def test_q16_range_outside_its_domain_returns_lo_and_draws_nothing(native):
    c = c_rng(native, 9, STREAM_AGENT)
    before = words(c)
    assert native.lib.dsm_rng_q16_range(c, 5, 4) == 5
    assert native.lib.dsm_rng_q16_range(c, -(1 << 31), (1 << 31) - 1) == -(1 << 31)
    assert words(c) == before
