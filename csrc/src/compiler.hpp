// What the runtime takes from the compiler: the two behaviours C++17 leaves to the
// implementation that the decision path relies on, stated once and checked here. GCC (the
// host's and arm-none-eabi's) defines both as below, and C++20 makes both the rule; a
// compiler that differs fails to build, never computes another trace.
//
// 1. A right shift of a negative signed value is arithmetic: it rounds toward minus
//    infinity (fixed.cpp's floors and rounding shifts, skills.cpp's t0 >> 2).
// 2. A conversion of an unsigned value to a signed type that cannot represent it is modular:
//    the result has the same two's-complement bits (fixed.cpp's wrapped sums, image.hpp's
//    i32_from_bits and i64_from_bits).
//
// A negative value is never shifted left (it is multiplied by 2^k), and signed overflow is
// never relied on: both stay undefined.
#ifndef TINYDSM_COMPILER_HPP
#define TINYDSM_COMPILER_HPP

#include <stdint.h>

static_assert((-1 >> 1) == -1 && (-3 >> 1) == -2, "right shift of a negative int is arithmetic");
static_assert((INT32_MIN >> 31) == -1, "right shift of a negative int32 is arithmetic");
static_assert((INT64_C(-1) >> 1) == -1 && (INT64_MIN >> 63) == -1, "right shift of a negative int64 is arithmetic");
static_assert(static_cast<int32_t>(UINT32_C(0x80000000)) == INT32_MIN &&
                  static_cast<int32_t>(UINT32_MAX) == -1,
              "uint32 to int32 is modular");
static_assert(static_cast<int64_t>(UINT64_C(0x8000000000000000)) == INT64_MIN &&
                  static_cast<int64_t>(UINT64_MAX) == -1,
              "uint64 to int64 is modular");

#endif
