"""What a radio link does to the bytes on their way: noise, bit flips, drops, silence, bursts.

``LinkFaults`` corrupts each frame's bytes independently at a rate (one draw per byte from its
own PRNG stream, so a seed gives the same faults), and says when the link is silent and when
a burst goes out. The counts are part of the run's summary. None of this can make the
firmware accept a corrupt pose, short of a frame whose CRC-16 the noise happens to keep; the
HIL checks every accepted pose against the packets the camera sent.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tinydsm.model.rng import Rng

__all__ = ["LinkFaults", "STREAM_LINK", "BURST_BYTES"]

#: The PRNG stream of the link's faults (tinydsm.model.rng: 1 the agent's, 2 the world's).
STREAM_LINK = 3
#: A burst: this many noise bytes at once, twice the 32-byte FIFO.
BURST_BYTES = 64


@dataclass
class LinkFaults:
    """Faults on the link: ``rate`` per byte each of noise (a random byte inserted), a bit flip
    and a drop; ``silence`` (start s, length s): the camera sends nothing; ``burst_at`` (s): a
    burst of BURST_BYTES noise bytes sent all at once, unpaced."""

    rate: float = 0.0
    seed: int = 1
    silence: tuple[float, float] | None = None
    burst_at: float | None = None
    counts: dict[str, int] = field(default_factory=lambda: {"noise": 0, "flips": 0, "drops": 0, "silenced": 0,
                                                              "bursts": 0})

    def __post_init__(self) -> None:
        self._rng = Rng(self.seed, STREAM_LINK)
        self._threshold = round(self.rate * (1 << 32))

    def _hit(self) -> bool:
        return self._threshold > 0 and self._rng.next_u32() < self._threshold

    def corrupt(self, frame: bytes) -> bytes:
        """The bytes that arrive for ``frame``."""
        if self._threshold == 0:
            return frame
        out = bytearray()
        for b in frame:
            if self._hit():
                out.append(self._rng.next_u32() & 0xFF)
                self.counts["noise"] += 1
            if self._hit():
                b ^= 1 << (self._rng.next_u32() & 7)
                self.counts["flips"] += 1
            if self._hit():
                self.counts["drops"] += 1
                continue
            out.append(b)
        return bytes(out)

    def silent(self, t_s: float) -> bool:
        """Whether the link carries nothing at ``t_s`` (emulated s)."""
        if self.silence is None:
            return False
        start, length = self.silence
        return start <= t_s < start + length

    def burst(self, t_s: float) -> bytes | None:
        """The burst's bytes the first time ``t_s`` reaches burst_at, else None."""
        if self.burst_at is None or t_s < self.burst_at:
            return None
        self.burst_at = None
        self.counts["bursts"] += 1
        return bytes(self._rng.next_u32() & 0xFF for _ in range(BURST_BYTES))
