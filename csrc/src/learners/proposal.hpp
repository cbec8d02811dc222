// The neighbourhood shared by the local learners, SA and the Q-table
// (tinydsm/model/learners/proposal.py): the half-width of parameter j's step is
// span_j * max(gain * (1 - f_cur), step_min), at least one unit (docs/paper-notes.md).
#ifndef TINYDSM_LEARNERS_PROPOSAL_HPP
#define TINYDSM_LEARNERS_PROPOSAL_HPP

#include <stdint.h>

#include "skills.hpp"

namespace tinydsm::proposal {

/// max(1, q16_mul(hi - lo, max(q16_mul(gain, 1 - f_cur), step_min))). O(1). Domain: lo <= hi
/// with hi - lo < 2^31, f_cur in [0, 1] (the differences saturate outside, never UB).
int32_t half_width(int32_t lo, int32_t hi, int32_t f_cur, int32_t gain, int32_t step_min);

/// v clamped to [lo, hi]; v is an int64 so that a candidate formed beyond int32 clamps
/// exactly as the model's unbounded integer does. O(1). Precondition lo <= hi.
int32_t clamp(int64_t v, int32_t lo, int32_t hi);

/// half_width of each of the k ranges into out[0..k). O(k). Draws nothing.
void widths(const Range* ranges, uint32_t k, int32_t f_cur, int32_t gain, int32_t step_min, int32_t* out);

}  // namespace tinydsm::proposal

#endif
