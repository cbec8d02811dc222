"""One link session: poses to the firmware as frames, its log back, the model in lockstep.

The firmware runs the DSM; the host sends it a pose frame whenever it reads one and
follows its log (``tinydsm.protocol.log``'s lines). A read is due when the firmware starts a
step (after its boot line, a step line or a timeout line) and after an action (an act
line) once the action's longer tau and ``settle_ms`` have passed, so the robot rests. The
host then sends the source's next reading; if no line follows within ``resend_ms``, the
frame was lost or came early (the firmware drops what arrived before its read) and the
next reading is sent. Each read the firmware makes it reports (a ``pose`` line, the seq of
the frame it took), so a frame resent just as the firmware took the one before, and
dropped by it, is never taken for the one it read. A frame that arrives while the firmware does not read is dropped
by it, so a frame too many is harmless. A lost reading (no pose) is never replaced by
an old one: nothing is sent, and the firmware's link timeout ends the step if the
source stays without a pose.

The model (``tinydsm.model.agent.Agent``, the firmware's specification) follows every step
(``lockstep``): when a step line arrives it makes the same step on the packets the
firmware read (its ``pose`` lines), and the firmware's act and step lines are checked against it, so each
trace row is the model's record of a step the firmware made, checked; a difference ends
the session as a divergence. The rows are ``tinydsm run``'s (``development.step_row``).

On an emulated board's clock (``--emulator``, tinydsm.link.emulated) the pacing is the
HIL's instead: the board runs only when asked, to the next frame due or the firmware's
next line or motor edge; the HIL's camera sends a frame whenever the robot rests and its
period has passed, and the world moves by the pins. The lockstep is the same.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Callable, Iterator, Protocol

from tinydsm.experiments.development import Row, step_row
from tinydsm.experiments.metrics import SelectionTracker
from tinydsm.model.agent import Agent
from tinydsm.model.errors import TinyDsmError
from tinydsm.model.fixed import q16_to_float
from tinydsm.model.kg import MOTOR
from tinydsm.model.params import RobotConfig
from tinydsm.protocol.frame import encode_frame
from tinydsm.protocol.log import BUDGET_TAG, CALLS, LogLine, LogLineError, parse_line

from . import defaults
from .emulated import BoardClockError
from .lockstep import Attempt, Divergence, Sent, check_acts, check_step, model_step
from .sources import TIMEOUT_EVENT, PoseSource, Reading

#: The tag ``_parse`` gives a firmware line that arrived garbled (no line of the firmware's has it).
GARBLED = "garbled"

__all__ = ["Port", "LinkSettings", "LinkCounts", "LinkSession", "LinkError", "Divergence", "SessionEnded", "BoardLost",
           "FirmwareSilent", "FirmwareStopped", "PortLost", "SourceStopped", "GarbledLine", "budget_mismatch",
           "timeout_row"]


class Port(Protocol):
    """What the session needs of a serial port (pyserial's Serial has it)."""

    def read(self, size: int = 1) -> bytes: ...
    def write(self, data: bytes) -> int | None: ...
    @property
    def in_waiting(self) -> int: ...


class LinkError(TinyDsmError):
    """The firmware on the port cannot be linked (another config, no log, an error line)."""


class SessionEnded(Exception):
    """The session ended before its time for a reason of the robot's side: the steps made so
    far are kept (``tinydsm link`` writes them, exit 1). ``end`` is summary.json's
    ``link.end``."""

    end = "ended"


def _when(last_step: int | None, before: str = "before its first step") -> str:
    """Where in the session an end came, for its message."""
    return before if last_step is None else f"after step {last_step}"


class FirmwareSilent(SessionEnded):
    """The firmware stopped answering: no line for longer than any step waits."""

    end = "silent"

    def __init__(self, last_step: int | None, quiet_s: float) -> None:
        self.last_step, self.quiet_s = last_step, quiet_s
        super().__init__(f"the firmware stopped answering {_when(last_step)}: no line for {quiet_s:.1f} s")


class PortLost(SessionEnded):
    """A port failed mid-session (a USB adapter or board pulled out): ``key`` --port or --log-port."""

    end = "port-lost"

    def __init__(self, key: str, name: object, last_step: int | None, exc: OSError) -> None:
        super().__init__(f"{key} {name} failed {_when(last_step)} ({exc.strerror or exc}): was it unplugged?")


class SourceStopped(SessionEnded):
    """A live source (a camera) gave no more readings mid-session, or none for ``stall_s``:
    it was unplugged or failed. A replay's last reading is no fault (``run`` returns "ended")."""

    end = "source-stopped"

    def __init__(self, name: str, last_step: int | None, stalled_s: float | None = None) -> None:
        what = "no more readings" if stalled_s is None else f"no reading for {stalled_s:g} s"
        when = _when(last_step, before="before the firmware's first step")
        super().__init__(f"the {name} source gave {what} {when} (the camera unplugged or failed?)")


class GarbledLine(SessionEnded):
    """A firmware line arrived garbled (a corrupt byte on the log): a step the host did not
    see whole cannot be checked, nor the steps after it."""

    end = "garbled"

    def __init__(self, last_step: int | None, why: str) -> None:
        super().__init__(f"a firmware line arrived garbled {_when(last_step)}: {why}; the model cannot follow a "
                         "step it did not see whole (is the log's wiring or radio noisy?)")


class FirmwareStopped(SessionEnded):
    """The firmware restarted mid-session (a budget or boot line: its DSM state is lost,
    ``end`` "restarted") or halted (an error line, ``end`` "halted")."""

    def __init__(self, end: str, why: str) -> None:
        self.end = end
        super().__init__(why)


class BoardLost(SessionEnded):
    """The emulated board (``--emulator``) went away or refused a request mid-session: its
    process stopped or was killed."""

    end = "board-lost"

    def __init__(self, last_step: int | None, why: str) -> None:
        super().__init__(f"the emulated board was lost {_when(last_step)}: {why} (did its process stop?)")


@dataclass(frozen=True, kw_only=True)
class LinkSettings:
    """The session's timing (docs/link.md, "Pacing")."""

    settle_ms: int = defaults.SETTLE_MS  #: after an action's tau (and the boot), before a pose is sent: the robot rests
    tau_scale: float = 1.0  #: the wait is tau x this: 0 for a firmware that does not run in real time
    resend_ms: int = 250  #: a sent frame with no line after it this long is replaced
    rate_hz: float = defaults.REPLAY_RATE_HZ  #: a replayed source's frame rate (a live one has its own)
    boot_s: float = 10.0  #: how long to wait for the budget line
    quiet_s: float = 5.0  #: silence beyond every wait the firmware has, before it counts as stopped
    stall_s: float = 5.0  #: a live source (a camera) without a reading this long has stopped


@dataclass
class LinkCounts:
    """What crossed the link (summary.json's ``link``)."""

    frames_sent: int = 0  #: frames the host wrote
    frames_accepted: int = 0  #: good frames the firmware took (its frames_ok)
    frames_rejected: int = 0  #: frames it counted bad (bad CRC or length)
    bytes_skipped: int = 0  #: bytes outside a frame
    overruns: int = 0  #: bytes its UART or ring lost
    lost: int = 0  #: source readings with no pose: nothing sent
    timeouts: int = 0  #: steps the firmware ended with its link timeout
    watchdog_resets: int = 0  #: boots after a watchdog reset
    noise_lines: int = 0  #: log lines that were no firmware line

    def update(self, line: LogLine) -> None:
        v = line.values
        self.frames_accepted, self.bytes_skipped, self.overruns = v["frames_ok"], v["skipped"], v["overruns"]
        self.frames_rejected = v["bad_crc"] + v["bad_length"]


def budget_mismatch(robot: RobotConfig, text: str) -> str | None:
    """None when the firmware's budget line is this config's (tinydsm.codegen.pico.budget_line), else why."""
    from tinydsm.codegen.pico import budget_line

    want = budget_line(robot)
    return None if text == want else f"its budget line {text!r} is not this config's {want!r}"


class _LiveReader:
    """A live source read all the time on its own thread (a camera's frames go stale in its
    driver's queue otherwise); ``next_after`` waits for a reading taken after a time."""

    def __init__(self, readings: Iterator[Reading], clock: Callable[[], float]) -> None:
        self._readings, self._clock = readings, clock
        self._cond = threading.Condition()
        self._latest: tuple[float, Reading] | None = None
        self._ended = False
        self._error: BaseException | None = None
        threading.Thread(target=self._pump, name="tinydsm-link-camera", daemon=True).start()

    def _pump(self) -> None:
        try:
            for reading in self._readings:
                with self._cond:
                    self._latest = (self._clock(), reading)
                    self._cond.notify_all()
        except BaseException as exc:  # handed to the session's thread
            self._error = exc
        with self._cond:
            self._ended = True
            self._cond.notify_all()

    def next_after(self, t: float, stall_s: float) -> Reading | None:
        """The first reading taken at ``t`` or later; None when the source has ended.
        TimeoutError when none comes within ``stall_s`` (a camera whose driver hangs)."""
        with self._cond:
            while not (self._latest is not None and self._latest[0] >= t) and not self._ended:
                if self._clock() - t > stall_s:
                    raise TimeoutError
                self._cond.wait(min(0.5, stall_s))
            if self._error is not None:
                raise self._error
            return None if self._ended else self._latest[1]  # type: ignore[index]


class LinkSession:
    """The link to one firmware: ``run`` until ``minutes`` have passed, a row per step."""

    def __init__(self, robot: RobotConfig, port: Port, source: PoseSource, *, seed: int = 1,
                 settings: LinkSettings = LinkSettings(), log_port: Port | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.robot, self.port, self.source, self.settings = robot, port, source, settings
        self._motors = tuple(robot.actuator_indices(MOTOR))  # the [sas] index of the board's motor 0, 1, ...
        self.log_port = log_port if log_port is not None else port
        self.agent = Agent(robot, seed)
        self.counts = LinkCounts()
        self.boot: LogLine | None = None
        self.last_step: int | None = None
        self._clock = clock
        self._t0 = clock()
        self._buf = b""
        self._tracker = SelectionTracker(self.agent.kg.n)
        self._thresholds = [q16_to_float(s.f_threshold) for s in robot.skills]
        self._readings = source.readings()
        self._live = _LiveReader(self._readings, clock) if source.live else None
        self._last_read = -1e9
        self._pending_events: list[str] = []
        self._names = self.agent.kg.names
        self._budget: LogLine | None = None
        self._written = 0  #: bytes written to the port
        self._sent = Sent()  #: the frames sent that the firmware may still read, by seq

    # -- time and the log -------------------------------------------------------------------

    def now_ms(self) -> int:
        """The session's clock: the source's (a simulated world's) if it has one, else wall ms."""
        own = self.source.clock_ms()
        return own if own is not None else round((self._clock() - self._t0) * 1000)

    def _wall(self) -> float:
        return self._clock() - self._t0

    def _lines(self, wait_s: float) -> list[LogLine]:
        """The firmware lines that arrived within ``wait_s`` (at least one poll)."""
        port = self.log_port
        deadline = self._clock() + wait_s
        out: list[LogLine] = []
        while True:
            try:
                n = port.in_waiting
                chunk = port.read(n if n else 1)
            except OSError as exc:  # pyserial's SerialException is one
                raise self._lost(port, exc) from None
            if chunk:
                self._buf += chunk
                *lines, self._buf = self._buf.split(b"\n")
                for raw in lines:
                    line = self._parse(raw)
                    if line is not None:
                        out.append(line)
                if len(self._buf) > 4096:  # no newline in 4 KiB: not the firmware's log
                    self.counts.noise_lines += 1
                    self._buf = b""
            if out or self._clock() >= deadline:
                return out

    def _parse(self, raw: bytes) -> LogLine | None:
        """The firmware line ``raw``, or None for other output (counted). A line with a
        firmware tag whose fields are not that tag's, after the boot line, is a line the
        firmware printed and the log garbled: a ``GARBLED`` line, which ends the session
        (the model cannot follow a step it did not see whole)."""
        text = raw.decode("ascii", "replace").rstrip("\r")
        try:
            line = parse_line(text)  # a byte that is no ASCII is U+FFFD: no field's digit
        except LogLineError as exc:
            line = LogLine(GARBLED, {}, str(exc)) if self.boot is not None else None
        if (line is None or line.tag == GARBLED) and raw.strip():
            self.counts.noise_lines += 1
        return line

    def _lost(self, port: Port, exc: OSError) -> PortLost:
        key = "--port" if port is self.port else "--log-port"
        return PortLost(key, getattr(port, "port", None) or "", self.last_step, exc)

    def _write(self, frame: bytes) -> None:
        try:
            self.port.write(frame)
        except OSError as exc:
            raise self._lost(self.port, exc) from None
        self._written += len(frame)
        self.counts.frames_sent += 1

    # -- sending ----------------------------------------------------------------------------

    def _next_reading(self) -> Reading | None:
        """The source's next reading, None when it has ended. A live source's: the first taken
        after this call (never one from before the firmware asked); any other's, paced at
        rate_hz (0: unpaced)."""
        if self._live is not None:
            try:
                return self._live.next_after(self._clock(), self.settings.stall_s)
            except TimeoutError:
                raise SourceStopped(self.source.name, self.last_step, self.settings.stall_s) from None
        if self.settings.rate_hz > 0:
            gap = self._last_read + 1.0 / self.settings.rate_hz - self._clock()
            if gap > 0:
                time.sleep(gap)
            self._last_read = self._clock()
        return next(self._readings, None)

    def _send(self) -> str:
        """Send the next reading's frame: "sent", "lost" (the reading had no pose: nothing
        sent, counted) or "ended" (the source has no more readings)."""
        reading = self._next_reading()
        if reading is None and self._live is not None:  # a camera never runs out of frames
            raise SourceStopped(self.source.name, self.last_step)
        if reading is None:
            return "ended"
        if reading.packet is None:
            self.counts.lost += 1
            return "lost"
        p = reading.packet
        self._write(encode_frame(p.x, p.y, p.psi, p.seq))
        self._sent.add(p)
        return "sent"

    # -- the session ------------------------------------------------------------------------

    def _on_boot_line(self, line: LogLine) -> bool:
        """A line before the first step: True at the boot line that follows the budget line.
        LinkError for another config's firmware, a firmware already running or halted."""
        if line.tag == BUDGET_TAG:
            why = budget_mismatch(self.robot, line.text)
            if why is not None:
                raise LinkError("--config", self.robot.name, f"the firmware on the port is of another "
                                                             f"config: {why}")
            self._budget = line
        elif line.tag == "boot":
            if self._budget is None:
                return False
            self.boot = line
            if line["watchdog"]:
                self.counts.watchdog_resets += 1
                self._pending_events.append("watchdog-reset")
            return True
        elif line.tag in ("step", "timeout", "act", "pose"):
            raise LinkError("--port", None, f"the firmware is already running (its first line was a "
                                            f"{line.tag!r} line of step {line['step']}): reset the board "
                                            "(RUN button or power) and start tinydsm link again")
        elif line.tag == "error":
            raise LinkError("--port", None, str(_halted(line)))
        return False

    def wait_for_boot(self) -> None:
        """Read up to the budget line and the boot line; LinkError for another config's
        firmware, a firmware already running or no firmware line at all."""
        deadline = self._wall() + self.settings.boot_s
        while self._wall() < deadline:
            for line in self._lines(min(0.2, max(deadline - self._wall(), 0.0))):
                if self._on_boot_line(line):
                    return
        seen = "no line at all" if not self.counts.noise_lines else f"{self.counts.noise_lines} lines, none the firmware's"
        raise LinkError("--port", None, f"no budget line from the firmware in {self.settings.boot_s:g} s ({seen}): "
                                        "is the board running the generated firmware, is --baud its baud, "
                                        "and does --log-port carry its log ([firmware] log)?")

    def run(self, minutes: float, on_row: Callable[[Row, "LinkSession"], None]) -> str:
        """Link until ``minutes`` have passed on the session's clock ("time") or the source
        has no more readings ("ended"); returns which. Each completed step gives
        ``on_row(row, self)``. Raises Divergence (the firmware's step is not the model's),
        SessionEnded (FirmwareSilent; FirmwareStopped: an error line, a restart; PortLost;
        SourceStopped: a camera that gives no more frames; GarbledLine), or
        LinkError (another config's firmware, or none). A source on an emulated
        board's clock (``EmulatedSim``) is run on that clock (``_run_emulated``)."""
        if getattr(self.source, "board", None) is not None:
            return self._run_emulated(minutes, on_row)
        s = self.settings
        if self.boot is None:
            self.wait_for_boot()
        attempt = Attempt(frames_ok_at_start=self.counts.frames_accepted, t_start_ms=self.now_ms(),
                              n_actuators=len(self.robot.sas_actuators))
        send_at = self._wall() + s.settle_ms / 1000  # the first step's first read, after dsm_init
        last_line = self._wall()
        quiet = s.quiet_s + self._timeout_s()
        while True:
            wall = self._wall()
            if wall >= send_at:
                sent = self._send()
                if sent == "ended":
                    return "ended"
                # a lost reading: the source's next one (it paces itself, or rate_hz does)
                send_at = self._wall() + (s.resend_ms / 1000 if sent == "sent" else 0.0)
            lines = self._lines(max(min(send_at - self._wall(), 0.05), 0.0))
            if not lines:
                if self._wall() - last_line > quiet:
                    raise FirmwareSilent(self.last_step, self._wall() - last_line)
                continue
            last_line = self._wall()
            for line in lines:
                tag = line.tag
                if tag == "pose":
                    attempt.pose(self.agent.step_count, line, self._sent)
                elif tag == "scalar":
                    attempt.scalar(self.agent.step_count, line)
                elif tag == "act":
                    self._on_act(line, attempt)
                    longest = max(tau for _, tau, _ in line.commands) * s.tau_scale
                    send_at = self._wall() + (longest + s.settle_ms) / 1000
                    quiet = s.quiet_s + self._timeout_s() + longest / 1000
                elif tag == "step":
                    row = self._on_step(line, attempt)
                    on_row(row, self)
                    attempt = Attempt(frames_ok_at_start=self.counts.frames_accepted, t_start_ms=self.now_ms(),
                              n_actuators=len(self.robot.sas_actuators))
                    send_at, quiet = self._wall(), s.quiet_s + self._timeout_s()
                    if self.now_ms() >= minutes * 60_000:
                        return "time"
                elif tag == "timeout":
                    on_row(self._on_timeout(line, attempt), self)
                    attempt = Attempt(frames_ok_at_start=self.counts.frames_accepted, t_start_ms=self.now_ms(),
                              n_actuators=len(self.robot.sas_actuators))
                    send_at, quiet = self._wall(), s.quiet_s + self._timeout_s()
                    if self.now_ms() >= minutes * 60_000:  # a robot out of view times out: time ends it too
                        return "time"
                elif tag == "error":
                    raise _halted(line)
                elif tag in ("boot", BUDGET_TAG):
                    raise self._restarted(tag)
                elif tag == GARBLED:
                    raise GarbledLine(self.last_step, line.text)

    def _restarted(self, tag: str) -> FirmwareStopped:
        return FirmwareStopped("restarted", f"the firmware restarted after step {self.last_step} (a {tag!r} line): "
                                            "its DSM state is lost")

    def _timeout_s(self) -> float:
        return (self.boot["link_timeout_ms"] if self.boot is not None else 1000) / 1000

    # -- the firmware's lines against the model -----------------------------------------------

    def _on_act(self, line: LogLine, attempt: Attempt) -> None:
        self.source.execute(attempt.act(line))

    def _on_step(self, line: LogLine, attempt: Attempt) -> Row:
        step = self.agent.step_count
        self.counts.update(line)
        res, actions = model_step(self.robot, self.agent, attempt)
        assert res is not None
        check_acts(step, attempt, actions)
        check_step(step, line, res, line["frames_ok"] - attempt.frames_ok_at_start)
        self.last_step = res.step
        events = self._pending_events + list(res.events) + self.source.end_step(self.now_ms())
        self._pending_events = []
        return step_row(self.agent, self._tracker, self._thresholds, res, t0=attempt.t_start_ms,
                        t_end=self.now_ms(), events=events, true_pose=self.source.true_pose(),
                        payload_g=self.source.payload_g())

    def _on_timeout(self, line: LogLine, attempt: Attempt) -> Row:
        read = line["frames_ok"] - attempt.frames_ok_at_start
        self.counts.update(line)
        self.counts.timeouts += 1
        step = self.agent.step_count
        res, actions = model_step(self.robot, self.agent, attempt, timed_out=True)
        if res is not None:
            raise Divergence(step, "step's reads (it timed out after)", read, "all of them")
        check_acts(step, attempt, actions)
        self.source.waited(round(self._timeout_s() * 1000))
        events = self._pending_events + self.source.end_step(self.now_ms())
        self._pending_events = []
        return timeout_row(line["step"], attempt.t_start_ms, self.now_ms(), read, events)

    # -- on an emulated board's clock (tinydsm.link.emulated) --------------------------------

    def _advance(self, until_ns: int) -> list[dict]:
        """Run the emulated board until ``until_ns``, its next line or motor edge; the motors'
        events and the firmware's lines ({"type": "line", "t_ns", "line"}), in time order."""
        src = self.source
        r = self._board(src.board.run, until_ns, self._written)
        src.now_ns = r["t_ns"]
        if r["stop"] in ("break", "fault"):
            why = f"the emulated core stopped at {r['t_ns'] / 1e9:.6f} s: {r.get('cause') or 'the board said no cause'}"
            if self.boot is None:
                raise LinkError("--emulator", src.board.path, why)
            raise FirmwareStopped("faulted", f"{why} {_when(self.last_step)}")
        events = [e for e in r["events"] if e["type"] in ("motor_on", "motor_off", "led", "adc")]
        data = b""
        deadline = self._clock() + 10.0
        while len(data) < r["tx"]:  # the board wrote them to the pty before it replied
            if self._clock() > deadline:
                raise LinkError("--port", None, f"the emulated board sent {r['tx']} bytes, {len(data)} arrived")
            try:
                data += self.log_port.read(r["tx"] - len(data))
            except OSError as exc:
                raise self._lost(self.log_port, exc) from None
        self._buf += data
        *lines, self._buf = self._buf.split(b"\n")
        for raw in lines:
            line = self._parse(raw)
            if line is not None:
                events.append({"type": "line", "t_ns": r["t_ns"], "line": line})
        return sorted(events, key=lambda e: e["t_ns"]) if len(events) > 1 else events

    def _board(self, request: Callable, *args):
        """A side-channel request; once the firmware has booted, a board that went away ends
        the session (BoardLost) and the steps so far are kept. Before, it is a usage error."""
        try:
            return request(*args)
        except BoardClockError as exc:
            if self.boot is None:
                raise
            raise BoardLost(self.last_step, exc.problem) from None

    def _boot_emulated(self) -> None:
        """Run the board to its budget and boot lines, and its store line if it has one
        (within 2 s emulated): the first step starts there, as in ``tinydsm hil``."""
        from tinydsm.protocol.log import STORE_LINES

        deadline, store = 2_000_000_000, None
        while self.boot is None or (store is None and self.source.board.store):
            if self.source.now_ns >= deadline:
                raise LinkError("--emulator", self.source.board.path, "the firmware printed no budget, boot and "
                                                                      "store line within 2 s emulated")
            for ev in self._advance(deadline):
                if ev["type"] != "line":
                    continue
                if self.boot is None:
                    self._on_boot_line(ev["line"])
                elif ev["line"].tag in STORE_LINES:
                    store = ev["line"]

    def _run_emulated(self, minutes: float, on_row: Callable[[Row, "LinkSession"], None]) -> str:
        """``run`` on the board's clock: the HIL's camera pacing (SimCamera.due), the world
        moved by the pins (Driven), each step checked by the model as on the wall's clock."""
        from tinydsm.sim.camera import HUNG_NS, Driven  # HUNG_NS: as long as the HIL waits

        src = self.source
        cam = src.camera
        self._boot_emulated()
        end_ns = round(minutes * 60_000) * 1_000_000
        while src.now_ns < end_ns:
            attempt = Attempt(frames_ok_at_start=self.counts.frames_accepted, t_start_ms=self.now_ms(),
                              n_actuators=len(self.robot.sas_actuators))
            current: Driven | None = None
            last = src.now_ns
            end: LogLine | None = None
            while end is None:
                now = src.now_ns
                if cam.due(now, current is not None):
                    p, frame = cam.frame(now)
                    self._write(frame)
                    self._sent.add(p)
                    cam.on_air(now + len(frame) * src.board.byte_ns)  # its last byte, and one more
                horizon = now + HUNG_NS if current is not None else cam.horizon(now)
                for ev in self._advance(min(horizon, last + HUNG_NS)):
                    if ev["type"] == "adc":  # a conversion waits for the world's reading of now
                        self._board(src.board.adc, cam.adc(ev).value >> 16)
                    elif ev["type"] == "led":
                        cam.led(ev)
                    elif ev["type"] != "line":
                        if current is not None:
                            current.record(ev)
                    else:
                        line, last = ev["line"], ev["t_ns"]
                        if line.tag == "pose":
                            attempt.pose(self.agent.step_count, line, self._sent)
                        elif line.tag == "scalar":
                            attempt.scalar(self.agent.step_count, line)
                        elif line.tag == "act":
                            attempt.act(line)
                            current = Driven(line, ev["t_ns"], self._motors)
                        elif line.tag in ("step", "timeout"):
                            end = line
                        elif line.tag == "error":
                            raise _halted(line)
                        elif line.tag in ("boot", BUDGET_TAG):
                            raise self._restarted(line.tag)
                        elif line.tag == GARBLED:
                            raise GarbledLine(self.last_step, line.text)
                    if current is not None and current.done:
                        cam.move(current.motion())
                        current = None
                if src.now_ns - last >= HUNG_NS:
                    raise FirmwareSilent(self.last_step, (src.now_ns - last) / 1e9)
            if end.tag == "step":
                on_row(self._on_step(end, attempt), self)
            else:
                on_row(self._on_timeout(end, attempt), self)
        return "time"


def timeout_row(step: int, t0: int, t_end: int, read: int, events: list[str]) -> Row:
    """The trace row of an attempt of step ``step`` that the firmware's link timeout ended
    after ``read`` good frames, from ``t0`` to ``t_end`` ms: no step was made (the model's
    attempt ended at the same read), so only the event ``link-timeout:READ`` and what
    happened before the next attempt (``events``). ``tinydsm hil`` writes the same row."""
    return {"step": step, "t_ms": t0, "t_end_ms": t_end, "events": [f"{TIMEOUT_EVENT}{read}", *events]}


def _halted(line: LogLine) -> FirmwareStopped:
    call = CALLS.get(line["call"], "unknown")
    return FirmwareStopped("halted", f"the firmware halted at step {line['step']}: call {line['call']} ({call}) "
                                     f"returned code {line['code']}")

