"""An emulated board behind a pseudo-terminal, on a clock the host drives: the board that
``tinydsm link --emulator`` links to.

``EmulatedBoard(elf, robot, bootrom)`` runs a firmware in rp2040js (bridge.py) with its link
UART on a pseudo-terminal (``path``: what ``--port`` opens, every byte of the link crosses
it) and a side channel on a Unix socket (``socket_path``: what ``--emulator`` opens), one
JSON object a line each way. The emulated clock stands still until the host asks:

    {"op": "hello"} -> {"ok": true, "byte_ns": G, "store": S}
    {"op": "run", "until_ns": U, "written": W}
    -> {"ok": true, "t_ns": T, "stop": "until" | "line" | "motor" | "led" | "adc" | ..., "tx": N, "events": [...],
        "cause": C}
    {"op": "adc", "value": V} -> {"ok": true}

``hello`` says how long a byte takes on the link (10 bits at its baud) and whether the firmware prints its flash store's line after
its boot line (an SDK build does; the bare test firmware, ``entry="vectors"``, has no store),
so the host starts the first step where ``tinydsm hil`` does.

First the board takes from the pty the host's bytes up to the W-th it ever wrote there (the
frames it wrote before asking: a pty may hand them over late, the count makes it exact) and
queues them for the UART's RX from the current emulated time at the baud's pace, as ``tinydsm
hil`` feeds its frames. Then it runs until U, a TX line or a motor switched on or off,
writes the firmware's TX (N bytes) to the pty, and replies with the emulated time and the
motors' and LEDs' events (bridge.mjs: level, period, direction pin, on-time), and for a run
the core stopped at ("break" or "fault") what stopped it in words (lockstep.stop_cause; else null). A run that stops
at an ADC conversion (an "adc" event, its channel) waits for the host's ``adc`` request, the
reading's 12-bit counts, before the firmware goes on. So the host sends each
frame at an exact emulated time and sees the pins a simulated robot's motors would feel,
as ``tinydsm hil`` does, and the run is deterministic however loaded the machine is.

The board serves one host connection; ``close()`` (or the ``with`` block's end) stops it.
"""

from __future__ import annotations

import json
import os
import select
import socket
import tempfile
import threading
from pathlib import Path

from .bridge import Bridge, BridgeError
from .lockstep import byte_ns, stop_cause

__all__ = ["EmulatedBoard", "STOPS", "link_command"]

#: What a run stops at, besides its end: what the host needs to pace the camera.
STOPS = ("line", "motor", "led", "adc")
_EVENTS = ("motor_on", "motor_off", "led", "adc", "watchdog_reset", "break", "warning")
#: How long the host's bytes may take to cross the pty (wall s) before the board gives up.
_PTY_S = 10.0


class EmulatedBoard:
    """One firmware in rp2040js, its link on a pty, its clock on a socket."""

    def __init__(self, elf: str | Path, robot, bootrom: bytes | None, *, entry: str = "boot2") -> None:
        pins = robot.pins
        self.bridge = Bridge(elf, motors=[(m.pwm, m.dir) for _, m in pins.motors], uart=pins.uart,
                             bootrom=bootrom, entry=entry, leds=[p for _, p in getattr(pins, "leds", ())])
        self.gap_ns = byte_ns(pins.baud)
        self.store = entry == "boot2"  #: the firmware prints a store line (Hil.start's rule)
        self.master, slave = os.openpty()
        self.path = os.ttyname(slave)
        os.close(slave)
        self._dir = tempfile.TemporaryDirectory(prefix="tinydsm-board-")
        self.socket_path = str(Path(self._dir.name) / "clock")
        self._server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._server.bind(self.socket_path)
        self._server.listen(1)
        self.received = 0  #: host bytes taken from the pty
        self.runs = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="tinydsm-board", daemon=True)

    def __enter__(self) -> "EmulatedBoard":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._stop.set()
        try:
            self._server.close()
        except OSError:
            pass
        if self._thread.is_alive():
            self._thread.join(10)
        self.bridge.close()
        proc = self.bridge.process  # Bridge.close leaves the Node process's stdout to the collector
        if proc.stdout is not None and not proc.stdout.closed:
            proc.stdout.close()
        try:
            os.close(self.master)
        except OSError:
            pass
        self._dir.cleanup()

    # -- the side channel -------------------------------------------------------------------

    def _serve(self) -> None:
        try:
            conn, _ = self._server.accept()
        except OSError:  # closed before a host came
            return
        with conn, conn.makefile("rw", encoding="ascii", newline="\n") as fh:
            for line in fh:
                if self._stop.is_set():
                    return
                try:
                    reply = {"ok": True, **self._handle(json.loads(line))}
                except (BridgeError, ValueError, KeyError, OSError) as exc:
                    reply = {"ok": False, "error": str(exc)}
                fh.write(json.dumps(reply) + "\n")
                fh.flush()

    def _handle(self, req: dict) -> dict:
        if req.get("op") == "hello":
            return {"byte_ns": self.gap_ns, "store": self.store}
        if req.get("op") == "adc":
            self.bridge.adc(int(req["value"]))
            return {}
        if req.get("op") != "run":
            raise ValueError(f"unknown op {req.get('op')!r}")
        self._take(int(req["written"]))
        r = self.bridge.run(int(req["until_ns"]), STOPS)
        self.runs += 1
        data = r.tx
        while data:
            data = data[os.write(self.master, data):]
        return {"t_ns": r.t_ns, "stop": r.stop, "tx": len(r.tx),
                "events": [e for e in r.events if e["type"] in _EVENTS],
                "cause": stop_cause(r.events) if r.stop in ("break", "fault") else None}

    def _take(self, written: int) -> None:
        """The host's bytes up to the ``written``-th into the RX queue, at the baud's pace."""
        while self.received < written:
            if not select.select([self.master], [], [], _PTY_S)[0]:
                raise ValueError(f"the host wrote {written} bytes, {self.received} crossed the pty in {_PTY_S:g} s")
            data = os.read(self.master, written - self.received)
            self.bridge.send(data, gap_ns=self.gap_ns)
            self.received += len(data)


def link_command(config: str | None, port: str, socket_path: str, seed: int) -> str:
    """The ``tinydsm link`` command that links to a board, quoted for a shell (a config's
    path may hold spaces): what ``main`` prints for the user to copy."""
    import shlex

    words = ["tinydsm", "link", *(["--config", config] if config else []), "--port", port,
             "--emulator", socket_path, "--source", "sim", "--seed", str(seed)]
    return shlex.join(words)


def main(argv: list[str] | None = None) -> int:
    """``python -m tinydsm.hil.board``: the config's SDK firmware (built and cached, as
    ``tinydsm hil`` builds it) on an emulated board, until the host hangs up. Prints the
    ``tinydsm link`` command that links to it."""
    import argparse
    import sys

    from tinydsm.config.experiment import load_experiment
    from tinydsm.config.robot import load_robot
    from tinydsm.model.errors import TinyDsmError

    from .bridge import load_bootrom
    from tinydsm.toolchain.sdk_build import build

    p = argparse.ArgumentParser(prog="python -m tinydsm.hil.board", description=main.__doc__)
    p.add_argument("--config", metavar="F", help="robot config (default: the built-in millirobot)")
    p.add_argument("--seed", type=int, default=1, metavar="N", help="the firmware's seed (default 1)")
    p.add_argument("--firmware", metavar="ELF", help="a built SDK firmware (default: build the config's)")
    p.add_argument("--bootrom", metavar="F", help="the RP2040 B1 bootrom (default: RP2040_BOOTROM)")
    args = p.parse_args(argv)
    try:
        robot = load_robot(args.config)
        load_experiment(None, seed=args.seed)  # the seed's checks (a uint64), as tinydsm link makes them
        if args.firmware == "":  # refused, as tinydsm hil refuses it, not taken for none (a build)
            raise BridgeError("--firmware", args.firmware, "must name a firmware ELF")
        # an empty --bootrom is refused by load_bootrom, not taken for none; an empty variable is unset
        rom = args.bootrom if args.bootrom is not None else os.environ.get("RP2040_BOOTROM") or None
        if rom is None:
            raise BridgeError("--bootrom", None, "the SDK firmware needs the RP2040 B1 bootrom: give --bootrom F or "
                                                 "set RP2040_BOOTROM")
        bootrom = load_bootrom(rom, "--bootrom" if args.bootrom is not None else "RP2040_BOOTROM")
        elf = build(robot, args.seed) if args.firmware is None else args.firmware
        with EmulatedBoard(elf, robot, bootrom) as board:
            print(link_command(args.config, board.path, board.socket_path, args.seed), flush=True)
            while board._thread.is_alive():  # until the host hangs up (or Ctrl-C)
                board._thread.join(0.5)
    except TinyDsmError as exc:
        print(f"python -m tinydsm.hil.board: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
