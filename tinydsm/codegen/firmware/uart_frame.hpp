// uart_frame.hpp: the pose link's frame parser.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// The frame is tinydsm/protocol/frame.py's, which defines it once (the tests compare these
// constants and the state's layout with it). The camera and radio link delivers one pose
// packet per frame, byte by byte:
//
//   0x00  delimiter
//   19 bytes, none zero: the COBS encoding of
//         x, y, psi (int32, Q16.16 mm, mm, degrees), seq (uint32): little-endian dsm_pose
//         CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) of those 16 bytes, little-endian
//   0x00  delimiter
//
// A zero byte ends whatever came before it, so noise between frames ends at the next
// frame's first byte and never hides the frame. What lies between two delimiters and is no
// good frame is counted and dropped, never handed on. It needs no HAL and no runtime
// source (tinydsm.h only for dsm_pose), so it also builds for the host and the bare image.
#ifndef DSM_UART_FRAME_HPP
#define DSM_UART_FRAME_HPP

#include <stddef.h>
#include <stdint.h>

#include "tinydsm.h"

extern "C" {

// The parser's state (tinydsm.link.frame.FRAME_STATE); the counters are never reset by it.
typedef struct dsm_frame_state {
    uint32_t frames_ok;          // good frames handed on
    uint32_t frames_bad_crc;     // well-formed frames whose CRC disagreed
    uint32_t frames_bad_length;  // runs between delimiters that are no frame's COBS
    uint32_t bytes_skipped;      // the bytes of those runs, and those skipped while hunting
    uint8_t count;               // bytes since the last delimiter; 20: more than a frame's;
                                 // 255: hunting (after init or resync) for a delimiter
    uint8_t coded[19];           // those bytes, up to a frame's
} dsm_frame_state;

// dsm_frame_feed's results.
static const uint8_t DSM_FRAME_MORE = 0u;
static const uint8_t DSM_FRAME_POSE = 1u;
static const uint8_t DSM_FRAME_BAD_CRC = 2u;
static const uint8_t DSM_FRAME_BAD_LENGTH = 3u;
static const uint8_t DSM_FRAME_ARGUMENT = 4u;
static const uint8_t DSM_FRAME_DELIMITER = 0x00u;
static const uint8_t DSM_FRAME_PAYLOAD = 16u;
static const uint8_t DSM_FRAME_CODED = 19u;
static const uint32_t DSM_FRAME_BYTES = 21u;

// A fresh parser: counters zero, hunting for a delimiter (the bytes before the first one are
// skipped, no frame). O(1). A null state does nothing.
void dsm_frame_init(dsm_frame_state* state);

// Drop any partial frame and hunt for the next delimiter, keeping the counters (so the next
// pose is one sent after this call). O(1). A null state does nothing.
void dsm_frame_resync(dsm_frame_state* state);

// Feed one received byte. Returns DSM_FRAME_POSE with the frame's packet in *out when the
// byte (a delimiter) ends a good frame; DSM_FRAME_BAD_CRC or DSM_FRAME_BAD_LENGTH when it
// ends a bad one (counted, dropped, *out untouched); DSM_FRAME_MORE otherwise, also for a
// delimiter after a delimiter; DSM_FRAME_ARGUMENT for a null pointer, changing nothing.
// O(1): at most one COBS decode and one CRC of 16 bytes.
uint8_t dsm_frame_feed(dsm_frame_state* state, uint8_t byte, dsm_pose* out);

}  // extern "C"

static_assert(DSM_FRAME_CODED == DSM_FRAME_PAYLOAD + 2u + 1u, "COBS adds one byte to the payload and CRC");
static_assert(DSM_FRAME_BYTES == 1u + DSM_FRAME_CODED + 1u, "delimiter, COBS, delimiter");
static_assert(sizeof(((dsm_frame_state*)nullptr)->coded) == DSM_FRAME_CODED, "a frame's COBS");
// The layout harnesses read the counters by (tinydsm.link.frame.FRAME_STATE; a test compares).
static_assert(sizeof(dsm_frame_state) == 36, "dsm_frame_state size");
static_assert(offsetof(dsm_frame_state, frames_ok) == 0 && offsetof(dsm_frame_state, frames_bad_crc) == 4 &&
                  offsetof(dsm_frame_state, frames_bad_length) == 8 && offsetof(dsm_frame_state, bytes_skipped) == 12 &&
                  offsetof(dsm_frame_state, count) == 16 && offsetof(dsm_frame_state, coded) == 17,
              "dsm_frame_state offsets");

#endif
