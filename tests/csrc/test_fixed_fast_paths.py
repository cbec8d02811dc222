"""The runtime's narrower fast paths (docs/fixed-point.md, "C formulation") give the model's
values at and around each of their borders: the int32 CORDIC below |x|, |y| = 2^23, the
uint32 square root below 2^32, the 64/32 division by 16-bit digits (its digit corrections,
divisors at every normalisation shift, exact halves), the int32 operands of q48_mul, the
32-bit saturation of q16_add and q16_sub, fitness's early 0 at sum e^2 = n * 2^32, and log2's
squaring from three 16x16 products where a unit of its error would flip a result bit."""

from __future__ import annotations

import random

from hypothesis import given
from hypothesis import strategies as st

from tinydsm.model import fixed
from tinydsm.model.fitness import fitness
from tinydsm.model.fixed import DEG_180, Q16_MAX, Q16_MIN, Q16_ONE

from tests.model.test_fixed import EXACT_HALF_POWERS, log2_steps

SMALL = 1 << 23  # the int32 CORDIC's bound on |x|, |y|
_DEG_90 = 90 * Q16_ONE
ANGLES = (0, 1, -1, 45 * Q16_ONE, -45 * Q16_ONE, _DEG_90, _DEG_90 + 1, -_DEG_90, -_DEG_90 - 1,
          135 * Q16_ONE, -135 * Q16_ONE, DEG_180 - 1, -DEG_180, Q16_MAX, Q16_MIN)


def rotate(native, x: int, y: int, angle: int) -> tuple[int, int]:
    ox, oy = native.ffi.new("int32_t *"), native.ffi.new("int32_t *")
    native.lib.dsm_q16_rotate_deg(x, y, angle, ox, oy)
    return ox[0], oy[0]


def test_rotate_at_the_int32_path_border(native):
    edges = (0, 1, -1, SMALL - 1, SMALL, SMALL + 1, -(SMALL - 1), -SMALL, -SMALL - 1,
             SMALL * 3 // 2, 2 * SMALL - 1, -(2 * SMALL - 1), (1 << 25) - 1, -(1 << 29), Q16_MAX, Q16_MIN)
    for x in edges:
        for y in edges:
            for angle in ANGLES:
                assert rotate(native, x, y, angle) == fixed.q16_rotate_deg(x, y, angle)


@given(st.integers(-SMALL + 1, SMALL - 1), st.integers(-SMALL + 1, SMALL - 1), st.integers(Q16_MIN, Q16_MAX))
def test_rotate_on_the_int32_path(native, x, y, angle):
    assert rotate(native, x, y, angle) == fixed.q16_rotate_deg(x, y, angle)


def test_isqrt64_at_the_uint32_path_border(native):
    for k in (0, 1, 2, 3, (1 << 15) - 1, 1 << 15, (1 << 16) - 1, 1 << 16, (1 << 16) + 1):
        for n in (k * k - 1, k * k, k * k + 1, (k + 1) * (k + 1) - 1):
            if n >= 0:
                assert native.lib.dsm_isqrt64(n) == fixed.isqrt64(n)
    for n in ((1 << 32) - 1, 1 << 32, (1 << 32) + 1, (1 << 31) - 1, 1 << 31):
        assert native.lib.dsm_isqrt64(n) == fixed.isqrt64(n)


def test_div_round_away_by_every_normalisation_shift_and_digit_correction(native):
    rng = random.Random(20261216)
    dens = set()
    for s in range(33):  # every shift of the divisor's normalisation, and 2^32 (libgcc)
        for d in ((1 << s) - 1, 1 << s, (1 << s) + 1, 3 << max(s - 2, 0)):
            if 0 < d <= 1 << 32:
                dens.add(d)
    # divisors whose low digit is large against the high one: the digit estimates overshoot
    dens.update({0x8000_FFFF, 0x8001_FFFF, 0xFFFF_FFFF, 0x7FFF_FFFF, 0x8000_0001, 0x1_FFFF, 0x1_0001})
    for d in sorted(dens):
        nums = {0, 1, d - 1, d, (1 << 32) - 1, 1 << 32, (1 << 48) - 1, (1 << 62) - 1, (1 << 63) - 1}
        quotients = (0xFFFF, 0x1_0000, 0xFFFF_FFFF, 0x1_0000_0000)
        nums.update(d * q + r for q in quotients for r in (0, d // 2, d - 1))
        nums.update(rng.randrange(1 << rng.randrange(1, 64)) for _ in range(20))
        for n in nums:
            if n < 1 << 63:
                for num, den in ((n, d), (-n, d), (n, -d), (-n, -d)):
                    got = native.lib.dsm_div_round_away(num, den)
                    assert got == fixed.div_round_away(num, den), (num, den)


def test_div_round_away_at_exact_halves(native):
    for d in (2, 1 << 16, (1 << 16) + 2, 1 << 31, (1 << 32) - 2):
        for q in (0, 1, 0xFFFF, 1 << 20, 0xFFFF_FFFF, 1 << 40):
            n = q * d + d // 2
            if n < 1 << 63:
                assert native.lib.dsm_div_round_away(n, d) == fixed.div_round_away(n, d) == q + 1
                assert native.lib.dsm_div_round_away(-n, d) == fixed.div_round_away(-n, d) == -(q + 1)
                assert native.lib.dsm_div_round_away(n - 1, d) == fixed.div_round_away(n - 1, d)


def test_q48_mul_at_the_int32_operand_border(native):
    for a in (Q16_MIN, Q16_MIN + 1, Q16_MAX, Q16_MAX + 1, Q16_MIN - 1, -1, 0, 1):
        for b in (Q16_MIN, Q16_MAX, Q16_MAX + 1, Q16_MIN - 1, -1, 1, Q16_ONE):
            assert native.lib.dsm_q48_mul(a, b) == fixed.q48_mul(a, b), (a, b)


def test_add_and_sub_at_the_overflow_border(native):
    edges = (Q16_MIN, Q16_MIN + 1, -(1 << 30), -1, 0, 1, 1 << 30, Q16_MAX - 1, Q16_MAX)
    for a in edges:
        for b in edges:
            assert native.lib.dsm_q16_add(a, b) == fixed.q16_add(a, b)
            assert native.lib.dsm_q16_sub(a, b) == fixed.q16_sub(a, b)


def test_fitness_at_the_early_zero(native):
    """With r = 1.0 each error is |o - t| itself; sum e^2 around n * 2^32 (the root at 1.0)."""
    one = Q16_ONE
    cases = [[one], [one - 1], [one + 1], [one, one - 1], [one - 1, one - 1], [one, one],
             [one + 1, one - 1], [92681, 92681 - 65536 // 2], [0] * 15 + [4 * one], [0] * 15 + [4 * one - 1],
             [one - 1] * 16, [one] * 16, [16 * one] * 16]
    for e in cases:
        n = len(e)
        t, r, o = [0] * n, [one] * n, list(e)
        ct, cr, co = (native.ffi.new("int32_t[]", v) for v in (t, r, o))
        assert native.lib.dsm_fitness(ct, cr, co, n) == fitness(t, r, o), e


def test_log2_where_its_result_steps_and_a_squaring_lands_on_two(native):
    # square_shr30's (y*y) >> 30 from h*h, h*l and l*l >> 17: off by a unit, it moves these results
    for a in [*log2_steps(4096), *(a for a, _ in EXACT_HALF_POWERS)]:
        assert native.lib.dsm_q16_log2(a) == fixed.q16_log2(a), a
