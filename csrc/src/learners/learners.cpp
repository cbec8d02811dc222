#include "learners/learners.hpp"

#include "learners/annealing.hpp"
#include "learners/qlearning.hpp"
#include "learners/random.hpp"

namespace tinydsm {

namespace {

// LEARNERS: sa, q, random, in LearnerKind order from 1 (0 is none); each call is the
// module's own with its parameters picked from LearnerParams (the model's _learner_params).
constexpr Learner LEARNERS[3] = {
    {annealing::record_bytes,
     [](uint8_t* rec, uint32_t k, const LearnerParams& p) { annealing::init(rec, k, p.sa); },
     [](uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
        const LearnerParams& p, int32_t* cand) { annealing::propose(rec, k, cur, f_cur, ranges, rng, p.sa, cand); },
     [](uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const LearnerParams& p) {
         return annealing::update(rec, k, f_new, f_cur, rng, p.sa);
     }},
    {qlearning::record_bytes,
     [](uint8_t* rec, uint32_t k, const LearnerParams& p) { qlearning::init(rec, k, p.q); },
     [](uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
        const LearnerParams& p, int32_t* cand) { qlearning::propose(rec, k, cur, f_cur, ranges, rng, p.q, cand); },
     [](uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const LearnerParams& p) {
         return qlearning::update(rec, k, f_new, f_cur, rng, p.q);
     }},
    {random::record_bytes,
     [](uint8_t* rec, uint32_t k, const LearnerParams&) { random::init(rec, k, random::RandomParams{}); },
     [](uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
        const LearnerParams&, int32_t* cand) {
         random::propose(rec, k, cur, f_cur, ranges, rng, random::RandomParams{}, cand);
     },
     [](uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const LearnerParams&) {
         return random::update(rec, k, f_new, f_cur, rng, random::RandomParams{});
     }},
};

static_assert(static_cast<uint8_t>(LearnerKind::sa) == 1 && static_cast<uint8_t>(LearnerKind::q) == 2 &&
                  static_cast<uint8_t>(LearnerKind::random) == 3,
              "LEARNERS is indexed by LearnerKind - 1");

}  // namespace

const Learner* learner_module(LearnerKind kind) {
    const uint32_t i = static_cast<uint32_t>(kind) - 1u;  // none wraps past the table
    return i < 3u ? &LEARNERS[i] : nullptr;
}

}  // namespace tinydsm
