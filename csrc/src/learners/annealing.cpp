#include "learners/annealing.hpp"

#include <stddef.h>

#include "dsm_layouts.hpp"
#include "fixed.hpp"
#include "image.hpp"
#include "learners/proposal.hpp"

namespace tinydsm::annealing {

namespace {

struct Fields {
    uint32_t cand;
    uint32_t temperature;
    uint32_t bytes;
};

template <typename L>
constexpr Fields fields_of() {
    return Fields{static_cast<uint32_t>(offsetof(L, cand)), static_cast<uint32_t>(offsetof(L, temperature)),
                  static_cast<uint32_t>(sizeof(L))};
}

// The generated layout of SaState{k}; bytes = 0 for any other k.
Fields fields(uint32_t k) {
    switch (k) {
        case 1:
            return fields_of<layout::SaState1>();
        case 2:
            return fields_of<layout::SaState2>();
        default:
            return Fields{0, 0, 0};
    }
}

}  // namespace

uint32_t record_bytes(uint32_t k) { return fields(k).bytes; }

void init(uint8_t* rec, uint32_t k, const SaParams& params) {
    const Fields f = fields(k);
    for (uint32_t i = 0; i < f.bytes; ++i) {
        rec[i] = 0;
    }
    if (f.bytes != 0) {
        store_i32(rec + f.temperature, params.T_start);
    }
}

void propose(uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
             const SaParams& params, int32_t* cand) {
    const Fields f = fields(k);
    if (f.bytes == 0) {
        return;
    }
    int32_t w[MAX_PARAMS];
    proposal::widths(ranges, k, f_cur, params.step_gain, params.step_min, w);
    for (uint32_t j = 0; j < k; ++j) {
        // 2w + 1 <= 2^32 - 1: w is an int32
        const uint32_t draw = rng.below(2u * static_cast<uint32_t>(w[j]) + 1u);
        const int32_t v = proposal::clamp(static_cast<int64_t>(cur[j]) + draw - w[j], ranges[j].lo, ranges[j].hi);
        store_i32(rec + f.cand + 4u * j, v);
        cand[j] = v;
    }
}

bool update(uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const SaParams& params) {
    const Fields f = fields(k);
    if (f.bytes == 0) {
        return false;
    }
    const int32_t t = load_i32(rec + f.temperature);
    bool accepted = true;
    if (f_new < f_cur) {  // Metropolis: the rng is drawn only for a worse candidate
        const int32_t x = q16_muldiv(q16_sub(f_new, f_cur), params.energy_scale, t);
        accepted = rng.q16_unit() < q16_exp(x);
    }
    const int32_t next = q16_sub(t, params.T_step);
    store_i32(rec + f.temperature, next > params.T_end ? next : params.T_end);
    return accepted;
}

}  // namespace tinydsm::annealing
