#include "learners/qlearning.hpp"

#include <stddef.h>

#include "dsm_layouts.hpp"
#include "fixed.hpp"
#include "image.hpp"
#include "learners/proposal.hpp"

namespace tinydsm::qlearning {

uint32_t n_actions(uint32_t k) {
    uint32_t p = 1;
    for (uint32_t i = 0; i < k; ++i) {
        p *= 3u;
    }
    return p - 1u;
}

namespace {

struct Fields {
    uint32_t q;
    uint32_t cand;
    uint32_t epsilon;
    uint32_t action;
    uint32_t rejections;
    uint32_t bytes;
};

template <typename L>
constexpr Fields fields_of() {
    return Fields{static_cast<uint32_t>(offsetof(L, q)),          static_cast<uint32_t>(offsetof(L, cand)),
                  static_cast<uint32_t>(offsetof(L, epsilon)),    static_cast<uint32_t>(offsetof(L, action)),
                  static_cast<uint32_t>(offsetof(L, rejections)), static_cast<uint32_t>(sizeof(L))};
}

// The generated layout of QState{k}; bytes = 0 for any other k.
Fields fields(uint32_t k) {
    switch (k) {
        case 1:
            return fields_of<layout::QState1>();
        case 2:
            return fields_of<layout::QState2>();
        default:
            return Fields{0, 0, 0, 0, 0, 0};
    }
}

// The first best Q of the n moves; on a tie of t, the below(t)-th best in move order.
uint32_t greedy(const uint8_t* rec, const Fields& f, uint32_t n, Rng& rng) {
    Argmax<int32_t> best;
    for (uint32_t a = 0; a < n; ++a) {
        best.offer(load_i32(rec + f.q + 4u * a));
    }
    best.draw(rng);
    for (uint32_t a = 0; a < n; ++a) {
        if (best.is_pick(load_i32(rec + f.q + 4u * a))) {
            return a;
        }
    }
    return 0;  // unreachable: the tie count is exact
}

}  // namespace

uint32_t record_bytes(uint32_t k) { return fields(k).bytes; }

bool action_valid(const uint8_t* rec, uint32_t k) {
    const uint8_t a = load_u8(rec + fields(k).action);
    return a == REEVALUATE || a < n_actions(k);
}

void init(uint8_t* rec, uint32_t k, const QParams& params) {
    const Fields f = fields(k);
    for (uint32_t i = 0; i < f.bytes; ++i) {
        rec[i] = 0;
    }
    if (f.bytes != 0) {
        store_i32(rec + f.epsilon, params.eps_start);
    }
}

void propose(uint8_t* rec, uint32_t k, const int32_t* cur, int32_t f_cur, const Range* ranges, Rng& rng,
             const QParams& params, int32_t* cand) {
    const Fields f = fields(k);
    if (f.bytes == 0) {
        return;
    }
    const uint32_t n = n_actions(k);
    if (load_u8(rec + f.rejections) >= n) {
        store_u8(rec + f.action, REEVALUATE);
        for (uint32_t j = 0; j < k; ++j) {
            store_i32(rec + f.cand + 4u * j, cur[j]);
            cand[j] = cur[j];
        }
        return;
    }
    const bool explore = rng.q16_unit() < load_i32(rec + f.epsilon);
    const uint32_t a = explore ? rng.below(n) : greedy(rec, f, n, rng);
    store_u8(rec + f.action, static_cast<uint8_t>(a));  // a < 3^2 - 1
    int32_t w[MAX_PARAMS];
    proposal::widths(ranges, k, f_cur, params.step_gain, params.step_min, w);
    // the move's digits in {-1, 0, +1}, skipping the all-zero move in the middle
    uint32_t code = a < n / 2u ? a : a + 1u;
    for (uint32_t j = 0; j < k; ++j) {
        const int32_t d = static_cast<int32_t>(code % 3u) - 1;
        code /= 3u;
        int64_t v = cur[j];
        if (d != 0) {
            v += static_cast<int64_t>(d) * (1 + static_cast<int64_t>(rng.below(static_cast<uint32_t>(w[j]))));
        }
        const int32_t c = proposal::clamp(v, ranges[j].lo, ranges[j].hi);
        store_i32(rec + f.cand + 4u * j, c);
        cand[j] = c;
    }
}

bool update(uint8_t* rec, uint32_t k, int32_t f_new, int32_t f_cur, Rng& rng, const QParams& params) {
    (void)rng;  // the Q-table's update draws nothing (the four calls share one signature)
    const Fields f = fields(k);
    if (f.bytes == 0 || !action_valid(rec, k)) {
        return false;
    }
    const uint8_t a = load_u8(rec + f.action);
    if (a == REEVALUATE) {
        store_u8(rec + f.rejections, 0);
        return true;
    }
    uint8_t* qa = rec + f.q + 4u * a;
    const int32_t q = load_i32(qa);
    // |Q| <= 1 and alpha <= 1: every term is exact in int32 (docs/fixed-point.md)
    store_i32(qa, q16_add(q, q16_mul(params.alpha, q16_sub(q16_sub(f_new, f_cur), q))));
    const int32_t eps = q16_mul(load_i32(rec + f.epsilon), params.eps_decay);
    store_i32(rec + f.epsilon, eps > params.eps_end ? eps : params.eps_end);
    const bool accepted = f_new >= f_cur;
    const uint8_t rej = load_u8(rec + f.rejections);
    store_u8(rec + f.rejections, accepted ? uint8_t{0} : rej == 255 ? uint8_t{255} : static_cast<uint8_t>(rej + 1));
    return accepted;
}

}  // namespace tinydsm::qlearning
