// The skill kinds of Sec. IV-C (tinydsm/model/skills.py): their learned parameters' ranges, action
// sequence A and fitness vectors (t, r, o).
//
// - atomic_linear / atomic_angular: (f1, f2), Q16.16 forces, at constant tau;
// - move_linear / move_angular: (tau,) in ms, with the base atomic skill's forces;
// - sequence: none; A is the fixed list of step skills (the agent composes it).
#ifndef TINYDSM_SKILLS_HPP
#define TINYDSM_SKILLS_HPP

#include <stdint.h>

#include "program.hpp"
#include "reasoner.hpp"
#include "sas.hpp"

namespace tinydsm {

/// The skill kinds (tinydsm.model.params.SKILL_KINDS, in that order).
/// `written`: a skill written in the skill language (tinydsm.model.params.WRITTEN), which the
/// generated tables alone describe.
enum class SkillKind : uint8_t { atomic_linear = 0, atomic_angular = 1, move_linear = 2, move_angular = 3, sequence = 4,
                                 written = 5 };

/// A skill's learning routine: none (sequences), then tinydsm.model.params.LEARNER_KINDS in order.
enum class LearnerKind : uint8_t { none = 0, sa = 1, q = 2, random = 3 };

/// No skill (a uint16 skill index; tinydsm.model.kg.NO_SKILL).
constexpr uint16_t NO_SKILL = 0xFFFF;
/// SkillState.flags bit: the learner's records are held (resource balancing).
constexpr uint8_t FLAG_LEARNER_LIVE = 1;
/// The most learned parameters and observations of any kind.
constexpr uint32_t MAX_PARAMS = 2;
constexpr uint32_t MAX_SKILL_OBSERVATIONS = 3;

/// The inclusive range of one learned parameter.
struct Range {
    int32_t lo;
    int32_t hi;
};

/// A learned or constant duration (int32 ms, a command field of format "int") as the command's
/// uint32; a negative value (outside the domain) is 0.
inline uint32_t command_ms(int32_t ms) { return ms < 0 ? 0u : static_cast<uint32_t>(ms); }

/// A skill's fitness (t, r, o) as generated straight-line code (dsm_skills.cpp, from its
/// SkillProgram's expressions, constants folded): the vectors of the observation obs (the
/// reasoner's fields, in order) into t, r, o (room for MAX_SKILL_OBSERVATIONS each); returns
/// n, the number of observations. O(terms).
using FitnessFn = uint32_t (*)(const int32_t* obs, int32_t* t, int32_t* r, int32_t* o);
/// A skill's A as generated straight-line code: one Action from the learned params and the
/// base skill's (base_params), every command field from its source; returns 1. O(fields).
using ActionsFn = uint32_t (*)(const int32_t* params, const int32_t* base_params, Action* out);

/// The integer fields of tinydsm.model.params.SkillSpec, in its order (names and KG edges are the
/// tables' business; `base` is SkillSpec.base as an index). Lengths Q16.16 mm, angles Q16.16
/// degrees, times ms.
struct SkillSpec {
    SkillKind kind;
    int32_t f_threshold;   ///< learned when fitness >= this (Q16.16)
    LearnerKind learner;
    uint32_t tau_ms;       ///< atomic kinds: the constant activation C_tau
    int32_t min_distance;  ///< atomic_linear: t0 = max(dx, this)
    int32_t psi_range;     ///< atomic_linear: r2
    int32_t min_angle;     ///< atomic_angular: t2 = max(dpsi, this)
    int32_t xy_range;      ///< atomic_angular: r0 = r1
    int32_t distance;      ///< move_linear: d_l
    int32_t angle;         ///< move_angular: d_a
    uint32_t tau_min_ms;   ///< move kinds: the learned tau's range
    uint32_t tau_max_ms;
    uint8_t repeat;        ///< sequence: how often the steps are repeated (1..64)
    int32_t range_mm;      ///< sequence: r of |dx|, |dy|
    uint8_t monitor_steps; ///< sequence: read the pose after each step (0 or 1)
    uint16_t base;         ///< move kinds: the skill whose forces it reuses; else NO_SKILL
    /// The fitness (t, r, o) and A as the generated straight-line functions of the skill's
    /// program (dsm_skills.cpp); the agent assesses and acts through them. Null in a spec of
    /// the C API's units (and actions_fn in a sequence's, which commands nothing itself).
    FitnessFn fitness_fn = nullptr;
    ActionsFn actions_fn = nullptr;
    /// The learned parameters' ranges as a generated table (SkillProgram.params): n_ranges of
    /// them. When null (a spec of the C API's units) the kind's own ranges are used.
    const Range* ranges = nullptr;
    uint8_t n_ranges = 0;
    /// The `[sas] sensors` index of the sensor the skill observes (AgentConfig.sensors), and
    /// whether its reasoner is the scalar one (that sensor's SensorSpec.scalar, kept here so a
    /// pose skill's reading and assessment look up no sensor).
    uint8_t sensor = 0;
    uint8_t scalar = 0;
};

/// The number of learned parameters k of the kind (SKILL_KINDS). O(1).
uint32_t n_params(const SkillSpec& spec);

/// The inclusive range of each learned parameter (forces Q16.16, tau ms) into out[0..k) (room
/// for MAX_PARAMS); returns k: the spec's table's, else its kind's. O(1). Never fails (a table
/// of more than MAX_PARAMS gives 0).
uint32_t param_ranges(const SkillSpec& spec, Range* out);

/// A of an atomic or move skill by its kind (the C API's units; the agent runs the generated
/// actions_fn): one Action, both motors started together for tau, into *out; returns 1. A
/// move skill takes its forces from base_params (its base skill's). A sequence's A is composed
/// by the agent (the model raises): returns 0 and writes nothing. O(1).
/// Domain: params as the learners leave them (forces in [-1, 1], tau in [0, 8000] ms).
uint32_t actions(const SkillSpec& spec, const int32_t* params, const int32_t* base_params, Action* out);

/// (t, r, o) of one execution's motion, exactly as Sec. IV-C specifies each skill, into
/// t, r, o (room for MAX_SKILL_OBSERVATIONS each); returns their number (the model's
/// n_observations: 3, 1 or 2 by kind). O(1).
/// Domain: a motion of observe() on packets in the pose domain (|dx|, |dy| < 2^31).
uint32_t fitness_vectors(const SkillSpec& spec, const Motion& m, int32_t* t, int32_t* r, int32_t* o);

}  // namespace tinydsm

#endif
