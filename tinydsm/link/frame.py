"""The pose link's frame: one pose packet, as the host (camera and radio) sends it.

Defined here once; the firmware's parser (codegen/firmware/uart_frame.*) is checked against
it (tests/codegen/test_generate_frame.py). A frame is ``FRAME_SYNC``, a length byte
(``FRAME_PAYLOAD``), the payload of ``dsm_pose`` (x, y, psi int32 and seq uint32,
little-endian) and a CRC-16/CCITT-FALSE (polynomial 0x1021, initial 0xFFFF, not reflected)
of the length and payload bytes, little-endian.
"""

from __future__ import annotations

import binascii
import struct

__all__ = ["FRAME_SYNC", "FRAME_PAYLOAD", "FRAME_BYTES", "FRAME_RESULTS", "FRAME_STATE", "FRAME_STATE_BYTES",
           "frame_crc", "encode_frame"]

#: The first byte of every frame.
FRAME_SYNC = 0xA5
#: The payload's bytes: dsm_pose's four 32-bit words.
FRAME_PAYLOAD = 16
#: sync + length + payload + CRC-16.
FRAME_BYTES = 1 + 1 + FRAME_PAYLOAD + 2
#: dsm_frame_feed's results by name (uart_frame.hpp).
FRAME_RESULTS = {"MORE": 0, "POSE": 1, "BAD_CRC": 2, "BAD_LENGTH": 3, "ARGUMENT": 4}
#: dsm_frame_state's fields: (name, C type, offset). The header pins them with static_asserts
#: and a test compares its sizeof/offsetof with these, so a harness can read the counters here.
#: ``taken`` holds the bytes after the sync (length, payload, CRC), ``count`` how many of the
#: frame's bytes arrived (0: hunting for a sync).
FRAME_STATE = (("frames_ok", "uint32_t", 0), ("frames_bad_crc", "uint32_t", 4),
               ("frames_bad_length", "uint32_t", 8), ("bytes_skipped", "uint32_t", 12),
               ("count", "uint8_t", 16), ("taken[19]", "uint8_t", 17))
FRAME_STATE_BYTES = 36


def frame_crc(data: bytes) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (binascii.crc_hqx with the initial value 0xFFFF)."""
    return binascii.crc_hqx(data, 0xFFFF)


def encode_frame(x: int, y: int, psi: int, seq: int) -> bytes:
    """One frame of the pose link, as the base station sends it (Q16.16 x, y in mm, psi in
    degrees; seq the packet number). Raises struct.error for a value outside its C type."""
    body = bytes([FRAME_PAYLOAD]) + struct.pack("<iiiI", x, y, psi, seq)
    return bytes([FRAME_SYNC]) + body + struct.pack("<H", frame_crc(body))
