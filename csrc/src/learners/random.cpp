#include "learners/random.hpp"

#include <stddef.h>

#include "dsm_layouts.hpp"
#include "image.hpp"

namespace tinydsm::random {

namespace {

struct Fields {
    uint32_t cand;
    uint32_t bytes;
};

template <typename L>
constexpr Fields fields_of() {
    return Fields{static_cast<uint32_t>(offsetof(L, cand)), static_cast<uint32_t>(sizeof(L))};
}

// The generated layout of RandomState{k}; bytes = 0 for any other k.
Fields fields(uint32_t k) {
    switch (k) {
        case 1:
            return fields_of<layout::RandomState1>();
        case 2:
            return fields_of<layout::RandomState2>();
        default:
            return Fields{0, 0};
    }
}

}  // namespace

uint32_t record_bytes(uint32_t k) { return fields(k).bytes; }

void init(uint8_t* rec, uint32_t k, const RandomParams& params) {
    (void)params;
    const Fields f = fields(k);
    for (uint32_t i = 0; i < f.bytes; ++i) {
        rec[i] = 0;
    }
}

void propose(uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
             const RandomParams& params, int32_t* cand) {
    (void)cur, (void)f_cur, (void)params;
    const Fields f = fields(k);
    if (f.bytes == 0) {
        return;
    }
    for (uint32_t j = 0; j < k; ++j) {
        const int32_t v = rng.q16_range(ranges[j].lo, ranges[j].hi);  // lo + below(hi - lo + 1)
        store_i32(rec + f.cand + 4u * j, v);
        cand[j] = v;
    }
}

bool update(uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const RandomParams& params) {
    (void)rec, (void)k, (void)f_new, (void)f_cur, (void)rng, (void)params;
    return true;
}

}  // namespace tinydsm::random
