#include "kg.hpp"

#include "bitset.hpp"
#include "image.hpp"

namespace tinydsm::kg {

namespace {

/// The row [*lo, *hi) of skill i's direct edges, checked against E.
TINYDSM_INLINE bool row(const KgTable& kg, uint32_t i, uint32_t* lo, uint32_t* hi) {
    *lo = load_u32a(kg.edge_start + 4u * i);
    *hi = load_u32a(kg.edge_start + 4u * (i + 1u));
    return *lo <= *hi && *hi <= kg.n_edges;
}

TINYDSM_INLINE uint16_t edge(const KgTable& kg, uint32_t e) { return load_u16a(kg.edges + 2u * e); }

}  // namespace

void write(const KgTable& rec, const Graph& g) {
    for (uint32_t j = 0; j < bitset::words(rec.n); ++j) {
        bitset::store(rec.available, j, g.available[j]);
    }
    for (uint32_t i = 0; i <= rec.n; ++i) {
        store_u32a(rec.edge_start + 4u * i, g.edge_start[i]);
    }
    for (uint32_t e = 0; e < rec.n_edges; ++e) {
        store_u16a(rec.edges + 2u * e, g.edges[e]);
    }
    for (uint32_t k = 0; k < rec.n; ++k) {
        store_u16a(rec.order + 2u * k, g.order[k]);
    }
}

StepError query_pool(const KgTable& kg, const uint8_t* learned, uint8_t* pool) {
    bitset::zero(pool, bitset::words(kg.n));
    for (uint32_t k = 0; k < kg.n; ++k) {
        const uint32_t i = load_u16a(kg.order + 2u * k);
        uint32_t lo = 0;
        uint32_t hi = 0;
        if (i >= kg.n || !row(kg, i, &lo, &hi)) {
            return StepError::CORRUPT;
        }
        if (!bitset::test(kg.available, i)) {
            continue;
        }
        bool ok = true;  // all(): every direct prerequisite learned and in the pool
        for (uint32_t e = lo; e < hi && ok; ++e) {
            const uint32_t j = edge(kg, e);
            if (j >= kg.n) {
                return StepError::CORRUPT;
            }
            ok = bitset::test(learned, j) && bitset::test(pool, j);
        }
        if (ok) {
            bitset::set(pool, i);
        }
    }
    return StepError::OK;
}

StepError query_pred(const KgTable& kg, const KgWork& work, uint32_t i, uint32_t* found) {
    const uint32_t cap = work.n == 0 ? 1u : work.n;  // the stack's entries
    uint32_t lo = 0;
    uint32_t hi = 0;
    *found = 0;
    if (i >= kg.n || !row(kg, i, &lo, &hi)) {
        return StepError::CORRUPT;
    }
    uint32_t top = 0;
    for (;;) {
        for (uint32_t e = lo; e < hi; ++e) {  // the row's skills not yet marked: marked and pushed
            const uint32_t k = edge(kg, e);
            if (k >= kg.n) {
                return StepError::CORRUPT;
            }
            if (!bitset::test(work.visited, k)) {
                if (top >= cap) {  // a defence: each skill enters the stack once, so n entries hold the walk
                    return StepError::CORRUPT;
                }
                bitset::set(work.visited, k);
                store_u16a(work.stack + 2u * top, static_cast<uint16_t>(k));
                ++top;
            }
        }
        if (top == 0) {
            return StepError::OK;
        }
        --top;
        const uint32_t j = load_u16a(work.stack + 2u * top);
        ++*found;
        if (!row(kg, j, &lo, &hi)) {
            return StepError::CORRUPT;
        }
    }
}

void release_pred(const KgWork& work) { bitset::zero(work.visited, bitset::words(work.n)); }

}  // namespace tinydsm::kg
