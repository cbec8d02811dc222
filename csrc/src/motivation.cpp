#include "motivation.hpp"

#include "fixed.hpp"

namespace tinydsm {

int32_t novelty_next(int32_t n, bool executed, const ImParams& im) {
    if (executed) {
        return q16_mul(n, q16_sub(Q16_ONE, im.beta));  // beta in [0, 1]: the difference is exact
    }
    return q16_add(n, q16_mul(im.gamma, q16_sub(im.N_limit, n)));
}

int32_t progress(int32_t f, int32_t f_threshold, const ImParams& im) {
    if (f < f_threshold) {
        return q16_add(q16_muldiv(f, im.p_scale, f_threshold), im.p_offset);
    }
    int32_t p;
    switch (static_cast<ProgressPost>(im.progress_post)) {
        case ProgressPost::literal:
            p = q16_sub(Q16_ONE, q16_mul(f, im.p_post));
            break;
        case ProgressPost::slope:
            p = q16_sub(Q16_ONE, q16_mul(q16_sub(f, f_threshold), im.p_post));  // exact for f, f_thr in [0, 1]
            break;
        case ProgressPost::complement:
        default:
            p = q16_mul(q16_sub(Q16_ONE, f), im.p_post);
            break;
    }
    return p > im.progress_min ? p : im.progress_min;
}

int32_t difficulty(const int32_t* pred_fitness, uint32_t n) {
    Difficulty d;
    for (uint32_t i = 0; i < n; ++i) {
        d.add(pred_fitness[i]);
    }
    return d.value();
}

int64_t motivation(int32_t n, int32_t p, int32_t d) { return q48_mul(q48_mul(n, p), d); }

uint32_t select(const uint16_t* candidates, const int64_t* m, uint32_t count, Rng& rng) {
    if (count == 0) {
        return 0xFFFFu;
    }
    Argmax<int64_t> best;
    for (uint32_t i = 0; i < count; ++i) {
        best.offer(m[i]);
    }
    best.draw(rng);
    for (uint32_t i = 0; i < count; ++i) {
        if (best.is_pick(m[i])) {
            return candidates[i];
        }
    }
    return candidates[0];  // unreachable: the tie count is exact
}

}  // namespace tinydsm
