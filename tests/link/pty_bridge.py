"""The generated SDK firmware in rp2040js (tinydsm/hil/bridge.py) behind a pseudo-terminal,
in real time: what a board on a USB-serial adapter is to ``tinydsm link``.

The emulated clock never runs faster than the wall clock: each slice of emulated time
takes at least as long on the wall, so a tau or the link timeout lasts at least as long
for the host as for the firmware (where the emulation is slower, a frame sent on the
wall's time comes early, and the host sends another). The host's bytes go into the link
UART's RX at the baud's pace, and its TX (the firmware's log: ``[firmware] log = "link"``)
comes out on the pty.
"""

from __future__ import annotations

import os
import select
import threading
import time

from tinydsm.hil.bridge import Bridge
from tinydsm.hil.lockstep import byte_ns

__all__ = ["PtyBridge"]

_SLICE_NS = 2_000_000  # emulate at most this much per request, so the host's bytes go in on time


class PtyBridge:
    def __init__(self, elf, robot, bootrom: bytes) -> None:
        self.master, slave = os.openpty()
        self.path = os.ttyname(slave)
        os.close(slave)  # until the host opens it, the master sees a hang-up
        pins = robot.pins
        self.bridge = Bridge(elf, motors=[(m.pwm, m.dir) for _, m in pins.motors], uart=pins.uart,
                             bootrom=bootrom, entry="boot2")
        self.gap_ns = byte_ns(pins.baud)
        self.slow_ns = 0  #: wall time the emulation took beyond the emulated time it ran
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._main, daemon=True)

    def __enter__(self) -> "PtyBridge":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(10)
        self.bridge.close()
        proc = self.bridge.process  # Bridge.close leaves the Node process's stdout to the collector
        if proc.stdout is not None:
            proc.stdout.close()
        os.close(self.master)

    def _main(self) -> None:
        poll = select.poll()
        poll.register(self.master, select.POLLHUP)
        while not self._stop.is_set() and any(ev & select.POLLHUP for _, ev in poll.poll(20)):
            pass
        time.sleep(0.2)  # pyserial flushes its input right after opening
        last, now_ns = time.monotonic(), 0
        try:
            while not self._stop.is_set():
                while select.select([self.master], [], [], 0)[0]:
                    self.bridge.send(os.read(self.master, 4096), gap_ns=self.gap_ns)
                wall = time.monotonic()
                step_ns = min(int((wall - last) * 1e9), _SLICE_NS)  # never more than the wall gave
                if step_ns <= 0:
                    time.sleep(0.0005)
                    continue
                last = wall
                r = self.bridge.run(now_ns + step_ns)
                self.slow_ns += max(0, int((time.monotonic() - wall) * 1e9) - step_ns)
                now_ns = r.t_ns
                if r.tx:
                    os.write(self.master, r.tx)
        except OSError:  # the test closed the pty
            pass
