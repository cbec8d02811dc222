"""A fake of the generated firmware on a pseudo-terminal: the model's agent behind the
firmware's log lines (tinydsm.protocol.log) and frame format (tinydsm.protocol.frame).

It behaves as tinydsm/codegen/firmware/main.cpp does, for what the host can see: the budget line
and the boot line, then per step an act line per action and a step line, a timeout line
(and the step again) when no good frame arrives within the link timeout, and each read
taking the first good frame after it began. Frames that arrived before are dropped: here
just before the line the host answers, which is the same, since nothing the host sends
in answer to a line can arrive before it. Its taus take no time. Faults for the tests:
``budget`` (another firmware's line), ``silent_after`` (stop answering after that step),
``noise`` (garbage before the first line), ``started`` (no budget line: already running),
``answer_s`` (the time from a read to what follows it: a slow firmware, so the host sends
another frame just as the firmware took the previous one), ``after_step`` (step N, text: a
line printed after that step's line, a restart's budget line or an error line, and then
silence), ``unplug_after`` (the port goes away after that step: its pty is closed).
"""

from __future__ import annotations

import os
import select
import struct
import threading
import time

from tinydsm.codegen.pico import budget_line
from tinydsm.model.agent import Agent
from tinydsm.protocol.frame import FRAME_DELIMITER, FRAME_PAYLOAD, cobs_decode, frame_crc
from tinydsm.protocol.log import render_line
from tinydsm.protocol.pwm import duty_level, pwm_setup
from tinydsm.model.sas import PosePacket

__all__ = ["FakeFirmware"]

_TOP = pwm_setup(125_000_000, 20_000)[1]


class _ReadTimeout(Exception):
    pass


class FakeFirmware:
    def __init__(self, robot, seed: int = 1, *, link_timeout_ms: int = 1000, budget: str | None = None,
                 silent_after: int | None = None, noise: bytes = b"", started: bool = False,
                 max_steps: int = 10_000, answer_s: float = 0.0, after_step: tuple[int, str] | None = None,
                 unplug_after: int | None = None) -> None:
        self.robot, self.seed = robot, seed
        self.master, slave = os.openpty()
        self.path = os.ttyname(slave)
        os.close(slave)  # until the host opens it, the master sees a hang-up (POLLHUP)
        self.link_timeout_ms, self.budget, self.silent_after = link_timeout_ms, budget, silent_after
        self.noise, self.started, self.max_steps = noise, started, max_steps
        self.answer_s = answer_s
        self.after_step, self.unplug_after = after_step, unplug_after
        self._closed = False
        self.counts = {"frames_ok": 0, "bad_crc": 0, "bad_length": 0, "skipped": 0, "overruns": 0}
        self.steps: list = []
        self.poses: list[PosePacket] = []
        self._rx = b""
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._main, daemon=True)

    def __enter__(self) -> "FakeFirmware":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(5)
        if not self._closed:
            os.close(self.master)

    def _wait_for_host(self) -> None:
        """Boot once the host has opened the port (and pyserial has flushed its input), as a
        board does that the user resets after starting tinydsm link."""
        poll = select.poll()
        poll.register(self.master, select.POLLHUP)
        while not self._stop.is_set() and any(ev & select.POLLHUP for _, ev in poll.poll(20)):
            time.sleep(0.02)
        time.sleep(0.2)

    # -- the wire ---------------------------------------------------------------------------

    def _print(self, text: str) -> None:
        os.write(self.master, (text + "\r\n").encode())

    def _discard(self) -> None:
        while select.select([self.master], [], [], 0)[0]:
            os.read(self.master, 4096)
        self._rx = b""

    def _read_pose(self) -> PosePacket:
        deadline = time.monotonic() + self.link_timeout_ms / 1000
        while not self._stop.is_set():
            pose = self._parse()
            if pose is not None:
                time.sleep(self.answer_s)  # the frames that arrive meanwhile are dropped before the next line
                return pose
            left = deadline - time.monotonic()
            if left <= 0:
                raise _ReadTimeout
            if select.select([self.master], [], [], min(left, 0.05))[0]:
                self._rx += os.read(self.master, 4096)
        raise _ReadTimeout

    def _parse(self) -> PosePacket | None:
        """The next good frame in what arrived (tinydsm.protocol.frame: COBS between zero bytes)."""
        while True:
            end = self._rx.find(bytes([FRAME_DELIMITER]))
            if end < 0:
                return None
            coded, self._rx = self._rx[:end], self._rx[end + 1:]
            if not coded:  # a frame's opening delimiter, or the one between two frames
                continue
            data = cobs_decode(coded)
            if data is None or len(data) != FRAME_PAYLOAD + 2:
                self.counts["bad_length"] += 1
                continue
            if struct.unpack("<H", data[FRAME_PAYLOAD:])[0] != frame_crc(data[:FRAME_PAYLOAD]):
                self.counts["bad_crc"] += 1
                continue
            self.counts["frames_ok"] += 1
            return PosePacket(*struct.unpack("<iiiI", data[:FRAME_PAYLOAD]))

    # -- the firmware -----------------------------------------------------------------------

    def _main(self) -> None:
        try:
            self._wait_for_host()
            self._run()
        except OSError:  # the test closed the pty
            pass

    def _run(self) -> None:
        if self.noise:
            os.write(self.master, self.noise)
        agent = Agent(self.robot, self.seed)
        fake = self

        class IO:
            k = 0

            def read_pose(self) -> PosePacket:
                p = fake._read_pose()
                fake.poses.append(p)
                fake._discard()  # the firmware stops listening once a read has its frame
                fake._print(render_line("pose", step=agent.step_count, seq=p.seq))
                return p

            def execute(self, action) -> None:
                c = [(m.value, m.tau_ms, duty_level(m.value, _TOP)) for m in action]
                fake._discard()
                fake._print(render_line("act", step=agent.step_count, k=self.k,
                                        **{f"{n}{i}": v for i in range(len(c)) for n, v in zip(("force", "tau", "duty"), c[i])}))
                self.k += 1
                self.last = c

        if not self.started:
            self._print(self.budget or budget_line(self.robot))
            self._discard()
            self._print(render_line("boot", watchdog=0, clk_sys_hz=125_000_000, pwm_div=1, pwm_top=_TOP,
                                    link_timeout_ms=self.link_timeout_ms, watchdog_ms=2000))
        while not self._stop.is_set() and len(self.steps) < self.max_steps:
            io = IO()
            try:
                res = agent.step(io)
            except _ReadTimeout:
                if self._stop.is_set():
                    return
                self._discard()
                self._print(render_line("timeout", step=agent.step_count, ms=self.link_timeout_ms, **self.counts))
                continue
            self.steps.append(res)
            last = io.last
            if self.silent_after is not None and res.step >= self.silent_after:
                self._stop.wait()
                return
            self._discard()
            self._print(render_line(
                "step", step=res.step, skill=res.selected, f=res.f_new, learning=int(res.learning),
                accepted=int(res.accepted), actions=len(res.actions),
                **{f"{n}{i}": v for i in range(len(last)) for n, v in zip(("force", "tau", "duty"), last[i])}, **self.counts))
            if self.after_step is not None and res.step == self.after_step[0]:
                self._print(self.after_step[1])
                self._stop.wait()
                return
            if self.unplug_after is not None and res.step == self.unplug_after:
                time.sleep(0.5)  # the step line reaches the host; then the adapter is pulled out
                self._closed = True
                os.close(self.master)  # the host's end of the pty fails
                return
