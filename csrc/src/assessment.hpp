// How a skill's assessments decide (tinydsm/model/assessment.py, the [assessment] table): a promising
// candidate re-assessed as the median of k executions, mastery on m of the last n assessments
// at f_thr, their history one bit mask in the skill's SkillStateH{k}, and a move skill's base
// re-assessed after r f = 0 learning executions in a row, counted in its SkillStateF{k}. All
// off (k = 1, m = n = 1, r = 0) is the paper's method. Integers only; pure.
#ifndef TINYDSM_ASSESSMENT_HPP
#define TINYDSM_ASSESSMENT_HPP

#include <stdint.h>

#include "sas.hpp"

namespace tinydsm {

/// Most executions a candidate's assessment may take (assessment.CANDIDATE_EXECUTIONS): the
/// median buffer's size.
constexpr uint32_t CANDIDATE_EXECUTIONS_MAX = 9;
/// The longest mastery window (assessment.MASTERY_WINDOW_MAX): the history word's bits.
constexpr uint32_t MASTERY_WINDOW_MAX = 32;
/// The most failing executions recheck_base_after waits for (assessment.RECHECK_AFTER_MAX): the
/// uint8 count's range.
constexpr uint32_t RECHECK_AFTER_MAX = 255;

/// The [assessment] table (assessment.AssessmentConfig).
struct AssessmentParams {
    uint8_t candidate_executions;  ///< k, odd, 1..9
    uint8_t mastery_passes;        ///< m, 1..n
    uint8_t mastery_window;        ///< n, 1..32; n > 1: the skill state keeps the history
    uint8_t recheck_base_after;    ///< r, 0..255; r > 0: a move skill's state counts its f = 0 executions
};

/// True for what the model's config allows.
constexpr bool assessment_valid(const AssessmentParams& a) {
    return a.candidate_executions % 2u == 1u && a.candidate_executions <= CANDIDATE_EXECUTIONS_MAX &&
           a.mastery_window >= 1u && a.mastery_window <= MASTERY_WINDOW_MAX && a.mastery_passes >= 1u &&
           a.mastery_passes <= a.mastery_window;
}

/// assessment.keeps_history: only a window over more than one assessment.
constexpr bool keeps_history(const AssessmentParams& a) { return a.mastery_window > 1u; }

/// history_push: shifted up, `passed` in bit 0, `window` (1..32) bits kept.
constexpr uint32_t history_push(uint32_t history, bool passed, uint32_t window) {
    const uint32_t mask = window >= 32u ? 0xFFFFFFFFu : (1u << window) - 1u;
    return ((history << 1) | (passed ? 1u : 0u)) & mask;
}

/// The set bits of a word (no builtin: the M0+ has no popcount instruction either way).
constexpr uint32_t ones(uint32_t v) {
    uint32_t n = 0;
    for (; v != 0u; v &= v - 1u) {
        ++n;
    }
    return n;
}

/// mastered: at least `passes` of the history's assessments were at f_thr.
constexpr bool mastered(uint32_t history, uint32_t passes) { return ones(history) >= passes; }

/// needs_reassessment: a candidate at least as fit as the accepted A, when k > 1.
constexpr bool needs_reassessment(int32_t f_first, int32_t f_cur, uint32_t k) { return k > 1u && f_first >= f_cur; }

/// fails_next: the count of f = 0 learning executions in a row after one more, assessed at f_new.
constexpr uint32_t fails_next(uint32_t fails, int32_t f_new) {
    return f_new <= 0 ? (fails >= RECHECK_AFTER_MAX ? RECHECK_AFTER_MAX : fails + 1u) : 0u;
}

/// needs_base_recheck: the base skill is re-assessed once `after` (> 0) executions in a row scored 0.
constexpr bool needs_base_recheck(uint32_t fails, uint32_t after) { return after > 0u && fails >= after; }

/// median_fitness: the middle of fs[0..k) for odd k <= 9, sorting fs in place. O(k^2).
inline int32_t median_fitness(int32_t* fs, uint32_t k) { return median_i32(fs, k); }

}  // namespace tinydsm

#endif
