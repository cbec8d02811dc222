#include "image_check.hpp"

#include <stddef.h>

#include "dsm_layouts.hpp"
#include "assessment.hpp"
#include "bitset.hpp"
#include "learners/qlearning.hpp"
#include "memory/regions.hpp"
#include "sas.hpp"
#include "skills.hpp"

namespace tinydsm {

namespace {

constexpr uint8_t CORRUPT = static_cast<uint8_t>(StepError::CORRUPT);
constexpr uint8_t BOOKKEEPING = static_cast<uint8_t>(StepError::BOOKKEEPING);

inline bool within(int32_t v, int32_t lo, int32_t hi) { return lo <= v && v <= hi; }

// The field rules, one helper each: the check runs once, at boot, so its flash matters more
// than its cycles (docs/target.md).

/// The int32 word at `p` lies in [lo, hi] (image_check._field).
inline bool in(const uint8_t* p, int32_t lo, int32_t hi) { return within(load_i32(p), lo, hi); }

/// The uint32 word at `p` is at most `hi`.
inline bool at_most(const uint8_t* p, uint32_t hi) { return load_u32a(p) <= hi; }

/// n words of `width` bytes (2 or 4) at `p` equal the config's table `want`.
bool same(const uint8_t* p, const void* want, uint32_t n, uint32_t width) {
    for (uint32_t j = 0; j < n; ++j) {
        const uint32_t got = width == 4u ? load_u32a(p + 4u * j) : load_u16a(p + 2u * j);
        const uint32_t w = width == 4u ? static_cast<const uint32_t*>(want)[j] : static_cast<const uint16_t*>(want)[j];
        if (got != w) {
            return false;
        }
    }
    return true;
}

/// The SkillHandle fields in the model's order of parts.
enum Part : uint32_t { STATE = 0, FITNESS = 1, SCHED = 2, STEPS = 3, LEARNER = 4, N_PARTS = 5 };

/// Each part's SkillHandle field and plan index.
constexpr uint32_t TableFields::*HANDLE_FIELD[N_PARTS] = {&TableFields::state, &TableFields::fitness,
                                                          &TableFields::sched, &TableFields::steps,
                                                          &TableFields::learner};
constexpr uint32_t SkillShape::*PLAN_INDEX[N_PARTS] = {&SkillShape::rec_state, &SkillShape::rec_fitness,
                                                       &SkillShape::rec_sched, &SkillShape::rec_steps,
                                                       &SkillShape::rec_learner};

/// The startup records' offsets, in the model's order (Agent._attach).
constexpr uint32_t AgentConfig::*STARTUP_AT[N_STARTUP] = {&AgentConfig::at_state, &AgentConfig::at_kg,
                                                          &AgentConfig::at_kg_work, &AgentConfig::at_table,
                                                          &AgentConfig::at_pose, &AgentConfig::at_command};

/// One check of one image (image_check._Checker).
class Checker {
public:
    Checker(const AgentConfig& cfg, Image image) : cfg_(cfg), img_(image) { MemoryMap::bind(image, cfg.regions, mem_); }

    [[nodiscard]] uint8_t run();

private:
    const uint8_t* at(uint32_t offset) const { return img_.data + offset; }
    const uint8_t* state(uint32_t f) const { return at(cfg_.at_state + f); }
    const uint8_t* handle(uint32_t i) const { return at(cfg_.at_table + cfg_.table.skill + i * cfg_.table.stride); }
    uint32_t handle_field(Part p) const { return cfg_.table.*HANDLE_FIELD[p]; }
    uint32_t plan_index(uint32_t i, Part p) const { return cfg_.shapes[i].*PLAN_INDEX[p]; }
    bool created(uint32_t i) const { return bitset::test(state(cfg_.state.created), i); }
    bool live(uint32_t i) const {
        const uint8_t* st = at(load_u32a(handle(i) + cfg_.table.state));
        return (load_u8(st + cfg_.shapes[i].st_flags) & FLAG_LEARNER_LIVE) != 0u;
    }

    [[nodiscard]] uint8_t allocators() const;
    bool agent_state() const;
    bool kg() const;
    bool sas() const;
    bool skill(uint32_t i) const;
    bool learner(uint32_t i, const uint8_t* rec) const;
    bool span(uint32_t k, uint32_t* lo, uint32_t* hi, uint32_t* r, bool* held) const;
    bool overlaps(uint64_t* in_use) const;
    [[nodiscard]] uint8_t bookkeeping(uint64_t in_use) const;

    const AgentConfig& cfg_;
    Image img_;
    MemoryMap mem_;
};

uint8_t Checker::run() {
    TINYDSM_TRY(allocators());
    if (!agent_state() || !kg() || !sas()) {
        return CORRUPT;
    }
    for (uint32_t i = 0; i < cfg_.n_skills; ++i) {
        if (!skill(i)) {
            return CORRUPT;
        }
    }
    uint64_t in_use = 0;
    if (!overlaps(&in_use)) {
        return CORRUPT;
    }
    return bookkeeping(in_use);
}

// 1. every arena's, then the buddy heap's invariants (MemoryMap.check_invariants' allocators)
uint8_t Checker::allocators() const { return mem_.check_invariants(); }

// 2. AgentState: the PRNG, the skill sets, `selected`
bool Checker::agent_state() const {
    const uint8_t* rng = state(cfg_.state.rng);
    if ((load_u32a(rng) | load_u32a(rng + 4) | load_u32a(rng + 8) | load_u32a(rng + 12)) == 0u) {
        return false;  // no seeded state reaches all-zero words
    }
    const uint32_t n = cfg_.n_skills;
    const uint8_t* made = state(cfg_.state.created);
    const uint32_t sets[3] = {cfg_.state.created, cfg_.state.pool, cfg_.state.learned};
    for (uint32_t s : sets) {
        for (uint32_t w = 0; w < cfg_.words; ++w) {
            const uint32_t word = bitset::load(state(s), w);
            const uint32_t past = n - w * bitset::WORD_BITS;  // skills of this word: > 0
            const uint32_t full = past >= bitset::WORD_BITS ? 0xFFFFFFFFu : (1u << past) - 1u;
            if ((word & ~full) != 0u || (s != cfg_.state.created && (word & ~bitset::load(made, w)) != 0u)) {
                return false;
            }
        }
    }
    const int32_t sel = load_i32(state(cfg_.state.selected));
    if (load_u32a(state(cfg_.state.step)) == 0u) {
        return sel == -1;
    }
    return sel >= 0 && static_cast<uint32_t>(sel) < n && created(static_cast<uint32_t>(sel));
}

// 3. KgTable is the config's KG, field by field; KgWork's visited set is empty
bool Checker::kg() const {
    const uint8_t* t = at(cfg_.at_kg);
    const kg::Graph& g = cfg_.graph;
    if (!same(t + cfg_.kg.available, g.available, cfg_.words, 4) ||
        !same(t + cfg_.kg.edge_start, g.edge_start, cfg_.n_skills + 1u, 4) ||
        !same(t + cfg_.kg.order, g.order, cfg_.n_skills, 2) || !same(t + cfg_.kg.edges, g.edges, cfg_.n_edges, 2)) {
        return false;
    }
    const uint8_t* visited = at(cfg_.at_kg_work + cfg_.kg.visited);
    for (uint32_t j = 0; j < cfg_.words; ++j) {
        if (bitset::load(visited, j) != 0u) {
            return false;
        }
    }
    return true;
}

// 4. PoseBuffer rows and the CommandBuffer
bool Checker::sas() const {
    const uint8_t* p = at(cfg_.at_pose);
    for (uint32_t row = 0; row < 3; ++row) {  // the pose domain (sas.hpp's pose_in_domain)
        if (load_u8(p + cfg_.sas.valid + row) > 1u || !in(p + cfg_.sas.x + 4u * row, -POSE_XY_MAX, POSE_XY_MAX) ||
            !in(p + cfg_.sas.y + 4u * row, -POSE_XY_MAX, POSE_XY_MAX) ||
            !in(p + cfg_.sas.psi + 4u * row, PSI_MIN, PSI_MAX)) {
            return false;
        }
    }
    const uint8_t* c = at(cfg_.at_command);
    for (uint32_t j = 0; j < cfg_.n_actuators; ++j) {  // each within its actuator type's ranges
        const ActuatorSpec& a = cfg_.actuators[j];
        if (!in(c + cfg_.sas.value + 4u * j, a.lo, a.hi) || !at_most(c + cfg_.sas.tau_ms + 4u * j, a.tau_max_ms)) {
            return false;
        }
    }
    return true;
}

// 5. one skill: its handles, each record's place, its records' fields, its learned bit
bool Checker::skill(uint32_t i) const {
    const SkillSpec& spec = cfg_.skills[i];
    const SkillShape& sh = cfg_.shapes[i];
    const uint8_t* h = handle(i);
    if (!created(i)) {
        for (uint32_t p = 0; p < N_PARTS; ++p) {
            if (load_u32a(h + handle_field(static_cast<Part>(p))) != NO_RECORD) {
                return false;
            }
        }
        return true;
    }
    const Part parts[4] = {STATE, FITNESS, SCHED, STEPS};
    for (Part p : parts) {
        const uint32_t addr = load_u32a(h + handle_field(p));
        const uint32_t r = plan_index(i, p);
        if (r == NO_PLAN ? addr != NO_RECORD : !mem_.block_placed(r, addr)) {
            return false;
        }
    }
    const uint8_t* st = at(load_u32a(h + cfg_.table.state));
    if (load_u16a(st + sh.st_id) != i) {
        return false;
    }
    const int32_t f = load_i32(st + sh.st_fitness);
    if (!in(st + sh.st_fitness, 0, Q16_ONE)) {
        return false;
    }
    Range ranges[MAX_PARAMS];
    const uint32_t k = param_ranges(spec, ranges);
    for (uint32_t j = 0; j < k && j < sh.k; ++j) {
        if (!in(st + sh.st_params + 4u * j, ranges[j].lo, ranges[j].hi)) {
            return false;
        }
    }
    const uint8_t flags = load_u8(st + sh.st_flags);
    const bool has_learner = sh.rec_learner != NO_PLAN;
    if ((flags & ~(has_learner ? FLAG_LEARNER_LIVE : 0u)) != 0u) {
        return false;
    }
    const bool is_live = (flags & FLAG_LEARNER_LIVE) != 0u;
    if (has_learner && !is_live && cfg_.regions.resource_balancing == 0u) {
        return false;
    }
    const uint8_t* fit = at(load_u32a(h + cfg_.table.fitness));
    for (uint32_t j = 0; j < sh.n_obs; ++j) {
        if (!in(fit + sh.fit_r + 4u * j, 0, INT32_MAX)) {
            return false;
        }
    }
    if (sh.rec_steps != NO_PLAN) {
        const uint8_t* steps = at(load_u32a(h + cfg_.table.steps));
        if (!same(steps + sh.steps_step, cfg_.seq_steps + sh.seq_first, sh.n_steps, 2)) {
            return false;
        }
        if (load_u8(steps + sh.steps_repeat) != spec.repeat) {
            return false;
        }
    }
    const uint8_t* sc = at(load_u32a(h + cfg_.table.sched));
    const int64_t m = load_i64(sc + cfg_.sched.motivation);
    const uint32_t step = load_u32a(state(cfg_.state.step));
    const int32_t n_max = cfg_.im.N_init > cfg_.im.N_limit ? cfg_.im.N_init : cfg_.im.N_limit;
    if (!in(sc + cfg_.sched.novelty, 0, n_max) || !in(sc + cfg_.sched.progress, PROGRESS_MIN, PROGRESS_MAX) ||
        !in(sc + cfg_.sched.difficulty, DIFFICULTY_MIN, DIFFICULTY_MAX) || m < -MOTIVATION_MAX ||
        m > MOTIVATION_MAX || !at_most(sc + cfg_.sched.last_selected, step) || !at_most(sc + cfg_.sched.count, step)) {
        return false;
    }
    const uint32_t addr = load_u32a(h + cfg_.table.learner);
    if (!has_learner) {
        if (addr != NO_RECORD) {
            return false;
        }
    } else if (is_live) {
        if (!mem_.block_placed(sh.rec_learner, addr) || !learner(i, at(addr))) {
            return false;
        }
    } else if (cfg_.regions.has_buddy != 0u) {  // paper: the block went back to the heap
        if (addr != NO_RECORD) {
            return false;
        }
    } else if (!mem_.block_placed(sh.rec_learner, addr)) {  // compact: the slot stays reserved
        return false;
    }
    bool learned = f >= spec.f_threshold;
    const AssessmentParams& rule = cfg_.assessment;
    if (sh.st_fails != 0u && load_u8(st + sh.st_fails) >= rule.recheck_base_after) {
        return false;  // recheck_base_after: the count is reset when it reaches r
    }
    if (keeps_history(rule)) {  // mastery on m of n: only the window's bits, at least m of them set
        const uint32_t hist = load_u32a(st + sh.st_history);
        const uint32_t beyond = rule.mastery_window >= 32u ? 0u : ~((1u << rule.mastery_window) - 1u);
        if ((hist & beyond) != 0u) {
            return false;
        }
        learned = mastered(hist, rule.mastery_passes);
    }
    return bitset::test(state(cfg_.state.learned), i) == learned;
}

// A held learner record's fields a step reads (image_check._Checker.learner). This switch is
// no second learner dispatch: it checks each kind's own record fields, which the learner
// table (learners/learners.hpp) does not describe, so it stays by kind.
bool Checker::learner(uint32_t i, const uint8_t* rec) const {
    const uint32_t k = cfg_.shapes[i].k;
    switch (cfg_.skills[i].learner) {
        case LearnerKind::sa: {
            const uint32_t t = k == 1 ? offsetof(layout::SaState1, temperature) : offsetof(layout::SaState2, temperature);
            return in(rec + t, cfg_.learner.sa.T_end, cfg_.learner.sa.T_start);
        }
        case LearnerKind::q: {
            const uint32_t n = qlearning::n_actions(k);
            const uint32_t q = k == 1 ? offsetof(layout::QState1, q) : offsetof(layout::QState2, q);
            const uint32_t eps = k == 1 ? offsetof(layout::QState1, epsilon) : offsetof(layout::QState2, epsilon);
            const uint32_t act = k == 1 ? offsetof(layout::QState1, action) : offsetof(layout::QState2, action);
            const uint32_t rej = k == 1 ? offsetof(layout::QState1, rejections) : offsetof(layout::QState2, rejections);
            for (uint32_t a = 0; a < n; ++a) {
                if (!in(rec + q + 4u * a, -Q_MAX, Q_MAX)) {
                    return false;
                }
            }
            const uint8_t action = load_u8(rec + act);
            return in(rec + eps, cfg_.learner.q.eps_end, cfg_.learner.q.eps_start) &&
                   (action < n || action == qlearning::REEVALUATE) && load_u8(rec + rej) <= n;
        }
        case LearnerKind::random:
        case LearnerKind::none:
            break;
    }
    return true;
}

// Record k as [lo, hi) of allocated bytes, its plan index `r`, and whether it is held (else
// a compact learner slot, reserved): the six startup records, then each skill's parts. False
// for one the image does not place.
bool Checker::span(uint32_t k, uint32_t* lo, uint32_t* hi, uint32_t* r, bool* held) const {
    *r = k;
    *held = true;
    if (k < N_STARTUP) {
        *lo = cfg_.*STARTUP_AT[k];
    } else {
        const uint32_t i = (k - N_STARTUP) / N_PARTS;
        const Part p = static_cast<Part>((k - N_STARTUP) % N_PARTS);
        *r = plan_index(i, p);
        if (!created(i) || *r == NO_PLAN) {
            return false;
        }
        *held = p != LEARNER || live(i);
        if (!*held && cfg_.regions.has_buddy != 0u) {  // paper: a released learner has no block
            return false;
        }
        *lo = load_u32a(handle(i) + handle_field(p));
    }
    *hi = *lo + mem_.block_bytes(*r);  // placed (rule 5): inside the image
    return true;
}

// 6. no two records overlap; each arena's records fill its used part; the heap's USED blocks
// are its records. Also sums MemoryStats.in_use as rule 7 wants it: every held record (a
// compact learner slot released is reserved, not held).
bool Checker::overlaps(uint64_t* in_use) const {
    const uint32_t total = N_STARTUP + N_PARTS * cfg_.n_skills;
    uint64_t filled[N_MODULES] = {};
    uint32_t heap_records = 0;
    *in_use = cfg_.regions.mm_bytes;
    for (uint32_t k = 0; k < total; ++k) {
        uint32_t lo = 0;
        uint32_t hi = 0;
        uint32_t r = 0;
        bool held = false;
        if (!span(k, &lo, &hi, &r, &held)) {
            continue;
        }
        for (uint32_t q = 0; q < k; ++q) {
            uint32_t lo2 = 0;
            uint32_t hi2 = 0;
            uint32_t r2 = 0;
            bool held2 = false;
            if (span(q, &lo2, &hi2, &r2, &held2) && lo < hi2 && lo2 < hi) {
                return false;
            }
        }
        *in_use += held ? hi - lo : 0u;
        const uint8_t a = mem_.arena_of(r);
        if (a == NO_ARENA) {
            ++heap_records;
        } else if (a < N_MODULES) {
            filled[a] += hi - lo;
        }
    }
    for (uint32_t a = 0; a < cfg_.regions.n_arenas && a < N_MODULES; ++a) {
        if (filled[a] != mem_.arena_top(a)) {
            return false;
        }
    }
    return cfg_.regions.has_buddy == 0u || mem_.used_blocks() == heap_records;
}

// 7. MemoryStats and the learner slots' live bits (MemoryMap.check_invariants' bookkeeping)
uint8_t Checker::bookkeeping(uint64_t in_use) const {
    if (in_use != mem_.in_use_bytes() || mem_.peak_bytes() < in_use || mem_.peak_bytes() > mem_.worst_in_use()) {
        return BOOKKEEPING;
    }
    const RegionPlan& plan = cfg_.regions;
    if (plan.slots == NO_PLAN) {
        return 0;
    }
    for (uint32_t w = 0; w < (plan.n_slots + 31u) / 32u; ++w) {  // no bit past the last slot
        const uint32_t word = load_u32a(at(plan.slots + 4u * w));
        const uint32_t past = plan.n_slots - 32u * w;
        if (past < 32u && (word >> past) != 0u) {
            return BOOKKEEPING;
        }
    }
    for (uint32_t i = 0; i < cfg_.n_skills; ++i) {
        const uint32_t r = cfg_.shapes[i].rec_learner;
        if (r != NO_PLAN && mem_.slot_live(r) != (created(i) && live(i))) {
            return BOOKKEEPING;
        }
    }
    return 0;
}

}  // namespace

uint8_t check_image(const AgentConfig& cfg, Image image) { return Checker(cfg, image).run(); }

}  // namespace tinydsm
