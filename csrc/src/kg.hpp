// Knowledge graph queries on the KgTable / KgWork records (Sec. III-B; tinydsm/model/kg.py).
//
// The KG in the image holds only the direct skill edges as compressed rows
// (edge_start[i] .. edge_start[i + 1] index edges), a topological order and the available set;
// the pool and pred(o) are computed from it on every query, as the model does. The record
// views take their field addresses from the generated layouts (dsm_config.hpp), so no layout
// rule is repeated here. Every index read from the image is checked against the skill and edge
// counts: a corrupt record gives StepError::CORRUPT, never an access outside it.
#ifndef TINYDSM_KG_HPP
#define TINYDSM_KG_HPP

#include <stdint.h>

#include "result.hpp"

namespace tinydsm::kg {

/// A KgTable{n}x{E} record: the addresses of its fields in the image.
struct KgTable {
    uint8_t* available;   ///< uint32[words(n)]
    uint8_t* edge_start;  ///< uint32[n + 1]
    uint8_t* order;       ///< uint16[max(n, 1)]
    uint8_t* edges;       ///< uint16[max(E, 1)]
    uint32_t n;           ///< skills
    uint32_t n_edges;     ///< E
};

/// A KgWork{n} record: the visited set and the stack of a pred(o) walk.
struct KgWork {
    uint8_t* visited;  ///< uint32[words(n)], empty between queries
    uint8_t* stack;    ///< uint16[max(n, 1)]
    uint32_t n;
};

/// The config-time graph (KnowledgeGraph) as the generated tables give it.
struct Graph {
    const uint32_t* available;   ///< words(n) words
    const uint32_t* edge_start;  ///< n + 1 rows
    const uint16_t* edges;       ///< E skill indices
    const uint16_t* order;       ///< n skill indices, prerequisites first
};

/// Fill the record from the config's graph (KnowledgeGraph.write). O(n + E). Never fails.
void write(const KgTable& rec, const Graph& g);

/// M_O for the learned set, into `pool` (words(n) words; query_pool). One pass in topological
/// order: a skill is in the pool when the body has it and each direct prerequisite is learned
/// and itself in the pool. O(n + E). `pool` may be any words but `learned`'s. Returns CORRUPT
/// (pool then partial) when an order entry, an edge row or an edge is out of range.
StepError query_pool(const KgTable& kg, const uint8_t* learned, uint8_t* pool);

/// pred(o_i), the transitive prerequisites, by the model's depth-first walk over the direct
/// edges with the work buffer (query_pred). The model returns the skills in the order the
/// walk finds them and the agent sorts them; here the walk leaves them marked in
/// `work.visited`, whose members read in ascending order are that sorted list, and `*found`
/// their number. A skill is marked when it is pushed, so it enters the stack once and the n
/// entries hold any walk. The caller reads the set, then calls `release_pred`. O(|pred| + its
/// edges). Returns CORRUPT for an index out of range (the model's IndexError); `work.visited`
/// is then still to be released.
StepError query_pred(const KgTable& kg, const KgWork& work, uint32_t i, uint32_t* found);

/// Empty `work.visited` again after a query_pred (the model clears what the walk marked, the
/// set was empty before it). O(words(n)).
void release_pred(const KgWork& work);

}  // namespace tinydsm::kg

#endif
