#include "agent.hpp"

#include "assessment.hpp"
#include "bitset.hpp"
#include "fitness.hpp"
#include "fixed.hpp"
#include "image_check.hpp"
#include "learners/learners.hpp"
#include "motivation.hpp"
#include "reasoner.hpp"
#include "rng.hpp"

namespace tinydsm {

namespace {

constexpr uint32_t M32 = 0xFFFFFFFFu;

/// A uint32 counter's next value: it saturates at 2^32 - 1 (_sat_inc).
uint32_t sat_inc(uint32_t n) { return n < M32 ? n + 1u : n; }

/// The code a step ends with when a dsm_io callback returns rc != 0 (tinydsm.h, dsm_io): rc
/// itself when it is REPLAY_EXHAUSTED or ACTIONS_FULL, whichever callback returned it, else IO.
/// Out of line: the three callers' failure paths share it (inlined, the core is 8 B larger).
__attribute__((noinline)) StepError callback_error(uint8_t rc) {
    const bool own = rc == static_cast<uint8_t>(StepError::REPLAY_EXHAUSTED) ||
                     rc == static_cast<uint8_t>(StepError::ACTIONS_FULL);
    return own ? static_cast<StepError>(rc) : StepError::IO;
}

/// The views of one created skill's records (SkillSlot), read from its SkillHandle. A cache
/// for one use only: creation and resource balancing move records within a step.
///
/// Every offset a handle gives is checked (4-aligned, its record inside the image) where it is
/// read: in a corrupt image a record may overlap the SkillTable or the skill sets, and a write
/// through it may change a handle or a set within the step, so no earlier check would hold.
/// A loop that needs one record reads that record alone (state_of, sched_of).
struct Slot {
    uint32_t i;
    const SkillSpec* spec;
    const SkillShape* shape;
    uint8_t* handle;
    uint8_t* state;
    uint8_t* fit;
    uint8_t* sched;
    uint8_t* steps;    ///< nullptr unless a sequence
    uint8_t* learner;  ///< nullptr unless its learner is held (FLAG_LEARNER_LIVE)
};

/// One step's binding of the config to the image: the model's Agent, minus the Python caches.
class Agent {
public:
    Agent(const AgentConfig& cfg, Image image) : cfg_(cfg), img_(image) {}

    StepError bind();
    StepError init(uint64_t seed);
    [[nodiscard]] uint8_t check();
    StepError step(const WorldIO& io, StepInfo& info);

private:
    [[nodiscard]] uint8_t check_header() const;
    StepError step_body();
    /// The startup records' image offsets, in plan order (plan_allocations' first six).
    const uint32_t* startup() {
        at_[0] = cfg_.at_state;
        at_[1] = cfg_.at_kg;
        at_[2] = cfg_.at_kg_work;
        at_[3] = cfg_.at_table;
        at_[4] = cfg_.at_pose;
        at_[5] = cfg_.at_command;
        return at_;
    }
    // -- views ------------------------------------------------------------------------------
    TINYDSM_INLINE uint8_t* at(uint32_t offset) const { return img_.data + offset; }
    TINYDSM_INLINE uint8_t* field(uint32_t f) const { return state_ + f; }
    TINYDSM_INLINE uint8_t* handle(uint32_t i) const { return table_ + cfg_.table.skill + i * cfg_.table.stride; }
    TINYDSM_INLINE uint32_t record_size(uint32_t r) const {
        return r < cfg_.regions.n_records ? cfg_.regions.records[r].size : 0;
    }
    /// True when a record of `size` bytes can sit at `offset`: 4-aligned, inside the image.
    TINYDSM_INLINE bool placed(uint32_t offset, uint32_t size) const {
        return aligned4(offset) && image_holds(img_.bytes, offset, size);
    }
    /// Skill i's record named by handle field `f`, of `size` bytes; nullptr unless placed.
    TINYDSM_INLINE uint8_t* record(uint32_t i, uint32_t f, uint32_t size) const {
        const uint32_t offset = load_u32a(handle(i) + f);
        return placed(offset, size) ? at(offset) : nullptr;
    }
    StepError view(uint32_t i, Slot& out) const;
    TINYDSM_INLINE uint8_t* state_of(uint32_t i) const {
        return record(i, cfg_.table.state, record_size(cfg_.shapes[i].rec_state));
    }
    TINYDSM_INLINE uint8_t* sched_of(uint32_t i) const {
        return record(i, cfg_.table.sched, record_size(cfg_.shapes[i].rec_sched));
    }
    TINYDSM_INLINE bool created(uint32_t i) const { return bitset::test(field(cfg_.state.created), i); }
    TINYDSM_INLINE bool pose_valid(uint32_t row) const { return load_u8(pose_ + cfg_.sas.valid + row) != 0u; }
    TINYDSM_INLINE int32_t fitness(const Slot& s) const { return load_i32(s.state + s.shape->st_fitness); }
    TINYDSM_INLINE uint8_t flags(const Slot& s) const { return load_u8(s.state + s.shape->st_flags); }
    TINYDSM_INLINE int32_t param(const Slot& s, uint32_t j) const {
        return load_i32(s.state + s.shape->st_params + 4u * j);
    }
    void event(Event e, uint32_t i);

    // -- the model's methods, same names ----------------------------------------------------
    StepError learned_mask();
    bool mastered(const Slot& s) const;
    bool mastered_state(uint32_t i, const uint8_t* state) const;
    void set_fitness(const Slot& s, int32_t f);
    void mark_learned(uint32_t i, bool learned);
    TINYDSM_INLINE StepError read_fitness(uint32_t i, int32_t* f) const;
    StepError fitness_of(uint32_t i, int32_t* f) const;
    StepError create(uint32_t i);
    StepError acquire_learner(const Slot& s, bool again);
    StepError score(uint32_t i, int64_t* m);
    StepError select(Argmax<int64_t>& best, uint32_t* sel);
    StepError actions_for(const Slot& s, const int32_t* params, Action* out) const;
    StepError read(const Slot& s, uint32_t row, bool* ok);
    StepError read_pose(uint32_t row, bool* ok);
    StepError read_scalar(uint8_t sensor, const SensorSpec& ss, uint32_t row, bool* ok);
    Pose pose(uint32_t row) const;
    void read_pose_copy(uint32_t src, uint32_t dst);
    StepError execute(uint32_t sel, Slot& s);
    /// Out of line: its two callers would each take a copy of it under -O3 (the SDK's default).
    __attribute__((noinline)) StepError run_segment(const Slot& s, const int32_t* params);
    StepError run_sequence(const Slot& s);
    StepError run(const Action& a);
    StepError assess(const Slot& s, const Pose& start, const Pose& end, int32_t* f);
    StepError reassess(const Slot& s, const int32_t* cand, int32_t f_first, int32_t* f);
    /// Inlined in both its callers (a sequence's steps, a base's re-assessment): a MOVE SQUARE
    /// step monitors eight steps, and a call each would cost it ~180 cycles.
    TINYDSM_INLINE StepError monitor(const Slot& s, const Pose& start, const Pose& end);
    /// Out of line and cold: off by default, it must not change how the step around it is inlined.
    __attribute__((noinline, cold)) StepError recheck_base(Slot& s, int32_t f_new);
    void threshold_events(uint32_t i, bool was, bool now);
    StepError balance(const Slot& s);
    void buffer_command(const Action& a);
    bool executed(uint32_t sel, const Slot& s, uint32_t i) const;

    const AgentConfig& cfg_;
    Image img_;
    MemoryMap mem_;    // bound by bind(), before any use
    uint8_t* state_ = nullptr;
    kg::KgTable kg_;   // bound by bind()
    kg::KgWork work_;  // bound by bind()
    uint8_t* table_ = nullptr;
    uint8_t* pose_ = nullptr;
    uint8_t* cmd_ = nullptr;
    Rng rng_{{1, 0, 0, 0}};
    const WorldIO* io_ = nullptr;
    StepInfo* info_ = nullptr;
    uint32_t at_[N_STARTUP];  // written by startup() before any use
    uint32_t rechecked_ = NO_SKILL;  // the base skill recheck_base executed this step, if any
};

StepError Agent::bind() {
    if (img_.data == nullptr) {
        return StepError::ARGUMENT;
    }
    if (!base_aligned(img_.data)) {
        return StepError::ARGUMENT;  // the image's words are read as words
    }
    if (img_.bytes != cfg_.image_bytes) {
        return StepError::IMAGE_SIZE;
    }
    // The plan, the startup records' placement and pose_samples are the config's own, proven
    // by its static_assert of check_config (dsm_config.cpp): nothing of them to check here.
    MemoryMap::bind(img_, cfg_.regions, mem_);
    state_ = at(cfg_.at_state);
    kg_ = kg::KgTable{at(cfg_.at_kg + cfg_.kg.available), at(cfg_.at_kg + cfg_.kg.edge_start),
                      at(cfg_.at_kg + cfg_.kg.order), at(cfg_.at_kg + cfg_.kg.edges), cfg_.n_skills, cfg_.n_edges};
    work_ = kg::KgWork{at(cfg_.at_kg_work + cfg_.kg.visited), at(cfg_.at_kg_work + cfg_.kg.stack), cfg_.n_skills};
    table_ = at(cfg_.at_table);
    pose_ = at(cfg_.at_pose);
    cmd_ = at(cfg_.at_command);
    return StepError::OK;
}

// The views of skill i < n's records (see Slot): CORRUPT when its handle names a record that
// is not placed; the learner's is read only while FLAG_LEARNER_LIVE says it is held.
StepError Agent::view(uint32_t i, Slot& out) const {
    const SkillShape& sh = cfg_.shapes[i];
    out.i = i;  // every field assigned below (a braced initialiser costs a memset here)
    out.spec = &cfg_.skills[i];
    out.shape = &sh;
    out.handle = handle(i);
    out.state = record(i, cfg_.table.state, record_size(sh.rec_state));
    out.fit = record(i, cfg_.table.fitness, record_size(sh.rec_fitness));
    out.sched = record(i, cfg_.table.sched, record_size(sh.rec_sched));
    if (out.state == nullptr || out.fit == nullptr || out.sched == nullptr) {
        return StepError::CORRUPT;
    }
    out.steps = nullptr;
    if (sh.rec_steps != NO_PLAN) {
        out.steps = record(i, cfg_.table.steps, record_size(sh.rec_steps));
        if (out.steps == nullptr) {
            return StepError::CORRUPT;
        }
    }
    out.learner = nullptr;
    if (sh.rec_learner != NO_PLAN && (flags(out) & FLAG_LEARNER_LIVE) != 0u) {
        out.learner = record(i, cfg_.table.learner, sh.learner_bytes);
        if (out.learner == nullptr) {
            return StepError::CORRUPT;
        }
    }
    return StepError::OK;
}

void Agent::event(Event e, uint32_t i) {
    if (info_ == nullptr) {
        return;
    }
    if (info_->n_events < MAX_EVENTS) {
        info_->events[info_->n_events] = dsm_event{static_cast<uint8_t>(e), 0, static_cast<uint16_t>(i)};
    }
    if (info_->n_events < 0xFFFFu) {
        ++info_->n_events;
    }
}

// -- startup -----------------------------------------------------------------------------

StepError Agent::init(uint64_t seed) {
    for (uint32_t k = 0; k < img_.bytes; ++k) {
        img_.data[k] = 0;
    }
    TINYDSM_TRY(mem_.init());
    // _attach: the startup records, in plan order, land where the plan put them
    const uint32_t* want = startup();
    for (uint32_t r = 0; r < N_STARTUP; ++r) {
        uint32_t addr = 0;
        TINYDSM_TRY(mem_.alloc(r, &addr));
        if (addr != want[r]) {
            return StepError::CORRUPT;
        }
    }
    store_u32a(field(cfg_.state.magic), IMAGE_MAGIC);
    store_u32a(field(cfg_.state.version), cfg_.version);
    store_u32a(field(cfg_.state.image_bytes), cfg_.image_bytes);
    store_u32a(field(cfg_.state.plan_hash), cfg_.plan_hash);
    kg::write(kg_, cfg_.graph);
    for (uint32_t i = 0; i < cfg_.n_skills; ++i) {  // no skill holds a record yet
        uint8_t* h = handle(i);
        const uint32_t parts[5] = {cfg_.table.state, cfg_.table.fitness, cfg_.table.sched, cfg_.table.steps,
                                   cfg_.table.learner};
        for (uint32_t f : parts) {
            store_u32a(h + f, NO_RECORD);
        }
    }
    store_i32(field(cfg_.state.selected), -1);
    const Rng rng = Rng::seeded(seed, STREAM_AGENT);
    for (uint32_t j = 0; j < 4; ++j) {
        store_u32a(field(cfg_.state.rng) + 4u * j, rng.s[j]);
    }
    return StepError::OK;
}

uint8_t Agent::check() {
    const uint8_t head = check_header();  // Agent.from_image's refusals, in its order
    return head != 0u ? head : check_image(cfg_, img_);
}

// -- queries -----------------------------------------------------------------------------

// learned_mask(): the created skills at or above their threshold, into AgentState.learned.
// The model reads the mask before the pool query and stores it at the step's end; the field
// holds that same mask between steps, so writing it here changes no byte. Within the step the field follows each fitness
// write (set_fitness) and creation, so at the end it is the model's mask with no second pass.
StepError Agent::learned_mask() {
    uint8_t* learned = field(cfg_.state.learned);
    const uint8_t* made = field(cfg_.state.created);
    // Word by word: only the created skills' bits are visited, and each word of the mask is
    // formed in a register and stored once. O(n / 32 + created).
    for (uint32_t w = 0; w < cfg_.words; ++w) {
        const uint32_t word = bitset::load(made, w);
        uint32_t mask = 0;
        for (uint32_t b = 0; b < bitset::WORD_BITS && (word >> b) != 0u; ++b) {
            const uint32_t i = w * bitset::WORD_BITS + b;
            if (((word >> b) & 1u) == 0u || i >= cfg_.n_skills) {
                continue;
            }
            const uint8_t* state = state_of(i);  // i is created
            if (state == nullptr) {
                return StepError::CORRUPT;
            }
            if (mastered_state(i, state)) {
                mask |= 1u << b;
            }
        }
        bitset::store(learned, w, mask);
    }
    return StepError::OK;
}

// Skill i's bit of AgentState.learned.
void Agent::mark_learned(uint32_t i, bool learned) {
    uint8_t* mask = field(cfg_.state.learned);
    if (learned) {
        bitset::set(mask, i);
    } else {
        bitset::clear(mask, i);
    }
}

// _mastered: skill i learned, from its state record: f >= f_thr, or m of its last n
// assessments at f_thr when the state keeps a history (assessment.hpp).
bool Agent::mastered_state(uint32_t i, const uint8_t* state) const {
    if (!keeps_history(cfg_.assessment)) {
        return load_i32(state + cfg_.shapes[i].st_fitness) >= cfg_.skills[i].f_threshold;
    }
    return tinydsm::mastered(load_u32a(state + cfg_.shapes[i].st_history), cfg_.assessment.mastery_passes);
}

bool Agent::mastered(const Slot& s) const { return mastered_state(s.i, s.state); }

// _set_fitness: a new assessment of s's skill: its fitness, its mastery history, and its bit
// of the learned mask to match.
void Agent::set_fitness(const Slot& s, int32_t f) {
    store_i32(s.state + s.shape->st_fitness, f);
    if (keeps_history(cfg_.assessment)) {
        uint8_t* h = s.state + s.shape->st_history;
        store_u32a(h, history_push(load_u32a(h), f >= s.spec->f_threshold, cfg_.assessment.mastery_window));
    }
    mark_learned(s.i, mastered(s));
}

// Created skill i's fitness, from its state record: CORRUPT when that is not placed.
StepError Agent::read_fitness(uint32_t i, int32_t* f) const {
    const uint8_t* state = state_of(i);
    if (state == nullptr) {
        return StepError::CORRUPT;
    }
    *f = load_i32(state + cfg_.shapes[i].st_fitness);
    return StepError::OK;
}

// A skill's fitness, 0 before it is created (the model's fitness_of).
StepError Agent::fitness_of(uint32_t i, int32_t* f) const {
    *f = 0;
    return i < cfg_.n_skills && created(i) ? read_fitness(i, f) : StepError::OK;
}

// -- the loop ----------------------------------------------------------------------------

StepError Agent::step(const WorldIO& io, StepInfo& info) {
    io_ = &io;
    info_ = &info;
    const uint8_t c = check_header();
    if (c != 0u) {
        return static_cast<StepError>(c);
    }
    for (uint32_t j = 0; j < 4; ++j) {  // the PRNG is the image's four words
        rng_.s[j] = load_u32a(field(cfg_.state.rng) + 4u * j);
    }
    const StepError e = step_body();
    for (uint32_t j = 0; j < 4; ++j) {
        store_u32a(field(cfg_.state.rng) + 4u * j, rng_.s[j]);
    }
    return e;
}

uint8_t Agent::check_header() const {
    if (load_u32a(field(cfg_.state.magic)) != IMAGE_MAGIC) {
        return static_cast<uint8_t>(StepError::IMAGE_MAGIC);
    }
    if (load_u32a(field(cfg_.state.version)) != cfg_.version) {
        return static_cast<uint8_t>(StepError::IMAGE_VERSION);
    }
    if (load_u32a(field(cfg_.state.image_bytes)) != cfg_.image_bytes) {
        return static_cast<uint8_t>(StepError::IMAGE_SIZE);
    }
    if (load_u32a(field(cfg_.state.plan_hash)) != cfg_.plan_hash) {
        return static_cast<uint8_t>(StepError::PLAN_HASH);
    }
    return 0;
}

StepError Agent::step_body() {
    const uint32_t step = load_u32a(field(cfg_.state.step));
    info_->step = step;
    TINYDSM_TRY(learned_mask());
    // the pool goes straight into AgentState.pool: creating a skill does not read it
    uint8_t* pool = field(cfg_.state.pool);
    TINYDSM_TRY(kg::query_pool(kg_, field(cfg_.state.learned), pool));
    for (uint32_t i = 0; i < cfg_.n_skills; ++i) {
        if (bitset::test(pool, i) && !created(i)) {
            TINYDSM_TRY(create(i));
            event(Event::discovered, i);
        }
    }
    // m for every member in KG order: motivation.select's first pass on the way
    Argmax<int64_t> best;
    uint32_t members = 0;
    for (uint32_t i = 0; i < cfg_.n_skills; ++i) {
        if (!bitset::test(pool, i)) {
            continue;
        }
        int64_t m = 0;
        TINYDSM_TRY(score(i, &m));
        best.offer(m);
        ++members;
    }
    info_->pool_count = members;
    if (members == 0) {
        return StepError::POOL_EMPTY;  // "the skill pool is empty: there is nothing to develop"
    }
    uint32_t sel = 0;
    TINYDSM_TRY(select(best, &sel));
    store_i32(field(cfg_.state.selected), static_cast<int32_t>(sel));
    info_->selected = static_cast<int32_t>(sel);
    Slot s;  // written by execute(): sel's view as the step leaves it
    TINYDSM_TRY(execute(sel, s));
    TINYDSM_TRY(balance(s));  // balancing moves only the learner record: s.sched and s.steps stay
    for (uint32_t i = 0; i < cfg_.n_skills; ++i) {  // "executed at t" includes a sequence's steps
        if (!bitset::test(pool, i)) {
            continue;
        }
        uint8_t* sched = sched_of(i);
        if (sched == nullptr) {
            return StepError::CORRUPT;
        }
        uint8_t* n = sched + cfg_.sched.novelty;
        store_i32(n, novelty_next(load_i32(n), executed(sel, s, i), cfg_.im));
    }
    store_u32a(s.sched + cfg_.sched.last_selected, step);
    store_u32a(s.sched + cfg_.sched.count, sat_inc(load_u32a(s.sched + cfg_.sched.count)));
    // AgentState.learned is already the end-of-step mask (learned_mask)
    store_u32a(field(cfg_.state.step), sat_inc(step));
    return StepError::OK;
}

// The skills a step executed: the selected one and the step skills of a sequence (its
// SequenceSteps record, as the model reads it).
bool Agent::executed(uint32_t sel, const Slot& s, uint32_t i) const {
    if (i == sel || i == rechecked_) {
        return true;
    }
    if (s.steps != nullptr) {
        for (uint32_t j = 0; j < s.shape->n_steps; ++j) {
            if (load_u16a(s.steps + s.shape->steps_step + 2u * j) == i) {
                return true;
            }
        }
    }
    return false;
}

// _create: the skill's records from its plan entries, A initialised, novelty N_init.
StepError Agent::create(uint32_t i) {
    const SkillSpec& spec = cfg_.skills[i];
    const SkillShape& sh = cfg_.shapes[i];
    uint32_t st = 0;
    uint32_t fi = 0;
    uint32_t sp = NO_RECORD;
    uint32_t sc = 0;
    TINYDSM_TRY(mem_.alloc(sh.rec_state, &st));
    TINYDSM_TRY(mem_.alloc(sh.rec_fitness, &fi));
    if (sh.rec_steps != NO_PLAN) {
        TINYDSM_TRY(mem_.alloc(sh.rec_steps, &sp));
    }
    TINYDSM_TRY(mem_.alloc(sh.rec_sched, &sc));
    if (!placed(st, record_size(sh.rec_state)) || !placed(fi, record_size(sh.rec_fitness)) ||
        !placed(sc, record_size(sh.rec_sched)) || (sp != NO_RECORD && !placed(sp, record_size(sh.rec_steps)))) {
        return StepError::CORRUPT;  // the allocator's results: before they are written to
    }
    uint8_t* h = handle(i);
    store_u32a(h + cfg_.table.state, st);
    store_u32a(h + cfg_.table.fitness, fi);
    store_u32a(h + cfg_.table.sched, sc);
    if (sp != NO_RECORD) {
        store_u32a(h + cfg_.table.steps, sp);
    }
    uint8_t* state = at(st);
    store_u16a(state + sh.st_id, static_cast<uint16_t>(i));
    Range ranges[MAX_PARAMS];
    const uint32_t k = param_ranges(spec, ranges);
    for (uint32_t j = 0; j < k && j < sh.k; ++j) {
        const Range r = ranges[j];
        int32_t v = 0;
        if (cfg_.initial_random != 0u) {  // uniform in [lo, hi]; else A starts empty
            const uint32_t width = static_cast<uint32_t>(static_cast<int64_t>(r.hi) - r.lo) + 1u;
            v = static_cast<int32_t>(r.lo + static_cast<int64_t>(rng_.below(width)));
        } else {
            v = r.lo > (r.hi < 0 ? r.hi : 0) ? r.lo : (r.hi < 0 ? r.hi : 0);  // max(lo, min(0, hi))
        }
        store_i32(state + sh.st_params + 4u * j, v);
    }
    if (sp != NO_RECORD) {
        uint8_t* steps = at(sp);
        for (uint32_t j = 0; j < sh.n_steps; ++j) {
            store_u16a(steps + sh.steps_step + 2u * j, cfg_.seq_steps[sh.seq_first + j]);
        }
        store_u8(steps + sh.steps_repeat, spec.repeat);
    }
    store_i32(at(sc) + cfg_.sched.novelty, cfg_.im.N_init);
    if (sh.rec_learner != NO_PLAN) {
        Slot s;  // written by view() before any use
        TINYDSM_TRY(view(i, s));
        TINYDSM_TRY(acquire_learner(s, false));
    }
    bitset::set(field(cfg_.state.created), i);
    // its fitness is 0 and its history empty (the record is zeroed)
    mark_learned(i, !keeps_history(cfg_.assessment) && 0 >= spec.f_threshold);
    return StepError::OK;
}

// _acquire_learner: a fresh (zeroed, initialised) learner record, its handle, the live flag.
StepError Agent::acquire_learner(const Slot& s, bool again) {
    const SkillShape& sh = *s.shape;
    uint32_t addr = 0;
    TINYDSM_TRY(again ? mem_.reacquire(sh.rec_learner, load_u32a(s.handle + cfg_.table.learner), &addr)
                      : mem_.alloc(sh.rec_learner, &addr));
    if (!placed(addr, sh.learner_bytes)) {
        return StepError::CORRUPT;
    }
    // the learner's own record size for k must be the plan's: the units place its fields
    const Learner* learner = learner_module(s.spec->learner);
    if (learner == nullptr) {
        return StepError::CORRUPT;
    }
    const uint32_t bytes = learner->record_bytes(sh.k);
    if (bytes == 0 || bytes != sh.learner_bytes) {
        return StepError::CORRUPT;
    }
    learner->init(at(addr), sh.k, cfg_.learner);
    store_u32a(s.handle + cfg_.table.learner, addr);
    store_u8(s.state + sh.st_flags, static_cast<uint8_t>(flags(s) | FLAG_LEARNER_LIVE));
    return StepError::OK;
}

// _score: p, pred(o) and d, m; all three kept in the skill's SchedulerEntry.
StepError Agent::score(uint32_t i, int64_t* m) {
    uint8_t* sched = sched_of(i);  // its fitness and scheduler entry: no whole view
    int32_t f = 0;
    StepError e = read_fitness(i, &f);  // a pool member is created
    if (sched == nullptr || e != StepError::OK) {
        return StepError::CORRUPT;
    }
    const int32_t p = progress(f, cfg_.skills[i].f_threshold, cfg_.im);
    uint32_t found = 0;
    e = kg::query_pred(kg_, work_, i, &found);
    // motivation.difficulty over sorted(pred): fed as the walk's visited set is read, in
    // ascending index order, so no list is needed (word by word, skipping empty words:
    // O(n / 32 + |pred|) for a sparse pred)
    Difficulty difficulty;
    for (uint32_t w = 0; w < cfg_.words && e == StepError::OK && found != 0; ++w) {
        const uint32_t word = bitset::load(work_.visited, w);
        for (uint32_t b = 0; b < bitset::WORD_BITS && (word >> b) != 0u && e == StepError::OK; ++b) {
            if (((word >> b) & 1u) != 0u) {
                int32_t fj = 0;
                e = fitness_of(w * bitset::WORD_BITS + b, &fj);
                difficulty.add(fj);
            }
        }
    }
    kg::release_pred(work_);
    TINYDSM_TRY(e);
    const int32_t d = difficulty.value();
    const int32_t n = load_i32(sched + cfg_.sched.novelty);
    *m = motivation(n, p, d);
    store_i32(sched + cfg_.sched.progress, p);
    store_i32(sched + cfg_.sched.difficulty, d);
    store_i64(sched + cfg_.sched.motivation, *m);
    return StepError::OK;
}

// motivation.select over the pool, streamed (Argmax): `best` has seen every member's m, in
// KG order, as it was scored; its draw, the one the model makes, and the second pass over
// the m just stored in the members' SchedulerEntry records give the argmax.
StepError Agent::select(Argmax<int64_t>& best, uint32_t* sel) {
    best.draw(rng_);
    const uint8_t* pool = field(cfg_.state.pool);
    for (uint32_t i = 0; i < cfg_.n_skills; ++i) {
        if (!bitset::test(pool, i)) {
            continue;
        }
        const uint8_t* sched = sched_of(i);
        if (sched == nullptr) {
            return StepError::CORRUPT;
        }
        if (best.is_pick(load_i64(sched + cfg_.sched.motivation))) {
            *sel = i;
            return StepError::OK;
        }
    }
    return StepError::CORRUPT;  // two pool skills share one SchedulerEntry
}

// _actions_for: A with the given parameters; a move skill takes its base skill's forces.
StepError Agent::actions_for(const Slot& s, const int32_t* params, Action* out) const {
    int32_t base[MAX_PARAMS] = {0, 0};
    const uint16_t b = s.spec->base;
    if (b != NO_SKILL) {
        if (b >= cfg_.n_skills || !created(b)) {
            return StepError::CORRUPT;  // the model indexes the base skill's params
        }
        const SkillShape& bsh = cfg_.shapes[b];
        const uint8_t* state_b = state_of(b);  // only its A: no whole view
        if (state_b == nullptr) {
            return StepError::CORRUPT;
        }
        const uint8_t* params_b = state_b + bsh.st_params;
        for (uint32_t j = 0; j < bsh.k && j < MAX_PARAMS; ++j) {
            base[j] = load_i32(params_b + 4u * j);
        }
    }
    const ActionsFn act = s.spec->actions_fn;  // the skill's generated A (dsm_skills.cpp)
    return act != nullptr && act(params, base, out) == 1u ? StepError::OK : StepError::CORRUPT;
}

// _read: one reading of skill s's sensor into PoseBuffer row `row`: a pose (read_pose) or a
// scalar (read_scalar).
StepError Agent::read(const Slot& s, uint32_t row, bool* ok) {
    if (s.spec->scalar == 0u) {
        return read_pose(row, ok);
    }
    const uint8_t sensor = s.spec->sensor;
    if (sensor >= cfg_.n_sensors || cfg_.sensors[sensor].scalar == 0u) {
        return StepError::CORRUPT;  // the generator writes a scalar sensor of the SAS
    }
    return read_scalar(sensor, cfg_.sensors[sensor], row, ok);
}

// One packet of a scalar sensor (no median), its value in the row's x, y = psi = 0; a value
// outside the type's range never reaches the reasoner: the row keeps its last reading, is
// marked not valid, and the refusal is counted in bad_poses, as a pose's.
StepError Agent::read_scalar(uint8_t sensor, const SensorSpec& ss, uint32_t row, bool* ok) {
    if (io_->read_scalar == nullptr) {
        return StepError::IO;
    }
    ScalarPacket p{0, 0};
    const uint8_t rc = io_->read_scalar(io_->ctx, sensor, &p);
    if (rc != 0u) {
        return callback_error(rc);
    }
    ++info_->n_scalars;
    *ok = ss.lo <= p.value && p.value <= ss.hi;
    if (*ok) {
        store_i32(pose_ + cfg_.sas.x + 4u * row, p.value);
        store_i32(pose_ + cfg_.sas.y + 4u * row, 0);
        store_i32(pose_ + cfg_.sas.psi + 4u * row, 0);
        store_u32a(pose_ + cfg_.sas.seq + 4u * row, p.seq);
    } else {
        store_u32a(field(cfg_.state.bad_poses), sat_inc(load_u32a(field(cfg_.state.bad_poses))));
    }
    store_u8(pose_ + cfg_.sas.valid + row, *ok ? 1u : 0u);
    return StepError::OK;
}

// _read_pose: one reading into PoseBuffer row `row`: cfg_.pose_samples packets, all read, and
// their median kept. A packet outside the pose domain never reaches the reasoner: a reading
// with one is refused whole, the row keeps its last packet, is marked not valid, and is counted.
StepError Agent::read_pose(uint32_t row, bool* ok) {
    Pose ps[POSE_SAMPLES_MAX];  // ps[i] written by the callback that returns 0 for it (dsm_io)
    const uint32_t n = cfg_.pose_samples;
    *ok = true;
    uint32_t i = 0;
    do {  // n >= 1 (check_config, static_asserted for the config), so ps[0] is always read
        const uint8_t rc = io_->read_pose(io_->ctx, &ps[i]);
        if (rc != 0u) {
            return callback_error(rc);
        }
        ++info_->n_poses;
        *ok = pose_in_domain(ps[i]) && *ok;
    } while (++i < n);
    if (*ok) {
        const Pose p = pose_median(ps, n);
        store_i32(pose_ + cfg_.sas.x + 4u * row, p.x);
        store_i32(pose_ + cfg_.sas.y + 4u * row, p.y);
        store_i32(pose_ + cfg_.sas.psi + 4u * row, p.psi);
        store_u32a(pose_ + cfg_.sas.seq + 4u * row, p.seq);
    } else {
        store_u32a(field(cfg_.state.bad_poses), sat_inc(load_u32a(field(cfg_.state.bad_poses))));
    }
    store_u8(pose_ + cfg_.sas.valid + row, *ok ? 1u : 0u);
    return StepError::OK;
}

Pose Agent::pose(uint32_t row) const {
    return Pose{load_i32(pose_ + cfg_.sas.x + 4u * row), load_i32(pose_ + cfg_.sas.y + 4u * row),
                load_i32(pose_ + cfg_.sas.psi + 4u * row), load_u32a(pose_ + cfg_.sas.seq + 4u * row)};
}

void Agent::read_pose_copy(uint32_t src, uint32_t dst) {
    const uint32_t fields[4] = {cfg_.sas.x, cfg_.sas.y, cfg_.sas.psi, cfg_.sas.seq};
    for (uint32_t f : fields) {
        store_u32a(pose_ + f + 4u * dst, load_u32a(pose_ + f + 4u * src));
    }
    store_u8(pose_ + cfg_.sas.valid + dst, load_u8(pose_ + cfg_.sas.valid + src));
}

void Agent::buffer_command(const Action& a) {
    uint8_t* value = cmd_ + cfg_.sas.value;
    uint8_t* tau = cmd_ + cfg_.sas.tau_ms;
    for (const Command *c = a.cmd, *end = a.cmd + cfg_.n_actuators; c != end; ++c, value += 4, tau += 4) {
        store_i32(value, c->value);
        store_u32a(tau, c->tau_ms);
    }
}

// One action: into the CommandBuffer, then to every actuator together.
StepError Agent::run(const Action& a) {
    buffer_command(a);
    const uint8_t rc = io_->execute(io_->ctx, a.cmd);
    if (rc != 0u) {
        return callback_error(rc);
    }
    ++info_->n_actions;
    return StepError::OK;
}

// _execute: the learner's candidate or the accepted A, the readings, assessment, learning;
// `s` is left as sel's view for the rest of the step. What runs between the first reading
// and the last follows the skill's shape: A itself (an atomic or move skill: run_segment),
// or each step skill's accepted A (a sequence: run_sequence).
StepError Agent::execute(uint32_t sel, Slot& s) {
    TINYDSM_TRY(view(sel, s));
    const SkillSpec& spec = *s.spec;
    const uint32_t k = s.shape->k < MAX_PARAMS ? s.shape->k : MAX_PARAMS;
    const int32_t f_cur = fitness(s);
    const bool was = mastered(s);
    const bool learning = s.learner != nullptr && f_cur < spec.f_threshold && !was;
    const Learner* learner = learning ? learner_module(spec.learner) : nullptr;
    int32_t cur[MAX_PARAMS] = {0, 0};
    int32_t cand[MAX_PARAMS] = {0, 0};
    for (uint32_t j = 0; j < k; ++j) {
        cur[j] = param(s, j);
    }
    if (learning) {
        Range ranges[MAX_PARAMS];
        if (learner == nullptr || param_ranges(spec, ranges) != k) {
            return StepError::CORRUPT;
        }
        learner->propose(s.learner, k, cur, f_cur, ranges, rng_, cfg_.learner, cand);
    }
    info_->learning = learning ? 1u : 0u;
    bool ok = false;
    TINYDSM_TRY(read(s, POSE_START, &ok));
    read_pose_copy(POSE_START, POSE_LAST);
    if (s.steps == nullptr) {
        TINYDSM_TRY(run_segment(s, learning ? cand : cur));
        TINYDSM_TRY(read(s, POSE_END, &ok));
    } else {
        TINYDSM_TRY(run_sequence(s));
        TINYDSM_TRY(view(sel, s));  // monitoring may have balanced a step skill's records: read again
    }
    const Pose start = pose(POSE_START);
    const Pose end = pose(POSE_END);
    int32_t f_new = f_cur;
    bool accepted = false;
    const bool assessed = pose_valid(POSE_START) && pose_valid(POSE_END);
    if (assessed) {
        TINYDSM_TRY(assess(s, start, end, &f_new));
        accepted = true;
        if (learning && needs_reassessment(f_new, f_cur, cfg_.assessment.candidate_executions)) {
            TINYDSM_TRY(reassess(s, cand, f_new, &f_new));
        }
        if (learning) {
            if (s.learner == nullptr) {
                return StepError::CORRUPT;
            }
            accepted = learner->update(s.learner, k, f_new, f_cur, rng_, cfg_.learner);
            if (accepted) {
                for (uint32_t j = 0; j < k; ++j) {
                    store_i32(s.state + s.shape->st_params + 4u * j, cand[j]);
                }
            }
        }
    } else {  // no decision on a refused reading: A, f and the learner stay as they were
        event(Event::bad_pose, sel);
    }
    if (accepted) {
        set_fitness(s, f_new);
    }
    store_u32a(s.state + s.shape->st_executions, sat_inc(load_u32a(s.state + s.shape->st_executions)));
    threshold_events(sel, was, mastered(s));
    if (learning && assessed && s.shape->st_fails != 0u) {  // only a move skill under recheck_base_after
        TINYDSM_TRY(recheck_base(s, f_new));
    }
    info_->f_new = f_new;
    info_->accepted = accepted ? 1u : 0u;
    return StepError::OK;
}

// One segment: A with the given parameters, its actions to the motors (an atomic or move
// skill's whole execution, _segments' [(None, _actions_for(slot, params))]; a step skill's
// part of a sequence).
StepError Agent::run_segment(const Slot& s, const int32_t* params) {
    Action a;  // written by actions_for, which refuses (CORRUPT) unless it writes both motors
    TINYDSM_TRY(actions_for(s, params, &a));
    return run(a);
}

// _segments of a sequence: each step skill's accepted A, the steps `repeat` times over. With
// monitor_steps the pose is read after each segment and the step skill assessed on it
// (_monitor), and the last of those readings is the end one; else the end is read after.
StepError Agent::run_sequence(const Slot& s) {
    const uint32_t n = s.shape->n_steps;
    const uint32_t repeat = load_u8(s.steps + s.shape->steps_repeat);
    if (n == 0 || repeat == 0) {
        return StepError::CORRUPT;  // no segment: the model's segments[-1] raises
    }
    const bool monitor_steps = s.spec->monitor_steps != 0u;
    bool ok = false;
    for (uint32_t r = 0; r < repeat; ++r) {
        for (uint32_t j = 0; j < n; ++j) {
            const uint32_t kk = load_u16a(s.steps + s.shape->steps_step + 2u * j);
            if (kk >= cfg_.n_skills || !created(kk)) {
                return StepError::CORRUPT;
            }
            Slot ks;  // written by view() before any use
            TINYDSM_TRY(view(kk, ks));
            int32_t kp[MAX_PARAMS] = {0, 0};
            for (uint32_t q = 0; q < ks.shape->k && q < MAX_PARAMS; ++q) {
                kp[q] = param(ks, q);
            }
            TINYDSM_TRY(run_segment(ks, kp));
            if (monitor_steps) {  // the step skill is assessed on the segment's readings
                const Pose before = pose(POSE_LAST);
                const bool was_valid = pose_valid(POSE_LAST);
                TINYDSM_TRY(read(s, POSE_LAST, &ok));
                if (ok && was_valid) {
                    TINYDSM_TRY(monitor(ks, before, pose(POSE_LAST)));  // ks: no record moved since
                }
            }
        }
    }
    if (monitor_steps) {
        read_pose_copy(POSE_LAST, POSE_END);
        return StepError::OK;
    }
    return read(s, POSE_END, &ok);
}

// _assess: reasoner and fitness of one execution; the vectors are kept in the skill's record.
StepError Agent::assess(const Slot& s, const Pose& start, const Pose& end, int32_t* f) {
    int32_t t[MAX_SKILL_OBSERVATIONS];
    int32_t r[MAX_SKILL_OBSERVATIONS];
    int32_t o[MAX_SKILL_OBSERVATIONS];
    // the skill's sensor's reasoner: the motion (dx, dy, dpsi), or a scalar's (b, db) of the rows' x
    int32_t obs[3];
    if (s.spec->scalar != 0u) {
        const Scalar v = observe_scalar(start.x, end.x);
        obs[0] = v.b, obs[1] = v.db, obs[2] = 0;
    } else {
        const Motion m = observe(start, end);
        obs[0] = m.dx, obs[1] = m.dy, obs[2] = m.dpsi;
    }
    const FitnessFn fit = s.spec->fitness_fn;  // the skill's generated (t, r, o) (dsm_skills.cpp)
    const uint32_t n = fit == nullptr || s.shape->n_obs > MAX_SKILL_OBSERVATIONS ? 0u : fit(obs, t, r, o);
    if (n != s.shape->n_obs || n == 0) {
        return StepError::CORRUPT;
    }
    for (uint32_t j = 0; j < n; ++j) {
        store_i32(s.fit + s.shape->fit_t + 4u * j, t[j]);
        store_i32(s.fit + s.shape->fit_r + 4u * j, r[j]);
        store_i32(s.fit + s.shape->fit_o + 4u * j, o[j]);
    }
    *f = tinydsm::fitness(t, r, o, n);
    return StepError::OK;
}

// _reassess: a learning skill's candidate (never a sequence) executed k - 1 more times, each
// from where the last ended; the median of its k fitnesses. A refused reading counts as 0.
StepError Agent::reassess(const Slot& s, const int32_t* cand, int32_t f_first, int32_t* f) {
    int32_t fs[CANDIDATE_EXECUTIONS_MAX];
    const uint32_t k = cfg_.assessment.candidate_executions;  // odd, 3..9 (check_config)
    fs[0] = f_first;
    for (uint32_t j = 1; j < k; ++j) {
        read_pose_copy(POSE_END, POSE_START);
        TINYDSM_TRY(run_segment(s, cand));
        bool ok = false;
        TINYDSM_TRY(read(s, POSE_END, &ok));
        fs[j] = 0;
        if (pose_valid(POSE_START) && pose_valid(POSE_END)) {
            TINYDSM_TRY(assess(s, pose(POSE_START), pose(POSE_END), &fs[j]));
        } else {
            event(Event::bad_pose, s.i);
        }
    }
    *f = median_fitness(fs, k);
    return StepError::OK;
}

// _monitor: a step skill executed inside a sequence is assessed on its accepted A (no learning).
TINYDSM_INLINE StepError Agent::monitor(const Slot& s, const Pose& start, const Pose& end) {
    const bool was = mastered(s);
    int32_t f = 0;
    TINYDSM_TRY(assess(s, start, end, &f));
    set_fitness(s, f);
    store_u32a(s.state + s.shape->st_executions, sat_inc(load_u32a(s.state + s.shape->st_executions)));
    threshold_events(s.i, was, mastered(s));
    return balance(s);
}

// _recheck_base: [assessment] recheck_base_after: after that many f = 0 learning executions in
// a row, a move skill's base skill executes its accepted A once, from where the move ended, and
// is assessed as a monitored step (assessment.hpp), its end read by the move skill's sensor as
// its start was. Called only for a skill that keeps the count (st_fails != 0); `s` is the move
// skill's view, read again after the base's balancing.
StepError Agent::recheck_base(Slot& s, int32_t f_new) {
    uint8_t* count = s.state + s.shape->st_fails;
    const uint32_t fails = fails_next(load_u8(count), f_new);
    const bool recheck = needs_base_recheck(fails, cfg_.assessment.recheck_base_after);
    store_u8(count, static_cast<uint8_t>(recheck ? 0u : fails));
    if (!recheck) {
        return StepError::OK;
    }
    const uint16_t b = s.spec->base;
    if (b >= cfg_.n_skills || !created(b)) {
        return StepError::CORRUPT;  // the model asserts the base is created
    }
    Slot bs;  // written by view() before any use
    TINYDSM_TRY(view(b, bs));
    read_pose_copy(POSE_END, POSE_START);
    int32_t bp[MAX_PARAMS] = {0, 0};
    for (uint32_t q = 0; q < bs.shape->k && q < MAX_PARAMS; ++q) {
        bp[q] = param(bs, q);
    }
    TINYDSM_TRY(run_segment(bs, bp));
    bool ok;  // written by read(); the rows' valid flags decide below
    TINYDSM_TRY(read(s, POSE_END, &ok));
    if (pose_valid(POSE_START) && pose_valid(POSE_END)) {
        TINYDSM_TRY(monitor(bs, pose(POSE_START), pose(POSE_END)));
    } else {
        event(Event::bad_pose, b);
    }
    rechecked_ = b;
    return view(s.i, s);  // the base's balancing may have moved records: read again
}

// Learned or regressed: `was`, the skill learned before its assessment, against `now`.
void Agent::threshold_events(uint32_t i, bool was, bool now) {
    if (now && !was) {
        event(Event::learned, i);
    } else if (was && !now) {
        event(Event::regressed, i);
    }
}

// _balance: resource balancing (Sec. V-D): a learned skill needs no learner memory.
StepError Agent::balance(const Slot& s) {
    const uint32_t i = s.i;
    const SkillShape& sh = *s.shape;
    if (cfg_.regions.resource_balancing == 0u || sh.rec_learner == NO_PLAN) {
        return StepError::OK;
    }
    const bool learned = mastered(s);
    if (learned && s.learner != nullptr) {
        TINYDSM_TRY(mem_.release(sh.rec_learner, load_u32a(s.handle + cfg_.table.learner)));
        if (cfg_.regions.has_buddy != 0u) {  // the block went back to the heap; an arena slot stays
            store_u32a(s.handle + cfg_.table.learner, NO_RECORD);
        }
        store_u8(s.state + sh.st_flags, static_cast<uint8_t>(flags(s) & ~FLAG_LEARNER_LIVE));
        event(Event::released, i);
    } else if (!learned && s.learner == nullptr) {
        TINYDSM_TRY(acquire_learner(s, true));
        event(Event::reacquired, i);
    }
    return StepError::OK;
}

}  // namespace

StepError agent_init(const AgentConfig& cfg, Image image, uint64_t seed) {
    Agent a(cfg, image);
    const StepError e = a.bind();
    return e != StepError::OK ? e : a.init(seed);
}

uint8_t agent_check(const AgentConfig& cfg, Image image) {
    Agent a(cfg, image);
    const StepError e = a.bind();
    return e != StepError::OK ? static_cast<uint8_t>(e) : a.check();
}

StepError agent_step(const AgentConfig& cfg, Image image, const WorldIO& io, StepInfo& info) {
    Agent a(cfg, image);
    // The step's counters and results start afresh; events past n_events are not part of
    // the result (tinydsm.h), so the 256-byte array is not cleared on every step.
    info.step = 0;
    info.selected = -1;
    info.f_new = 0;
    info.learning = 0;
    info.accepted = 0;
    info.n_events = 0;
    info.n_poses = 0;
    info.n_scalars = 0;
    info.n_actions = 0;
    info.pool_count = 0;
    if (io.read_pose == nullptr || io.execute == nullptr) {
        return StepError::ARGUMENT;
    }
    const StepError e = a.bind();
    return e != StepError::OK ? e : a.step(io, info);
}

}  // namespace tinydsm
