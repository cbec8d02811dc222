// Intrinsic motivation m(o, t) = n(o, t) * p(o, t) * d(o, t) (Sec. III-C, Appendix A;
// tinydsm/model/motivation.py). n, p, d are Q16.16 (int32); m is Q48.16 (int64).
#ifndef TINYDSM_MOTIVATION_HPP
#define TINYDSM_MOTIVATION_HPP

#include <stdint.h>

#include "fixed.hpp"
#include "params.hpp"
#include "rng.hpp"

namespace tinydsm {

/// n(o, t) from n(o, t-1): n * (1 - beta) when executed, else n + gamma * (N_limit - n).
/// O(1). Domain: the config caps (n in [0, 1,000], beta, gamma in [0, 1]); saturating
/// outside, never UB.
int32_t novelty_next(int32_t n, bool executed, const ImParams& im);

/// p(o, t) (Appendix A): below the threshold f * p_scale / f_threshold + p_offset (one
/// rounding); at or above it the im.progress_post variant, bounded below by progress_min.
/// O(1). Domain: f, f_threshold in [0, 1] (a progress_post beyond the enum reads as
/// complement, the model's else branch). Never fails.
int32_t progress(int32_t f, int32_t f_threshold, const ImParams& im);

/// d(o, t) = log2(2 + sum of the pred fitness) (Appendix A), one term at a time: add() each
/// fitness of pred(o) in ascending index order (the sum saturating), then value(). The agent
/// sums as it walks pred(o), with no list of it; difficulty() is the same over an array.
class Difficulty {
public:
    /// One more prerequisite's fitness. O(1).
    void add(int32_t f) { total_ = q16_add(total_, f); }
    /// log2 of 2 + the fitness added. O(1). Never fails.
    int32_t value() const { return q16_log2(total_); }

private:
    int32_t total_ = 2 * Q16_ONE;
};

/// d(o, t) of pred_fitness[0..n): a Difficulty fed the array. O(n). Never fails.
int32_t difficulty(const int32_t* pred_fitness, uint32_t n);

/// m = n * p * d in Q48.16, rounded half up at each product (q48_mul). O(1). Inside the
/// config caps the products stay in q48_mul's domain; outside they saturate.
int64_t motivation(int32_t n, int32_t p, int32_t d);

/// o_next = argmax of m over the pool (Eq. argmax): the candidate whose m is largest, the
/// first of `count`; on a tie of t > 1 candidates, one draw rng.below(t) picks among them in
/// their order (Argmax: the rng is drawn only then, as in the model). O(count), no extra
/// memory.
/// count = 0 (the model raises) returns 0xFFFF and draws nothing.
uint32_t select(const uint16_t* candidates, const int64_t* m, uint32_t count, Rng& rng);

}  // namespace tinydsm

#endif
