// The learners by kind (tinydsm/model/learners/__init__.py's LEARNERS): the same four calls of each
// learning routine, behind one table, so the agent dispatches once where the model looks up
// learner_module(kind).
//
//     record_bytes(k)                                   sizeof its state record, 0: none
//     init(rec, k, params)                              fresh state
//     propose(rec, k, cur, f_cur, ranges, rng, params, cand)   the candidate (also in rec)
//     update(rec, k, f_new, f_cur, rng, params)         true if the candidate replaces cur
#ifndef TINYDSM_LEARNERS_LEARNERS_HPP
#define TINYDSM_LEARNERS_LEARNERS_HPP

#include <stdint.h>

#include "params.hpp"
#include "rng.hpp"
#include "skills.hpp"

namespace tinydsm {

/// One learner's four calls, each the learner module's own with its parameters picked.
struct Learner {
    uint32_t (*record_bytes)(uint32_t k);
    void (*init)(uint8_t* rec, uint32_t k, const LearnerParams& params);
    void (*propose)(uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
                    const LearnerParams& params, int32_t* cand);
    bool (*update)(uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const LearnerParams& params);
};

/// The learner of `kind` (learner_module), or nullptr for LearnerKind::none and any value
/// beyond the enum (a corrupt spec). O(1).
const Learner* learner_module(LearnerKind kind);

}  // namespace tinydsm

#endif
