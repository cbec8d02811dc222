// uart_frame.hpp: the pose link's frame parser.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// The frame is tinydsm/link/frame.py's, which defines it once (the tests compare these
// constants and the state's layout with it). The camera and radio link delivers one pose
// packet per frame, byte by byte:
//
//   0xA5  sync
//   16    length of the payload
//   x, y, psi (int32, Q16.16 mm, mm, degrees), seq (uint32): little-endian dsm_pose
//   CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) of length and payload, little-endian
//
// A frame whose length or CRC is wrong is counted and dropped, never handed on. No byte that
// could start a frame is lost to a bad one: a rejected length byte is looked at again as a
// sync, and after a CRC failure the bytes the frame took are scanned again for the next
// sync, so noise before a frame never hides it. It needs no HAL and no runtime source
// (dsm_api.hpp only for dsm_pose), so it also builds for the host and the bare test image.
#ifndef DSM_UART_FRAME_HPP
#define DSM_UART_FRAME_HPP

#include <stddef.h>
#include <stdint.h>

#include "dsm_api.hpp"

extern "C" {

// The parser's state (tinydsm.link.frame.FRAME_STATE); the counters are never reset by it.
typedef struct dsm_frame_state {
    uint32_t frames_ok;          // good frames handed on
    uint32_t frames_bad_crc;     // complete frames whose CRC disagreed
    uint32_t frames_bad_length;  // a sync followed by a byte that is not the length
    uint32_t bytes_skipped;      // bytes outside any frame: hunted over, no sync
    uint8_t count;               // the frame's bytes so far, the sync included; 0: hunting
    uint8_t taken[19];           // the bytes after the sync: length, payload, CRC
} dsm_frame_state;

// dsm_frame_feed's results.
static const uint8_t DSM_FRAME_MORE = 0u;
static const uint8_t DSM_FRAME_POSE = 1u;
static const uint8_t DSM_FRAME_BAD_CRC = 2u;
static const uint8_t DSM_FRAME_BAD_LENGTH = 3u;
static const uint8_t DSM_FRAME_ARGUMENT = 4u;
static const uint8_t DSM_FRAME_SYNC = 0xA5u;
static const uint8_t DSM_FRAME_PAYLOAD = 16u;
static const uint32_t DSM_FRAME_BYTES = 20u;

// A fresh parser: counters zero, hunting for a sync byte. O(1). A null state does nothing.
void dsm_frame_init(dsm_frame_state* state);

// Drop any partial frame and hunt for the next sync byte, keeping the counters (so the next
// pose is one sent after this call). O(1). A null state does nothing.
void dsm_frame_resync(dsm_frame_state* state);

// Feed one received byte. Returns DSM_FRAME_POSE with the frame's packet in *out when the
// byte completes a good frame; DSM_FRAME_BAD_CRC or DSM_FRAME_BAD_LENGTH when it ends a bad
// one (counted, dropped, *out untouched); DSM_FRAME_MORE otherwise; DSM_FRAME_ARGUMENT for a
// null pointer, changing nothing. The counters count every event, also those of a rescan
// after a bad CRC. O(frame): at most one CRC of 17 bytes and one rescan of 19.
uint8_t dsm_frame_feed(dsm_frame_state* state, uint8_t byte, dsm_pose* out);

}  // extern "C"

static_assert(DSM_FRAME_BYTES == 2u + DSM_FRAME_PAYLOAD + 2u, "sync, length, payload, CRC");
static_assert(sizeof(((dsm_frame_state*)nullptr)->taken) == DSM_FRAME_BYTES - 1u, "the bytes after the sync");
static_assert(DSM_FRAME_PAYLOAD != DSM_FRAME_SYNC, "a good length byte is never a sync: a rescan starts after it");
// The layout harnesses read the counters by (tinydsm.link.frame.FRAME_STATE; a test compares).
static_assert(sizeof(dsm_frame_state) == 36, "dsm_frame_state size");
static_assert(offsetof(dsm_frame_state, frames_ok) == 0 && offsetof(dsm_frame_state, frames_bad_crc) == 4 &&
                  offsetof(dsm_frame_state, frames_bad_length) == 8 && offsetof(dsm_frame_state, bytes_skipped) == 12 &&
                  offsetof(dsm_frame_state, count) == 16 && offsetof(dsm_frame_state, taken) == 17,
              "dsm_frame_state offsets");

#endif
