"""``sim`` on an emulated board's clock: the host's end of its side channel (tinydsm/hil/board.py).

A firmware in rp2040js has a clock of its own, slower or faster than the wall's. With
``tinydsm link --source sim --emulator SOCKET`` the link runs on that clock: it asks the
board to run up to the next moment it has something to do (a frame due, the world at rest)
or to the firmware's next line, motor edge, LED level or ADC conversion, and sends its frames
at exact emulated times and answers each conversion with the world's reading of that moment.
The source is the HIL's camera (``tinydsm.sim.camera.SimCamera``: the same world, the same
frames at the same rate, the world moved by what the pins drove, ``Driven``), so the link's
trace is ``tinydsm hil``'s of the same seed (docs/link.md, "Against the real firmware").
Every byte of the link still crosses the serial port; only the time and the pins come over
the side channel, as a robot's motors would feel them.
"""

from __future__ import annotations

import json
import socket

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.model.params import RobotConfig
from tinydsm.model.errors import UsageError
from .sources import PoseSource

__all__ = ["BoardClock", "EmulatedSim", "BoardClockError"]


class BoardClockError(UsageError):
    """The emulated board refused a request or went away."""


class BoardClock:
    """The side channel of an emulated board: ``run`` it, see its time and its pins."""

    def __init__(self, path: str, timeout_s: float = 120.0) -> None:
        self.path = path
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.settimeout(timeout_s)
        try:
            self._sock.connect(path)
        except OSError as exc:
            self._sock.close()
            raise UsageError("--emulator", path, f"is no emulated board's side channel ({exc.strerror or exc}): "
                                                 "start the board first (tinydsm/hil/board.py)") from None
        self._fh = self._sock.makefile("rw", encoding="ascii", newline="\n")
        hello = self._request({"op": "hello"})
        self.byte_ns: int = hello["byte_ns"]  #: one byte on the link, the pace of the frames' bytes
        self.store: bool = hello["store"]  #: a store line follows the boot line

    def run(self, until_ns: int, written: int) -> dict:
        """Run the board until ``until_ns``, its next line or motor edge, once it has the
        first ``written`` bytes the host wrote to the port; its reply (t_ns, stop, tx, events)."""
        return self._request({"op": "run", "until_ns": int(until_ns), "written": written})

    def adc(self, value: int) -> None:
        """The 12-bit result of the ADC conversion the last run stopped at."""
        self._request({"op": "adc", "value": int(value)})

    def _request(self, req: dict) -> dict:
        try:
            self._fh.write(json.dumps(req) + "\n")
            self._fh.flush()
            line = self._fh.readline()
        except OSError as exc:
            raise BoardClockError("--emulator", self.path, f"the board went away ({exc.strerror or exc})") from None
        if not line:
            raise BoardClockError("--emulator", self.path, "the board closed its side channel")
        reply = json.loads(line)
        if not reply.pop("ok"):
            raise BoardClockError("--emulator", self.path, f"the board refused {req['op']!r}: {reply['error']}")
        return reply

    def close(self) -> None:
        try:
            self._fh.close()
        finally:
            self._sock.close()


class EmulatedSim(PoseSource):
    """The HIL's camera and world on the board's clock (``LinkSession`` paces it)."""

    name = "sim"

    def __init__(self, robot: RobotConfig, experiment: ExperimentConfig, rate_hz: int, board: BoardClock) -> None:
        from tinydsm.sim.camera import SimCamera

        self.camera = SimCamera(robot, experiment, rate_hz)
        self.experiment = experiment
        self.board = board
        self.now_ns = 0  #: the board's clock at its last stop

    def readings(self):
        """None: the session takes each frame from the camera when it is due (SimCamera.due)."""
        return iter(())

    def clock_ms(self) -> int:
        return self.now_ns // 1_000_000

    def end_step(self, now_ms: int) -> list[str]:
        return self.camera.between_steps(now_ms)

    def true_pose(self) -> list[float]:
        return list(self.camera.world.true_pose())

    def payload_g(self) -> float:
        return self.camera.world.payload_g

    def close(self) -> None:
        self.board.close()
