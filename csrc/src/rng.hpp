// The one PRNG of tinydsm: xoshiro128** seeded through SplitMix64 (tinydsm/model/rng.py).
//
// Bit for bit the Python stream: the same seeding, the same outputs, the same rejection in
// `below`. Only 32-bit shifts, xors and small multiplies in the hot path; the 64-bit
// multiplies of SplitMix64 run once, at seeding.
#ifndef TINYDSM_RNG_HPP
#define TINYDSM_RNG_HPP

#include <stdint.h>

#include <limits>

namespace tinydsm {

/// Stream ids: the agent's decisions and the world's noise never share draws.
constexpr uint32_t STREAM_AGENT = 1;
constexpr uint32_t STREAM_WORLD = 2;

/// One SplitMix64 step: advances `state` and returns the output.
/// O(1). Never fails. Two 64-bit multiplies (__aeabi_lmul on ARMv6-M).
uint64_t splitmix64(uint64_t& state);

/// xoshiro128** state: four uint32 words (16 bytes, as AgentState.rng holds them).
class Rng {
public:
    uint32_t s[4];

    /// The generator for `seed` on `stream`: SplitMix64 from seed ^ (stream * 0xD1B54A32D192ED03)
    /// gives two outputs a, b; the state is (lo a, hi a, lo b, hi b), see `from_splitmix`.
    /// O(1). Never fails: every uint64 seed and uint32 stream is valid.
    static Rng seeded(uint64_t seed, uint32_t stream);

    /// The state made of two SplitMix64 outputs; the all-zero state (a fixed point of
    /// xoshiro: it would output 0 forever) becomes (1, 0, 0, 0). O(1). Never fails.
    static Rng from_splitmix(uint64_t a, uint64_t b);

    /// The next 32-bit output. O(1). Never fails.
    uint32_t next_u32();

    /// A uniform integer in [0, n) for n in [1, 2^32 - 1], unbiased by rejection: draws
    /// until an output is >= (2^32 - n) mod n, then returns it mod n (expected draws < 2).
    /// n = 0 is outside the domain: returns 0 and draws nothing.
    uint32_t below(uint32_t n);

    /// A uniform Q16.16 value in [0, 1): the top 16 bits of one draw. O(1).
    int32_t q16_unit();

    /// A uniform Q16.16 value in [lo, hi], inclusive: lo + below(hi - lo + 1).
    /// Domain: lo <= hi and hi - lo <= 2^32 - 2 (so that the width fits below's domain).
    /// Outside it returns lo and draws nothing. O(1) expected.
    int32_t q16_range(int32_t lo, int32_t hi);
};

/// The argmax of a sequence of values with the model's tie-break (tinydsm.model.rng.argmax), its one
/// form here (motivation's select, the Q-table's greedy move, the agent's selection): the
/// largest value, the first when alone; on a tie of t > 1, one draw below(t) picks among them
/// in sequence order. Streamed in two passes over the same sequence,
/// so it needs no list: offer() every value in order, draw() once, then is_pick() each value
/// in the same order until it is true. O(1) per call, no memory.
template <typename T>
class Argmax {
public:
    /// The next value of the first pass. O(1).
    void offer(T v) {
        if (v > best_) {
            best_ = v;
            ties_ = 1;
        } else if (v == best_) {  // the lowest T, offered first, is the first best too
            ++ties_;
        }
    }
    /// Which of the tied values is the argmax: the rng is drawn only on a tie, so both
    /// languages draw alike. Precondition: a value was offered. O(1) expected.
    void draw(Rng& rng) { pick_ = ties_ == 1 ? 0u : rng.below(ties_); }
    /// The next value of the second pass: true when it is the argmax. O(1).
    bool is_pick(T v) {
        if (v != best_) {
            return false;
        }
        if (pick_ == 0) {
            return true;
        }
        --pick_;
        return false;
    }

private:
    T best_ = std::numeric_limits<T>::min();
    uint32_t ties_ = 0;
    uint32_t pick_ = 0;
};

}  // namespace tinydsm

#endif
