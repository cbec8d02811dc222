// Simulated annealing (Sec. IV-E; tinydsm/model/learners/annealing.py): T falls linearly from
// T_start to T_end by T_step, once per update.
//
// One proposal per execution: every parameter moves uniformly within its neighbourhood
// (proposal.hpp). A better or equal candidate is accepted; a worse one with probability
// exp(energy_scale * (f_new - f_cur) / T) (docs/paper-notes.md).
//
// The state is one SaState{k} record (k in {1, 2}: dsm_layouts.hpp) in the image; `rec`
// points at its first byte, and the caller has checked that the record lies in the image.
#ifndef TINYDSM_LEARNERS_ANNEALING_HPP
#define TINYDSM_LEARNERS_ANNEALING_HPP

#include <stdint.h>

#include "params.hpp"
#include "rng.hpp"
#include "skills.hpp"

namespace tinydsm::annealing {

/// sizeof SaState{k}, or 0 for a k no skill kind has. O(1).
uint32_t record_bytes(uint32_t k);

/// A fresh state: the record zeroed, temperature = T_start. O(size). Precondition:
/// record_bytes(k) != 0 (else nothing is written).
void init(uint8_t* rec, uint32_t k, const SaParams& params);

/// The candidate: cand_j = clamp(cur_j + below(2 w_j + 1) - w_j, lo_j, hi_j) in order j =
/// 0..k-1 (one draw each), into cand[0..k) and the record's cand. O(k). The sum is formed in
/// int64, so any int32 cur clamps as the model's does. Precondition: record_bytes(k) != 0.
void propose(uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
             const SaParams& params, int32_t* cand);

/// Whether the candidate of fitness f_new replaces the current one of f_cur: always when
/// f_new >= f_cur (no draw), else when q16_unit() < q16_exp(q16_muldiv(f_new - f_cur,
/// energy_scale, T)) (one draw); then T = max(T_end, T - T_step). O(1). Domain: fitness in
/// [0, 1], T in [T_end, T_start] (T = 0 saturates the exponent to -inf: never accepted).
bool update(uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const SaParams& params);

}  // namespace tinydsm::annealing

#endif
