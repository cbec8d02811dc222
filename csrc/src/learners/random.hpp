// Random search (Sec. IV-E; tinydsm/model/learners/random.py): a uniform random action every time,
// the lower-bound reference. Each candidate is drawn from the whole parameter range and
// always becomes the skill's A.
//
// The state is one RandomState{k} record (k in {1, 2}: dsm_layouts.hpp) in the image; `rec`
// points at its first byte, and the caller has checked that the record lies in the image.
#ifndef TINYDSM_LEARNERS_RANDOM_HPP
#define TINYDSM_LEARNERS_RANDOM_HPP

#include <stdint.h>

#include "params.hpp"
#include "rng.hpp"
#include "skills.hpp"

namespace tinydsm::random {

/// No parameters: the four calls keep one shape across learners.
struct RandomParams {};

/// sizeof RandomState{k}, or 0 for a k no skill kind has. O(1).
uint32_t record_bytes(uint32_t k);

/// A fresh state: the record zeroed. O(size). Precondition: record_bytes(k) != 0.
void init(uint8_t* rec, uint32_t k, const RandomParams& params);

/// cand_j = lo_j + below(hi_j - lo_j + 1), one draw each in order j = 0..k-1, into cand[0..k)
/// and the record's cand. O(k). Domain: lo_j <= hi_j, hi_j - lo_j <= 2^32 - 2 (a whole int32
/// range, where the model raises, gives lo_j and draws nothing). Precondition:
/// record_bytes(k) != 0.
void propose(uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
             const RandomParams& params, int32_t* cand);

/// Always true: random search keeps no memory of what worked. O(1). Draws nothing.
bool update(uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const RandomParams& params);

}  // namespace tinydsm::random

#endif
