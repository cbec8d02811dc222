// Fitness F = (t, r, o, f(.), f_threshold) (Sec. III-A-2, Eq. Fitness; tinydsm/model/fitness.py).
//
//     e_i = |o_i - t_i| / r_i,    f = 1 - ||e|| / sqrt(n),   clamped to [0, 1]
//
// Each e_i is a Q16.16 quotient rounded half away from zero, clamped to 16.0; sum e_i^2 is
// exact in Q32.32 (int64); ||e|| / sqrt(n) = isqrt(sum / n), one integer square root.
#ifndef TINYDSM_FITNESS_HPP
#define TINYDSM_FITNESS_HPP

#include <stdint.h>

#include "fixed.hpp"

namespace tinydsm {

/// e_i is clamped here: 16.0, so that 16 squares stay below 2^45.
constexpr int32_t E_CLAMP = 16 * Q16_ONE;
/// The longest vectors fitness takes (tinydsm.config.robot.MAX_OBSERVATIONS).
constexpr uint32_t MAX_OBSERVATIONS = 16;

/// e = |o - t| / r in Q16.16, rounded half away from zero, clamped to E_CLAMP. O(1).
/// |o - t| is formed in int64 (up to 2^32 - 1); r = 0 gives 0 for o = t, else E_CLAMP.
/// Domain r >= 0; r < 0 (the model raises) gives E_CLAMP.
int32_t error(int32_t t, int32_t r, int32_t o);

/// e_i = error(t_i, r_i, o_i) into out[0..n). O(n). Never fails.
void error_vector(const int32_t* t, const int32_t* r, const int32_t* o, uint32_t n, int32_t* out);

/// Scalar fitness f in Q16.16, in [0, Q16_ONE]. O(n). Domain: 1 <= n <= MAX_OBSERVATIONS,
/// every r_i >= 0. n = 0 (the model divides by zero) gives 0; n > 16 is still exact while
/// sum e_i^2 fits (n < 2^18), since each term is below 2^40.
int32_t fitness(const int32_t* t, const int32_t* r, const int32_t* o, uint32_t n);

}  // namespace tinydsm

#endif
