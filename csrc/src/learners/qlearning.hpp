// A Q-table learner (Sec. IV-E; tinydsm/model/learners/qlearning.py): alpha = 0.011, single-step
// updates, epsilon-greedy over the 3^k - 1 local moves of the k parameters, in one state.
//
// The reward of a move is the fitness change it brought, Q(a) += alpha * (r - Q(a)); a move
// is kept when it did not lower the fitness. After n_actions rejections in a row the current
// A is re-evaluated instead (always kept). Epsilon decays geometrically, once per update.
//
// The state is one QState{k} record (k in {1, 2}: dsm_layouts.hpp) in the image; `rec`
// points at its first byte, and the caller has checked that the record lies in the image.
#ifndef TINYDSM_LEARNERS_QLEARNING_HPP
#define TINYDSM_LEARNERS_QLEARNING_HPP

#include <stdint.h>

#include "params.hpp"
#include "rng.hpp"
#include "skills.hpp"

namespace tinydsm::qlearning {

/// Stored in `action` when the step re-evaluates the current A.
constexpr uint8_t REEVALUATE = 255;

/// 3^k - 1 moves (each parameter one step down, none or up, not all none). O(k).
uint32_t n_actions(uint32_t k);

/// sizeof QState{k}, or 0 for a k no skill kind has. O(1).
uint32_t record_bytes(uint32_t k);

/// True when the record's action is a move of the table or REEVALUATE (what update reads).
/// O(1). Precondition: record_bytes(k) != 0.
bool action_valid(const uint8_t* rec, uint32_t k);

/// A fresh state: the record zeroed, epsilon = eps_start. O(size). Precondition:
/// record_bytes(k) != 0 (else nothing is written).
void init(uint8_t* rec, uint32_t k, const QParams& params);

/// The candidate: after n_actions rejections, cur itself (action REEVALUATE, no draw);
/// else a move a, uniform when a q16_unit() draw is below epsilon (one below(n) draw), else
/// greedy (the first best Q, one below(#ties) draw on a tie), and each moved parameter steps
/// by d * (1 + below(w_j)), clamped to its range, in order j = 0..k-1. Writes action and cand
/// in the record and cand[0..k). O(3^k). Precondition: record_bytes(k) != 0.
void propose(uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
             const QParams& params, int32_t* cand);

/// Q(a) += alpha * ((f_new - f_cur) - Q(a)), epsilon = max(eps_end, epsilon * eps_decay),
/// rejections reset when accepted (f_new >= f_cur), else counted up to 255; REEVALUATE only
/// resets rejections and accepts. Draws nothing. O(1). Domain: fitness in [0, 1], |Q| <= 1,
/// alpha in [0, 1]; an action neither a move nor REEVALUATE (a corrupt record; the model
/// raises) returns false and writes nothing.
bool update(uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const QParams& params);

}  // namespace tinydsm::qlearning

#endif
