// uart_frame.cpp: the pose link's frame parser (uart_frame.hpp says what a frame is).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "uart_frame.hpp"

namespace {

// CRC-16/CCITT-FALSE of data[0, n), bit by bit: no table, so no flash for one.
uint16_t crc16(const uint8_t* data, uint32_t n) {
    uint16_t crc = 0xFFFFu;
    for (uint32_t i = 0; i < n; ++i) {
        crc = static_cast<uint16_t>(crc ^ (static_cast<uint16_t>(data[i]) << 8));
        for (int bit = 0; bit < 8; ++bit) {
            crc = (crc & 0x8000u) != 0u ? static_cast<uint16_t>((crc << 1) ^ 0x1021u) : static_cast<uint16_t>(crc << 1);
        }
    }
    return crc;
}

uint32_t le32(const uint8_t* p) {
    return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
           static_cast<uint32_t>(p[3]) << 24;
}

int32_t le32_signed(const uint8_t* p) {
    const uint32_t u = le32(p);  // two's complement, without an implementation-defined cast
    return u <= 0x7FFFFFFFu ? static_cast<int32_t>(u) : -static_cast<int32_t>(~u) - 1;
}

// The byte while hunting: a sync starts a frame, anything else is skipped.
void hunt(dsm_frame_state* state, uint8_t byte) {
    if (byte == DSM_FRAME_SYNC) {
        state->count = 1u;
    } else {
        ++state->bytes_skipped;
    }
}

// One byte of an unfinished frame, or of the hunt. Never completes a frame (the caller does
// that at the last byte), so a rescan through it cannot recurse.
uint8_t take(dsm_frame_state* state, uint8_t byte) {
    if (state->count == 0u || state->count >= DSM_FRAME_BYTES) {  // hunting, or a count no feed leaves
        state->count = 0u;
        hunt(state, byte);
        return DSM_FRAME_MORE;
    }
    if (state->count == 1u && byte != DSM_FRAME_PAYLOAD) {
        ++state->frames_bad_length;
        state->count = 0u;
        hunt(state, byte);  // the rejected byte may be the next frame's sync
        return DSM_FRAME_BAD_LENGTH;
    }
    state->taken[state->count - 1u] = byte;
    ++state->count;
    return DSM_FRAME_MORE;
}

}  // namespace

extern "C" {

void dsm_frame_init(dsm_frame_state* state) {
    if (state != nullptr) {
        *state = dsm_frame_state{};
    }
}

void dsm_frame_resync(dsm_frame_state* state) {
    if (state != nullptr) {
        state->count = 0u;
    }
}

uint8_t dsm_frame_feed(dsm_frame_state* state, uint8_t byte, dsm_pose* out) {
    if (state == nullptr || out == nullptr) {
        return DSM_FRAME_ARGUMENT;
    }
    if (state->count != DSM_FRAME_BYTES - 1u) {
        return take(state, byte);
    }
    // the frame's last byte: check the CRC of the length and the payload
    uint8_t* taken = state->taken;
    taken[DSM_FRAME_BYTES - 2u] = byte;
    state->count = 0u;
    const uint32_t body = 1u + DSM_FRAME_PAYLOAD;
    const uint16_t crc_rx = static_cast<uint16_t>(taken[body] | static_cast<uint16_t>(taken[body + 1u]) << 8);
    if (crc16(taken, body) == crc_rx) {
        ++state->frames_ok;
        out->x = le32_signed(&taken[1]);
        out->y = le32_signed(&taken[5]);
        out->psi = le32_signed(&taken[9]);
        out->seq = le32(&taken[13]);
        return DSM_FRAME_POSE;
    }
    ++state->frames_bad_crc;
    // The sync was noise, or the frame was hit: a real frame may start inside the bytes it
    // took. Scan them again after the length byte (never a sync); 18 bytes cannot complete
    // a frame, so the rescan only hunts and takes, and the next bytes go on from there. The
    // bytes it hunts over were this bad frame's, so they are not counted as skipped again.
    uint8_t again[sizeof state->taken - 1u];
    for (uint32_t i = 0; i < sizeof again; ++i) {
        again[i] = taken[i + 1u];
    }
    const uint32_t skipped = state->bytes_skipped;
    for (uint8_t b : again) {
        (void)take(state, b);
    }
    state->bytes_skipped = skipped;
    return DSM_FRAME_BAD_CRC;
}

}  // extern "C"
