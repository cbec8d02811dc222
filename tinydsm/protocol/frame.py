"""The pose link's frame: one pose packet, as the host (camera and radio) sends it.

Defined here once; the firmware's parser (tinydsm/codegen/firmware/uart_frame.*) is checked against
it (tests/codegen/test_generate_frame.py). A frame is the packet's 16 bytes (``dsm_pose``:
x, y, psi int32 and seq uint32, little-endian) and their CRC-16/CCITT-FALSE (polynomial
0x1021, initial 0xFFFF, not reflected, little-endian), COBS-encoded (Cheshire and Baker's
consistent overhead byte stuffing: 18 bytes become 19, none of them zero) between two zero
bytes::

    0x00 | COBS(pose 16 B + CRC 2 B): 19 B, no zero | 0x00

A zero byte always ends what came before it, so noise between frames ends at the next
frame's first byte and can never hide the frame (a sync-and-length format cannot promise
that: noise that looks like a header swallows the real frame's first bytes).
"""

from __future__ import annotations

import binascii
import struct

from tinydsm.model.sas import POSE_PACKET_BYTES

__all__ = ["FRAME_DELIMITER", "FRAME_PAYLOAD", "FRAME_CODED", "FRAME_BYTES", "FRAME_RESULTS", "FRAME_STATE",
           "FRAME_STATE_BYTES", "frame_crc", "cobs_encode", "cobs_decode", "encode_frame"]

#: The byte before and after every frame; no other byte of a frame is zero.
FRAME_DELIMITER = 0x00
#: The packet's bytes: dsm_pose's four 32-bit words.
FRAME_PAYLOAD = POSE_PACKET_BYTES
#: COBS of the payload and its CRC: one code byte more than the 18 bytes.
FRAME_CODED = FRAME_PAYLOAD + 2 + 1
#: delimiter + coded + delimiter.
FRAME_BYTES = 1 + FRAME_CODED + 1
#: dsm_frame_feed's results by name (uart_frame.hpp). BAD_LENGTH: the bytes between two
#: delimiters are not a frame's COBS (wrong count, or a code byte pointing past the end).
FRAME_RESULTS = {"MORE": 0, "POSE": 1, "BAD_CRC": 2, "BAD_LENGTH": 3, "ARGUMENT": 4}
#: dsm_frame_state's fields: (name, C type, offset). The header pins them with static_asserts
#: and a test compares its sizeof/offsetof with these, so a harness can read the counters here.
#: ``coded`` holds the bytes since the last delimiter, ``count`` how many (FRAME_CODED + 1:
#: more than a frame's).
FRAME_STATE = (("frames_ok", "uint32_t", 0), ("frames_bad_crc", "uint32_t", 4),
               ("frames_bad_length", "uint32_t", 8), ("bytes_skipped", "uint32_t", 12),
               ("count", "uint8_t", 16), ("coded[19]", "uint8_t", 17))
FRAME_STATE_BYTES = 36


def frame_crc(data: bytes) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (binascii.crc_hqx with the initial value 0xFFFF)."""
    return binascii.crc_hqx(data, 0xFFFF)


def cobs_encode(data: bytes) -> bytes:
    """COBS of ``data``: every zero replaced by the distance to the next one (a code byte
    before each run of up to 254 non-zero bytes), so the result has no zero byte."""
    out, run = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(run) + 1]) + run
            run.clear()
        else:
            run.append(b)
            if len(run) == 254:  # a full run: code 0xFF, no zero implied after it
                out += b"\xff" + run
                run.clear()
    return bytes(out + bytes([len(run) + 1]) + run)


def cobs_decode(coded: bytes) -> bytes | None:
    """The data ``coded`` is the COBS of, or None when it is none (a zero, or a code byte
    pointing past the end)."""
    out, i = bytearray(), 0
    while i < len(coded):
        code = coded[i]
        if code == 0 or i + code > len(coded):
            return None
        out += coded[i + 1:i + code]
        i += code
        if code < 0xFF and i < len(coded):
            out.append(0)
    return bytes(out)


def encode_frame(x: int, y: int, psi: int, seq: int) -> bytes:
    """One frame of the pose link, as the base station sends it (Q16.16 x, y in mm, psi in
    degrees; seq the packet number). Raises struct.error for a value outside its C type."""
    payload = struct.pack("<iiiI", x, y, psi, seq)
    coded = cobs_encode(payload + struct.pack("<H", frame_crc(payload)))
    return bytes([FRAME_DELIMITER]) + coded + bytes([FRAME_DELIMITER])
