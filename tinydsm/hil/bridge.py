"""The Python end of the emulated RP2040: bridge.mjs (rp2040js in Node.js) over two pipes.

``Bridge(elf, motors=..., uart=...)`` starts ``node bridge.mjs``, writes the ELF's loadable
segments into the emulated XIP flash (with the B1 bootrom when the image needs the ROM, as a
Pico SDK build does) and then answers:

- ``send(data, at_ns, gap_ns)``: bytes into the link's RX, one every ``gap_ns`` (the baud's
  pace: the emulated FIFO holds 32 bytes and silently drops the rest, so bytes are never
  dropped into it all at once unless that is what is tested);
- ``run(until_ns, stop=...)``: emulated time advances until ``until_ns`` or the first event
  asked for (a TX line, a motor switched on or off, an LED's PWM level changed, an ADC
  conversion started, the watched bytes changed);
- ``adc(value)``: the 12-bit result of the ADC conversion the run stopped at (a sensor
  reading from the world, on the emulated clock);
- ``read(address, n)``: emulated memory, e.g. the DSM image at the ELF's ``dsm_image``.

When the firmware's watchdog fires, the bridge resets the chip as the RP2040 does: flash and
the watchdog's REASON and scratch registers survive, so the next boot can report the reset;
a "watchdog_reset" event says when.

The emulated clock is rp2040js's virtual one, so everything is deterministic. The Node
process is a child of this one: ``close()`` (or leaving the ``with`` block, or the
interpreter's exit) ends it, and it exits by itself when its stdin closes. An emulator that
exits, or that answers nothing and whose clock stands still for ``reply_s`` wall seconds (a
long run beats once a wall second with its emulated time, so a slow run is no hang), is
killed and named in a BridgeError: what it was asked, and where the emulated clock was.
"""

from __future__ import annotations

import atexit
import json
import os
import select
import shutil
import signal
import subprocess
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from elftools.common.exceptions import ELFError
from elftools.elf.elffile import ELFFile

from tinydsm.config import rp2040
from tinydsm.config.files import read_input
from tinydsm.model.errors import TinyDsmError

__all__ = ["Bridge", "BridgeError", "RunResult", "node_path", "rp2040js_path", "available", "why_unavailable",
           "load_bootrom", "flash_segments", "section_names", "symbol", "BRIDGE_JS", "BOOTROM_BYTES",
           "RP2040JS_VERSION", "REPLY_S"]

_HERE = Path(__file__).resolve().parent
#: The Node side.
BRIDGE_JS = _HERE / "bridge.mjs"
_ROOT = _HERE.parent.parent
#: The RP2040 B1 bootrom's size: 4,096 little-endian words.
BOOTROM_BYTES = 16 * 1024
#: The largest --bootrom file read: rp2040js's demo/bootrom.ts spells the 16 KiB in some 50 KB of text.
MAX_BOOTROM_FILE_BYTES = 1 << 20
#: Where every RP2040 bootrom holds its magic, "M", "u", 1 (the datasheet's "Bootrom Contents";
#: the byte after it is the ROM's version, 2 for B1): the SDK's ROM lookups start there.
BOOTROM_MAGIC_AT, BOOTROM_MAGIC = 0x10, b"Mu\x01"
#: Wall seconds the emulator may answer nothing with its clock standing still before it is
#: taken for hung (a run beats every wall second: bridge.mjs BEAT_MS).
REPLY_S = 60.0
#: The rp2040js version package.json pins (checked against the installed one).
RP2040JS_VERSION = json.loads((_ROOT / "package.json").read_text())["dependencies"]["rp2040js"] \
    if (_ROOT / "package.json").exists() else None


class BridgeError(TinyDsmError):
    """The emulator cannot be started or refused a request."""

    def __init__(self, key: str, value: object, problem: str) -> None:
        super().__init__(key, value, problem)


def node_path() -> str | None:
    """The ``node`` executable (``TINYDSM_NODE`` or PATH), None when absent."""
    return os.environ.get("TINYDSM_NODE") or shutil.which("node")


def rp2040js_path() -> Path | None:
    """The installed rp2040js package folder: ``TINYDSM_RP2040JS`` when set (another install of
    it), else node_modules/ at the project's root (``npm ci`` there, as scripts/setup does).
    None when absent."""
    env = os.environ.get("TINYDSM_RP2040JS")
    p = Path(env) if env else _ROOT / "node_modules" / "rp2040js"
    return p if (p / "package.json").exists() else None


def why_unavailable() -> str | None:
    """None when node and the rp2040js that package.json pins are both there, else what is
    missing or wrong (a sentence): a variable that names no node or no rp2040js is not
    passed over for the default, and another rp2040js version is not taken for it (its
    timing is part of every run: the same seed, the same trace)."""
    env = os.environ.get("TINYDSM_NODE")
    if env and not (os.path.isfile(env) and os.access(env, os.X_OK)):
        return f"TINYDSM_NODE = {env!r} is no executable file (it names the node that runs the emulated RP2040)"
    if node_path() is None:
        return "node is not installed (Node.js 18 or later runs the emulated RP2040)"
    path = rp2040js_path()
    if path is None:
        env = os.environ.get("TINYDSM_RP2040JS")
        return (f"TINYDSM_RP2040JS = {env!r} holds no package.json: it names the rp2040js package's folder" if env
                else "rp2040js is not installed: run npm ci at the project's root (scripts/setup does)")
    try:
        meta = json.loads((path / "package.json").read_text())
    except (OSError, ValueError) as exc:
        return f"{path / 'package.json'} cannot be read ({exc})"
    name, version = (meta.get("name"), meta.get("version")) if isinstance(meta, dict) else (None, None)
    if name != "rp2040js":
        return f"{path} is the package {name!r}, not rp2040js"
    if RP2040JS_VERSION is not None and version != RP2040JS_VERSION:
        return (f"{path} is rp2040js {version}; the loop runs on {RP2040JS_VERSION}, which package.json pins: "
                "run npm ci at the project's root")
    return None


def available() -> bool:
    return why_unavailable() is None


def load_bootrom(path: str | Path, key: str = "--bootrom") -> bytes:
    """The B1 bootrom from ``path``: the raw 16 KiB binary, or rp2040js's ``demo/bootrom.ts``
    (4,096 ``0x...`` words in a Uint32Array), with the ROM's magic at 0x10. Raises BridgeError
    naming ``key`` (the option, or RP2040_BOOTROM when the path came from it) and the file otherwise."""
    p = Path(path)
    # a regular file only, bounded: a FIFO or /dev/zero is refused, never waited on or read forever
    data = read_input(key, path, MAX_BOOTROM_FILE_BYTES, "the RP2040 bootrom", BridgeError)
    if len(data) != BOOTROM_BYTES and (p.suffix == ".ts" or data.lstrip().startswith((b"export", b"//", b"/*"))):
        import re

        words = [int(w, 16) for w in re.findall(rb"0x([0-9a-fA-F]{1,8})", data)]
        if len(words) != BOOTROM_BYTES // 4:
            raise BridgeError(key, str(p), f"holds {len(words):,} words, not the bootrom's {BOOTROM_BYTES // 4:,}")
        data = b"".join(w.to_bytes(4, "little") for w in words)
    if len(data) != BOOTROM_BYTES:
        raise BridgeError(key, str(p), f"is {len(data):,} bytes, not the RP2040 B1 bootrom's {BOOTROM_BYTES:,}")
    magic = data[BOOTROM_MAGIC_AT:BOOTROM_MAGIC_AT + len(BOOTROM_MAGIC)]
    if magic != BOOTROM_MAGIC:  # the firmware would fault at its first ROM call, blamed on it
        raise BridgeError(key, str(p), f"is no RP2040 bootrom: its bytes at 0x{BOOTROM_MAGIC_AT:x} are "
                                               f"{magic.hex(' ')}, not the ROM's magic 4d 75 01 ('Mu', 1)")
    return data


@contextmanager
def _elf_file(elf: str | Path) -> Iterator[ELFFile]:
    """``elf`` opened with pyelftools; BridgeError naming --firmware for a file that cannot be
    read or is no ELF (a user's ``--firmware`` may name anything)."""
    try:
        with open(elf, "rb") as fh:
            yield ELFFile(fh)
    except OSError as exc:
        raise BridgeError("--firmware", str(elf), f"cannot be read ({exc.strerror or exc})") from None
    except ELFError:
        raise BridgeError("--firmware", str(elf), "is not an ELF file (the build's *_firmware.elf)") from None


def flash_segments(elf: str | Path) -> list[tuple[int, bytes]]:
    """The ELF's loadable bytes that live in flash: (load address, data), by pyelftools."""
    with _elf_file(elf) as f:
        return [(seg["p_paddr"], seg.data()) for seg in f.iter_segments()
                if seg["p_type"] == "PT_LOAD" and seg["p_filesz"]
                and rp2040.FLASH_BASE <= seg["p_paddr"] < rp2040.FLASH_BASE + rp2040.FLASH_BYTES]


def section_names(elf: str | Path) -> set[str]:
    with _elf_file(elf) as f:
        return {sec.name for sec in f.iter_sections()}


def symbol(elf: str | Path, name: str) -> tuple[int, int] | None:
    """(address, size) of the data object ``name``, plain or in a (anonymous) namespace, or None."""
    with _elf_file(elf) as f:
        symtab = f.get_section_by_name(".symtab")
        if symtab is None:
            return None
        for s in symtab.iter_symbols():
            if s["st_info"]["type"] == "STT_OBJECT" and (s.name == name or s.name.endswith(f"{len(name)}{name}E")):
                return s["st_value"], s["st_size"]
    return None


@dataclass
class RunResult:
    """What one ``run`` did."""

    t_ns: int  #: the emulated clock at the stop
    stop: str  #: "until", "line", "motor", "led", "adc", "watch", "reset" (the watchdog's) or "break"
    events: list[dict] = field(default_factory=list)  #: time-stamped, in order
    tx: bytes = b""  #: what the firmware sent on the link's TX
    asleep_ns: int = 0  #: emulated time the core has slept in all, since the load
    rx_fed: int = 0  #: RX bytes that reached the FIFO, since the load
    rx_dropped: int = 0  #: RX bytes that found it full
    rx_pending: int = 0  #: RX bytes still queued
    watchdog_resets: int = 0  #: chip resets by the watchdog, since the load


_live: set[subprocess.Popen] = set()
#: Node's stderr is emptied past this (rp2040js's console.warn of each bad SIO access could fill
#: a disk in a runaway); only its last words, when it dies, are read.
_STDERR_KEPT = 1 << 20
_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In the child before exec: SIGKILL when the parent dies, however it dies (Linux)."""
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # not Linux: the stdin pipe's end still stops it between runs
        pass


@atexit.register
def _reap() -> None:
    for proc in list(_live):
        proc.kill()
        proc.wait()


class Bridge:
    """One emulated RP2040 running one ELF."""

    def __init__(self, elf: str | Path, *, motors: list[tuple[int, int]], uart: int = 0,
                 bootrom: bytes | None = None, entry: str = "boot2", watch: tuple[int, int, int] | None = None,
                 preload: tuple[tuple[int, bytes], ...] = (), leds: list[int] = (),
                 reply_s: float = REPLY_S) -> None:
        """``motors``: (PWM pin, direction pin) per motor; ``leds``: the PWM pin per LED
        (each level change an "led" event: level, top); ``entry``: "boot2" for an SDK build
        (needs ``bootrom``), "vectors" for a bare image with its vector table at the flash base;
        ``watch``: (word, address, bytes): every 32-bit store to ``word`` reports the bytes
        at ``address`` as a "watch" event (the frame parser's state at each good frame);
        ``preload``: (XIP address, bytes) written into the flash after the ELF's segments (a
        snapshot store: rp2040js drops the firmware's own flash writes, so a restore is shown
        by loading the store's bytes before the boot); ``reply_s``: how long (wall s) the
        emulator may say nothing with its clock standing still before it is taken for hung.

        Raises BridgeError when node or rp2040js is missing or the load fails."""
        why = why_unavailable()
        if why is not None:
            raise BridgeError("hil", "node", why)
        if entry == "boot2" and ".boot2" not in section_names(elf):  # it would fault at the flash base
            raise BridgeError("--firmware", str(elf), "has no .boot2 section: not a Pico SDK build (the bare test "
                                                      "firmware runs with --test-firmware)")
        flash = [[a, d.hex()] for a, d in [*flash_segments(elf), *preload]]  # a bad ELF: before Node starts
        env = {**os.environ, "TINYDSM_RP2040JS": str(rp2040js_path())}
        # Node's stderr kept aside (a file: a pipe no one reads could fill and stop it), so that
        # its last words go into the one line that says it died, not onto the user's terminal.
        self._stderr = tempfile.TemporaryFile()
        # In this process's group, so a Ctrl-C reaches Node too; and killed if this process dies.
        self._proc = subprocess.Popen([node_path(), str(BRIDGE_JS)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                      stderr=self._stderr, env=env, preexec_fn=_die_with_parent)
        _live.add(self._proc)
        self.elf = Path(elf)
        self.reply_s = reply_s
        self._pending = b""  # the emulator's output past the last whole line read
        self._t_ns = 0  # the emulated clock as last reported (a reply's or a beat's)
        loaded = self._request("load", flash=flash,
                               bootrom=bootrom.hex() if bootrom else None, entry=entry, uart=uart,
                               motors=[list(m) for m in motors], leds=list(leds), watch=list(watch) if watch else None)
        #: emulated ns per core cycle: rp2040js's virtual clock (8: 125 MHz), whatever clk_sys the firmware sets
        self.ns_per_cycle: int = loaded["ns_per_cycle"]

    def _request(self, op: str, **args) -> dict:
        proc = self._proc
        if proc.poll() is not None:
            self._gone(op)
        assert proc.stdin is not None
        try:
            proc.stdin.write(json.dumps({"op": op, **args}).encode() + b"\n")
            proc.stdin.flush()
        except OSError:  # the pipe's other end is gone: the emulator died
            self._gone(op)
        reply = self._reply(op)
        if not reply.pop("ok"):
            raise BridgeError("hil", op, reply["error"])
        if "t_ns" in reply:
            self._t_ns = reply["t_ns"]
        return reply

    def _reply(self, op: str) -> dict:
        """The reply to ``op``: the next line that is no beat. Kills the emulator and raises
        BridgeError when it exits first, or when for ``reply_s`` wall seconds it says
        nothing, or beats with its clock standing still."""
        assert self._proc.stdout is not None
        fd = self._proc.stdout.fileno()
        since = time.monotonic()  # when the emulator last showed progress
        while True:
            while b"\n" not in self._pending:
                left = since + self.reply_s - time.monotonic()
                if left <= 0 or not select.select([fd], [], [], left)[0]:
                    self._hung(op, time.monotonic() - since)
                chunk = os.read(fd, 1 << 16)
                if not chunk:
                    self._gone(op)
                self._pending += chunk
            line, _, self._pending = self._pending.partition(b"\n")
            try:
                message = json.loads(line)
            except ValueError:
                self._proc.kill()
                self.close()
                raise BridgeError("hil", "node", f"the emulator printed what is no reply {self._where(op)}: "
                                                 f"{line[:200].decode(errors='replace')!r}") from None
            if "beat" not in message:
                if os.fstat(self._stderr.fileno()).st_size > _STDERR_KEPT:  # a firmware's warnings, on and on
                    self._stderr.seek(0)  # the offset is Node's too: it writes from the start again
                    self._stderr.truncate()
                return message
            if message["beat"] != self._t_ns:  # a run going on: its clock moved
                self._t_ns, since = message["beat"], time.monotonic()

    def _where(self, op: str) -> str:
        return f"during its {op!r} request, at {self._t_ns / 1e9:.6f} s emulated"

    def _gone(self, op: str) -> None:
        code = self._proc.wait()
        how = (f"was killed by {signal.Signals(-code).name}" if code < 0 and -code in signal.valid_signals()
               else f"exited with status {code}")
        said = self._last_words()
        self.close()
        raise BridgeError("hil", "node", f"the emulator (rp2040js in node) {how} {self._where(op)}"
                                         + (f"; node said: {said}" if said else ""))

    def _last_words(self) -> str:
        """The line of Node's stderr that names its uncaught exception ("TypeError: ..."), else
        its last line; "" when it said nothing."""
        import re

        self._stderr.seek(0)
        lines = [line.strip() for line in self._stderr.read()[-8192:].decode(errors="replace").splitlines()]
        lines = [line for line in lines if line]
        return next((line for line in lines if re.match(r"[A-Z]\w*Error\b", line)), lines[-1] if lines else "")

    def _hung(self, op: str, waited: float) -> None:
        self._proc.kill()
        self.close()
        raise BridgeError("hil", "node", f"the emulator (rp2040js in node) answered nothing and its clock stood "
                                         f"still for {waited:.0f} s of wall time {self._where(op)}: it was killed")

    def send(self, data: bytes, *, at_ns: int | None = None, gap_ns: int) -> tuple[int, int]:
        """Queue ``data`` for the link's RX: the first byte at ``at_ns`` (or right after the
        bytes already queued, or now, whichever is latest), then one every ``gap_ns``.
        Returns the emulated times of the first and the last byte."""
        r = self._request("send", data=data.hex(), at_ns=at_ns, gap_ns=gap_ns)
        return r["start_ns"], r["end_ns"]

    def run(self, until_ns: int, stop: tuple[str, ...] = ()) -> RunResult:
        r = self._request("run", until_ns=int(until_ns), stop=list(stop))
        return RunResult(t_ns=r["t_ns"], stop=r["stop"], events=r["events"], tx=bytes.fromhex(r["tx"]),
                         asleep_ns=r["asleep_ns"], rx_fed=r["rx_fed"], rx_dropped=r["rx_dropped"],
                         rx_pending=r["rx_pending"], watchdog_resets=r["watchdog_resets"])

    def adc(self, value: int) -> None:
        """The result (12 bits) of the ADC conversion the last run stopped at ("adc")."""
        self._request("adc", value=int(value))

    def read(self, address: int, length: int) -> bytes:
        return bytes.fromhex(self._request("read", address=address, length=length)["data"])

    def time_ns(self) -> int:
        return self._request("time")["t_ns"]

    @property
    def process(self) -> subprocess.Popen:
        """The Node process running the emulator (its stdout outlives ``close``: Board collects it)."""
        return self._proc

    def close(self) -> None:
        proc = self._proc
        if proc.poll() is None:
            try:
                assert proc.stdin is not None
                proc.stdin.close()  # the bridge exits when its input ends
                proc.wait(timeout=2)
            except (OSError, subprocess.TimeoutExpired):
                proc.kill()
                proc.wait()
        for pipe in (proc.stdin, proc.stdout):
            if pipe is not None and not pipe.closed:
                try:
                    pipe.close()
                except OSError:  # a request left unsent to an emulator that died
                    pass
        self._stderr.close()
        _live.discard(proc)

    def __enter__(self) -> "Bridge":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
