// The parameters of the decision path (tinydsm/model/params.py's ImParams, SaParams, QParams,
// LearnerParams).
//
// Field for field the model's frozen dataclasses, as the same Q16.16 integers (the generated
// dsm_config tables fill them; nothing is re-converted from floats). Strings become enums
// whose values are the positions of the model's name tuples.
#ifndef TINYDSM_PARAMS_HPP
#define TINYDSM_PARAMS_HPP

#include <stdint.h>

namespace tinydsm {

/// The post-threshold progress (tinydsm.model.params.PROGRESS_POST, in that order).
enum class ProgressPost : uint8_t { complement = 0, literal = 1, slope = 2 };

/// Intrinsic motivation (Appendix A, Table im-param), all Q16.16 but progress_post.
struct ImParams {
    int32_t N_init;        ///< novelty of a newly discovered skill, [0, 1000]
    int32_t N_limit;       ///< novelty ceiling, (0, 1000]
    int32_t beta;          ///< novelty decay when executed, [0, 1]
    int32_t gamma;         ///< novelty growth otherwise, [0, 1]
    int32_t p_scale;       ///< progress slope below the threshold, [0, 1000]
    int32_t p_offset;      ///< progress offset below the threshold, [0, 1000]
    int32_t p_post;        ///< the post-threshold parameter, [0, 1000]
    int32_t f_threshold;   ///< default fitness threshold of every skill, [0, 1]
    uint8_t progress_post; ///< a ProgressPost
    int32_t progress_min;  ///< lower bound of post-threshold progress; Q16_MIN means none
};

/// Simulated annealing (Sec. IV-E): T falls linearly from T_start to T_end by T_step.
struct SaParams {
    int32_t T_start;       ///< >= T_end
    int32_t T_end;         ///< > 0
    int32_t T_step;        ///< > 0
    int32_t energy_scale;  ///< fitness -> energy, >= 0
    int32_t step_gain;     ///< (0, 1]
    int32_t step_min;      ///< (0, 1]
};

/// The Q-table over local moves: single-step, epsilon-greedy.
struct QParams {
    int32_t alpha;      ///< [0, 1]
    int32_t eps_start;  ///< >= eps_end
    int32_t eps_end;    ///< >= 0
    int32_t eps_decay;  ///< (0, 1]
    int32_t step_gain;  ///< (0, 1]
    int32_t step_min;   ///< (0, 1]
};

/// Every learner's parameters (tinydsm.model.params.LearnerParams; its kind is resolved into each
/// skill's SkillSpec.learner): each learner reads its own.
struct LearnerParams {
    SaParams sa;
    QParams q;
};

}  // namespace tinydsm

#endif
