"""The PRNG (tinydsm.model.rng): a frozen stream, range and bias of below(), streams, state."""

from __future__ import annotations

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from tests.model.c_ints import c_below
from tinydsm.model import rng as rng_module
from tinydsm.model.fixed import Q16_MAX, Q16_MIN, Q16_ONE
from tinydsm.model.rng import BELOW_MAX, STREAM_AGENT, STREAM_WORLD, Rng, splitmix64

M64 = (1 << 64) - 1
seeds = st.integers(0, M64)


# --- the stream is frozen: csrc/src/rng.hpp must reproduce these words bit for bit ------


def test_splitmix64_matches_the_published_first_output():
    # SplitMix64 from state 0 (Steele, Lea, Flood 2014; Vigna's splitmix64.c)
    assert splitmix64(0) == (0x9E37_79B9_7F4A_7C15, 0xE220_A839_7B1D_CDAF)


def test_seed_0_agent_stream_never_changes():
    r = Rng(0)
    assert r.state_words() == (3890710194, 755968199, 1365635666, 1971679092)
    assert [r.next_u32() for _ in range(8)] == [
        3574956400, 3969478052, 2225007182, 3857306691, 1302848943, 35849750, 3928731652, 2472053636,
    ]
    assert r.state_words() == (3053163752, 2568533342, 3643939342, 4207369414)


def test_seed_0_world_stream_never_changes():
    r = Rng(0, STREAM_WORLD)
    assert r.state_words() == (1268681348, 1012622983, 3486453092, 1511936399)
    assert [r.next_u32() for _ in range(4)] == [142794310, 4107243564, 1463384242, 2865280140]


def test_seed_0_below_10_never_changes():
    r = Rng(0)
    assert [r.below(10) for _ in range(10)] == [0, 2, 2, 1, 3, 0, 2, 6, 0, 8]


def test_largest_seed_stream_never_changes():
    r = Rng(M64)
    assert r.state_words() == (3819128990, 1784455483, 3267010131, 143992704)
    assert [r.next_u32() for _ in range(2)] == [606842833, 2601197852]


# --- seeds and streams ------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [-1, 1 << 64, -(1 << 70)])
def test_seed_outside_u64_is_refused(seed):
    with pytest.raises(ValueError, match="seed"):
        Rng(seed)


def test_default_stream_is_the_agent_stream():
    assert Rng(7).state_words() == Rng(7, STREAM_AGENT).state_words()


@given(seeds)
def test_agent_and_world_streams_differ(seed):
    a, w = Rng(seed, STREAM_AGENT), Rng(seed, STREAM_WORLD)
    assert [a.next_u32() for _ in range(4)] != [w.next_u32() for _ in range(4)]


@given(seeds, seeds)
def test_different_seeds_give_different_streams(s1, s2):
    if s1 != s2:
        a, b = Rng(s1), Rng(s2)
        assert [a.next_u32() for _ in range(4)] != [b.next_u32() for _ in range(4)]


@given(seeds)
def test_same_seed_same_stream(seed):
    a, b = Rng(seed), Rng(seed)
    assert [a.next_u32() for _ in range(16)] == [b.next_u32() for _ in range(16)]


def test_seed_never_yields_the_all_zero_fixed_point(monkeypatch):
    # The all-zero state would output 0 forever; the constructor must step off it.
    monkeypatch.setattr(rng_module, "splitmix64", lambda state: (state, 0))
    r = Rng(0)
    assert any(r.state_words())
    assert any(r.next_u32() for _ in range(8))


# --- state words ------------------------------------------------------------------------------


@given(seeds, st.integers(0, 50))
def test_state_words_round_trip_continues_the_same_stream(seed, skip):
    a = Rng(seed)
    for _ in range(skip):
        a.next_u32()
    words = a.state_words()
    assert len(words) == 4 and all(0 <= w < 1 << 32 for w in words)
    b = Rng(0)
    b.s = list(words)
    assert b.state_words() == words
    assert [a.next_u32() for _ in range(8)] == [b.next_u32() for _ in range(8)]


# --- below(n) ---------------------------------------------------------------------------------


@given(seeds, st.integers(1, BELOW_MAX))
def test_below_is_always_in_range(seed, n):
    r = Rng(seed)
    for _ in range(8):
        assert 0 <= r.below(n) < n


@pytest.mark.parametrize("n", [0, -1, 1 << 32, (1 << 32) + 1])
def test_below_refuses_n_outside_1_to_2_pow_32_minus_1(n):
    # n is a uint32 in C: 2^32 would be 0 there, and below(0) divides by zero
    with pytest.raises(ValueError):
        Rng(0).below(n)


@given(seeds, st.integers(1, BELOW_MAX) | st.sampled_from([1, 2, 3, (1 << 31) + 1, BELOW_MAX - 1, BELOW_MAX]))
def test_below_equals_its_uint32_c_port(seed, n):
    # the port draws from a twin generator: same stream, so the same rejections
    model, twin = Rng(seed), Rng(seed)
    for _ in range(4):
        assert model.below(n) == c_below(n, twin.next_u32)
    assert model.state_words() == twin.state_words()


def test_below_of_the_largest_n_rejects_only_the_top_word():
    # 2^32 mod (2^32 - 1) = 1: only the draw 0 is rejected, and the draw 2^32 - 2 is the top value
    assert ((1 << 32) - BELOW_MAX) % BELOW_MAX == 1
    r = Rng(9)
    assert all(0 <= r.below(BELOW_MAX) < BELOW_MAX for _ in range(100))


def rng_whose_next_draw_is(r: int) -> Rng:
    """A generator whose next output is ``r``: xoshiro128**'s output reads s[1] alone,
    rotl(s1 * 5, 7) * 9 mod 2^32, which is inverted here (9 and 5 are odd)."""
    m32 = (1 << 32) - 1
    x = r * pow(9, -1, 1 << 32) & m32
    x = (x >> 7 | x << 25) & m32
    g = Rng(0)
    g.s = [0x1234_5678, x * pow(5, -1, 1 << 32) & m32, 0x9ABC_DEF0, 0x0F1E_2D3C]
    return g


#: n whose rejection threshold 2^32 mod n is not 0, from the smallest to the largest.
REJECTING_NS = (3, 7, 1000, (1 << 31) + 1, BELOW_MAX)


@pytest.mark.parametrize("n", REJECTING_NS)
def test_below_takes_the_draw_at_its_threshold_and_rejects_the_one_under_it(n):
    low = (1 << 32) % n  # the draws below it are rejected, so each residue is left 2^32 // n times
    g = rng_whose_next_draw_is(low)
    assert g.next_u32() == low
    g, twin = rng_whose_next_draw_is(low), rng_whose_next_draw_is(low)
    assert g.below(n) == low % n
    twin.next_u32()
    assert g.state_words() == twin.state_words()  # one draw
    g, twin = rng_whose_next_draw_is(low - 1), rng_whose_next_draw_is(low - 1)
    twin.next_u32()  # rejected
    assert g.below(n) == c_below(n, twin.next_u32)
    assert g.state_words() == twin.state_words()


def test_below_1_is_always_0():
    r = Rng(3)
    assert {r.below(1) for _ in range(100)} == {0}


@pytest.mark.parametrize("n", [2, 3, 5, 7])
def test_below_small_n_counts_are_near_uniform(n):
    # Deterministic: a fixed seed; the bound is about 5 standard deviations.
    draws = 42_000
    r = Rng(2024)
    counts = [0] * n
    for _ in range(draws):
        counts[r.below(n)] += 1
    expected = draws / n
    sigma = (draws * (1 / n) * (1 - 1 / n)) ** 0.5
    assert all(abs(c - expected) <= 5 * sigma for c in counts), counts


def test_below_has_no_modulo_bias_for_large_n():
    # n = 3 * 2^30: plain r % n would land in [0, 2^30) half the time instead of a third.
    n = 3 << 30
    r = Rng(11)
    draws = 6000
    low = sum(r.below(n) < 1 << 30 for _ in range(draws))
    assert abs(low / draws - 1 / 3) < 0.03


# --- derived draws ----------------------------------------------------------------------------


@given(seeds)
def test_q16_unit_and_unit_float_are_in_the_unit_interval(seed):
    r = Rng(seed)
    for _ in range(8):
        assert 0 <= r.q16_unit() < Q16_ONE
        assert 0.0 <= r.unit_float() < 1.0


@given(seeds, st.integers(-(1 << 31), (1 << 31) - 1), st.integers(0, 1 << 20))
def test_q16_range_is_inclusive(seed, lo, width):
    assume(lo + width <= Q16_MAX)  # both ends are int32
    r = Rng(seed)
    for _ in range(8):
        assert lo <= r.q16_range(lo, lo + width) <= lo + width


def test_q16_range_takes_all_but_one_value_of_int32_and_refuses_the_whole_range():
    r = Rng(5)
    assert Q16_MIN <= r.q16_range(Q16_MIN, Q16_MAX - 1) <= Q16_MAX - 1  # n = 2^32 - 1
    assert Q16_MIN + 1 <= r.q16_range(Q16_MIN + 1, Q16_MAX) <= Q16_MAX
    with pytest.raises(ValueError):
        r.q16_range(Q16_MIN, Q16_MAX)  # n = 2^32 is not a uint32


def test_q16_range_reaches_both_ends_and_refuses_empty():
    r = Rng(5)
    assert {r.q16_range(10, 12) for _ in range(200)} == {10, 11, 12}
    with pytest.raises(ValueError):
        r.q16_range(2, 1)
