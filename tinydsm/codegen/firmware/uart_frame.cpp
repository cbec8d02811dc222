// uart_frame.cpp: the pose link's frame parser (uart_frame.hpp says what a frame is).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "uart_frame.hpp"

namespace {

constexpr uint32_t DECODED = DSM_FRAME_PAYLOAD + 2u;  // the payload and its CRC
constexpr uint8_t TOO_LONG = DSM_FRAME_CODED + 1u;     // count: more bytes than a frame's
constexpr uint8_t HUNTING = 0xFFu;                     // count: skip to the next delimiter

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

// COBS-decode a frame's DSM_FRAME_CODED bytes into out[DECODED]: each code byte k is
// followed by k - 1 data bytes and, unless it is 0xFF or the last, a zero. False when they
// are no COBS of DECODED bytes (tinydsm.link.frame.cobs_decode).
bool cobs_decode(const uint8_t* coded, uint8_t* out) {
    uint32_t i = 0;
    uint32_t o = 0;
    while (i < DSM_FRAME_CODED) {
        const uint32_t code = coded[i];
        if (code == 0u || i + code > DSM_FRAME_CODED) {
            return false;
        }
        for (uint32_t k = 1; k < code; ++k) {
            if (o == DECODED) {
                return false;
            }
            out[o++] = coded[i + k];
        }
        i += code;
        if (code < 0xFFu && i < DSM_FRAME_CODED) {
            if (o == DECODED) {
                return false;
            }
            out[o++] = 0u;
        }
    }
    return o == DECODED;
}

uint32_t le32(const uint8_t* p) {
    return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
           static_cast<uint32_t>(p[3]) << 24;
}

int32_t le32_signed(const uint8_t* p) {
    const uint32_t u = le32(p);  // two's complement, without an implementation-defined cast
    return u <= 0x7FFFFFFFu ? static_cast<int32_t>(u) : -static_cast<int32_t>(~u) - 1;
}

}  // namespace

extern "C" {

void dsm_frame_init(dsm_frame_state* state) {
    if (state != nullptr) {
        *state = dsm_frame_state{};
        state->count = HUNTING;  // the link may start mid-frame
    }
}

void dsm_frame_resync(dsm_frame_state* state) {
    if (state != nullptr) {
        state->count = HUNTING;  // the rest of a frame begun before this call is no frame
    }
}

uint8_t dsm_frame_feed(dsm_frame_state* state, uint8_t byte, dsm_pose* out) {
    if (state == nullptr || out == nullptr) {
        return DSM_FRAME_ARGUMENT;
    }
    if (byte != DSM_FRAME_DELIMITER) {
        if (state->count < DSM_FRAME_CODED) {
            state->coded[state->count++] = byte;
        } else {
            if (state->count == DSM_FRAME_CODED) {  // too long for a frame: noise to the next delimiter
                state->count = TOO_LONG;
            }
            ++state->bytes_skipped;
        }
        return DSM_FRAME_MORE;
    }
    const uint32_t count = state->count;
    state->count = 0u;
    if (count == 0u || count == HUNTING) {
        return DSM_FRAME_MORE;  // a delimiter after a delimiter (between frames), or the hunt's end
    }
    uint8_t decoded[DECODED];
    if (count != DSM_FRAME_CODED || !cobs_decode(state->coded, decoded)) {
        ++state->frames_bad_length;
        state->bytes_skipped += count == TOO_LONG ? DSM_FRAME_CODED : count;
        return DSM_FRAME_BAD_LENGTH;
    }
    const uint16_t crc_rx = static_cast<uint16_t>(decoded[16] | static_cast<uint16_t>(decoded[17]) << 8);
    if (crc16(decoded, DSM_FRAME_PAYLOAD) != crc_rx) {
        ++state->frames_bad_crc;
        return DSM_FRAME_BAD_CRC;
    }
    ++state->frames_ok;
    out->x = le32_signed(&decoded[0]);
    out->y = le32_signed(&decoded[4]);
    out->psi = le32_signed(&decoded[8]);
    out->seq = le32(&decoded[12]);
    return DSM_FRAME_POSE;
}

}  // extern "C"
