"""The firmware in the loop: the emulated RP2040, the world and the model, step for step.

``Hil(robot, experiment, elf, ...)`` runs a firmware ELF (the Pico SDK build of ``tinydsm
generate``, or the bare test firmware) in rp2040js (bridge.py) against the pymunk world
(camera.py), on the emulated clock:

- **Poses in.** While the robot rests the camera sends a frame every ``1 / rate_hz``, each
  byte fed into the link UART's RX at the baud's pace (10 bits a byte), through the faults of
  ``faults.py`` when asked. Each frame the firmware's parser accepts is reported as it is
  accepted (a store to its ``frames_ok``), with the parser's bytes: the packet the DSM got.
  The firmware's ``pose`` line, the seq of the frame each read took (what ``tinydsm link``
  goes by), must name that packet.
- **Scalars in.** Each ADC conversion the firmware starts stops the emulator; the light world
  answers it with its reading for the sensor on that channel (GPIO - 26), at that emulated
  time, its LEDs lit as their pins show them, and the conversion completes 2 us later. The
  firmware's ``scalar`` line (the packet read_scalar returned) must carry that value; its
  packet is what the model is fed.
- **Motors and LEDs out.** The firmware's ``act`` line announces an action, one command per
  actuator; the bridge measures what the pins then do: each motor's PWM level and period, its
  direction pin and its on-time from the edges, and each LED's level and period whenever it
  changes (the latch, held until the next command). The motors' motion, as measured, moves the
  world (World.drive), which says when the robot rests again and the next frame may go out.
- **Compared.** At the firmware's ``step`` (or ``timeout``) line the model is fed the packets
  the firmware accepted (ReplayIO), and so are the host C++ build and the unicorn Cortex-M0+
  image when asked (``sides``). Then the whole DSM image, read from emulated SRAM at the ELF's
  ``dsm_image``, must equal the model's byte for byte; the selected skill and f must equal
  the line's; each action's commands the ``act`` line's, each duty level
  ``duty_level(value, top)`` (an LED's 0 at a duty <= 0), and the pins what they drove: a
  motor that level for its tau, an LED that level when the action ends. The first difference stops the
  run as a verify.Divergence.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from tinydsm.config import rp2040
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.experiments.replay import ReplayError, ReplayIO
from tinydsm.model.agent import Agent, StepResult, memory_map
from tinydsm.model.params import RobotConfig
from tinydsm.model.sas import Command, PosePacket, ScalarPacket
from tinydsm.plan.report import budget_report
from tinydsm.protocol.frame import FRAME_CODED, FRAME_STATE, FRAME_STATE_BYTES, cobs_decode
from tinydsm.protocol.log import STORE_LINES, LogLine, LogLineError, boot_line, parse_line
from tinydsm.protocol.pwm import duty_level, led_level
from tinydsm.sim.camera import DEFAULT_RATE_HZ, HUNG_NS, Driven, SimCamera
from tinydsm.toolchain.verify import Divergence, image_divergence

from .bridge import Bridge, BridgeError, symbol
from .faults import LinkFaults

__all__ = ["Hil", "HilStep", "HilError", "FIRMWARE", "byte_ns", "stop_cause"]

#: The side a divergence of the firmware names.
FIRMWARE = "firmware"
_OFFSETS = {name.split("[")[0]: off for name, _, off in FRAME_STATE}


class HilError(BridgeError):
    """The firmware cannot be run: a missing symbol, a firmware of another config, a hang."""


def stop_cause(events: list[dict]) -> str:
    """What stopped a run at a "break" or "fault", in words: rp2040js's first warning (an access
    to no memory, often the cause), how many there were, and what stopped the core (an
    instruction rp2040js does not implement, or a BKPT or UDF)."""
    warnings = [e["text"] for e in events if e["type"] == "warning"]
    said = []
    if warnings:
        said.append(warnings[0] + (f" (the first of {len(warnings)} warnings)" if len(warnings) > 1 else ""))
    fatal = next((w for w in warnings if "not implemented" in w), None)
    if fatal is not None and fatal != warnings[0]:
        said.append(fatal)
    said += [f"a BKPT or UDF instruction (code {e['code']}) at pc 0x{e['pc']:08x}" for e in events
             if e["type"] == "break"][:1]
    return ", then ".join(said) or "rp2040js said no cause"


def byte_ns(baud: int) -> int:
    """One byte on the link: start, 8 data and stop bits."""
    return 10 * 1_000_000_000 // baud


@dataclass
class HilStep:
    """One firmware step, compared."""

    result: StepResult | None  #: the model's (None for a step the link's timeout ended)
    line: LogLine  #: the firmware's step or timeout line
    t0_ns: int
    t_end_ns: int
    awake_ns: int  #: emulated time the core ran (did not sleep) during the step
    accepted: list[PosePacket]
    events: list[str] = field(default_factory=list)
    motions: list[dict] = field(default_factory=list)  #: each action's pins as measured
    scalars: list[ScalarPacket] = field(default_factory=list)  #: the packets the step's ADC reads took


class Hil:
    """One firmware, its world and the model (and the other sides), ready to step."""

    def __init__(self, robot: RobotConfig, experiment: ExperimentConfig, elf: str | Path, *,
                 bootrom: bytes | None = None, entry: str = "boot2", faults: LinkFaults | None = None,
                 rate_hz: int = DEFAULT_RATE_HZ, sides: tuple[str, ...] = (), restore: bytes | None = None) -> None:
        """``sides``: "C++" and/or "Cortex-M0+" (tinydsm.toolchain.verify.HOST, TARGET) to compare too.
        ``restore``: an image to boot from: written as a snapshot into a blank store
        (tinydsm.model.persist), whose bytes are pre-loaded into the emulated flash; the model is
        the agent the same store boots, and the firmware's store line must be the model's.
        Raises HilError for an ELF without ``dsm_image`` or ``link_frames`` or with an image
        of another size, BridgeError when the emulator cannot start."""
        self.robot, self.experiment = robot, experiment
        self.elf = Path(elf)
        self.image_bytes = budget_report(memory_map(robot)).total_bytes
        image = symbol(elf, "dsm_image")
        frames = symbol(elf, "link_frames")
        for name, sym in (("dsm_image", image), ("link_frames", frames)):
            if sym is None:
                raise HilError("--firmware", str(elf), f"has no {name} symbol: not a tinydsm firmware")
        assert image is not None and frames is not None
        if image[1] != self.image_bytes:
            raise HilError("--firmware", str(elf), f"has a {image[1]:,}-byte dsm_image; robot {robot.name}'s is "
                                                   f"{self.image_bytes:,} B: a firmware of another config")
        if frames[1] != FRAME_STATE_BYTES:
            raise HilError("--firmware", str(elf), f"has a {frames[1]}-byte link_frames, not {FRAME_STATE_BYTES}")
        self._image_at, self._frames_at = image[0], frames[0]
        self.entry = entry
        pins = robot.pins
        if restore is not None and sides:
            raise HilError("--sides", list(sides), "compares fresh agents: not with a restored snapshot")
        store, self.agent = _store(robot, experiment.seed, restore)
        self.store_want = boot_line(store.boot())  # what the firmware's store must say at boot
        geo = store.geo
        preload = ((rp2040.FLASH_BASE + geo.offset, store.flash.read(geo.offset, geo.store_bytes)),) if restore else ()
        from tinydsm.codegen.pico import firmware_routes

        routes = firmware_routes(robot)
        #: the [sas] actuator index of the bridge's motor 0, 1, ... and of its LED 0, 1, ...
        self._motors = tuple(i for i, (_, _, d, _) in enumerate(routes.actuators) if d == "motor")
        self._leds = tuple(i for i, (_, _, d, _) in enumerate(routes.actuators) if d == "led")
        self._drivers = [d for _, _, d, _ in routes.actuators]
        self.bridge = Bridge(elf, motors=[(m.pwm, m.dir) for _, m in routes.motors], uart=pins.uart, bootrom=bootrom,
                             entry=entry, watch=(frames[0] + _OFFSETS["frames_ok"], frames[0], FRAME_STATE_BYTES),
                             preload=preload, leds=[p for _, p in routes.leds])
        self.gap_ns = byte_ns(pins.baud)
        self.camera = SimCamera(robot, experiment, rate_hz)
        self.faults = faults or LinkFaults()
        self.others = _other_sides(robot, experiment.seed, sides)
        self.now_ns = 0
        self.pwm_top = 0
        self.boot: LogLine | None = None
        self.store_line: LogLine | None = None  #: the firmware's "restored ..." or "clean start: ..."
        self.budget_text = ""
        self.counts = {"frames_sent": 0, "frames_accepted": 0, "corrupt_accepted": 0, "timeouts": 0,
                       "rx_dropped": 0, "reversed_tails": 0,
                       "watchdog_resets": 0, "adc_reads": 0}
        self._lines: list[LogLine] = []
        self._partial = b""
        self._asleep_ns = 0
        self._frames_ok = 0
        self.divergence: Divergence | None = None
        #: the first frame the parser accepted that the camera did not send: (step, that packet,
        #: the camera's packet of its seq, None when it sent none); the CLI fails the run on it
        self.first_corrupt: tuple[int, PosePacket, PosePacket | None] | None = None

    # -- the emulator -----------------------------------------------------------------------

    def _run(self, until_ns: int, stop: tuple[str, ...]) -> list[dict]:
        r = self.bridge.run(until_ns, stop)
        self.now_ns, self._asleep_ns = r.t_ns, r.asleep_ns
        self.counts["rx_dropped"] = r.rx_dropped
        self.counts["watchdog_resets"] = r.watchdog_resets
        if r.stop in ("break", "fault"):
            raise HilError("--firmware", str(self.elf), f"stopped at {r.t_ns / 1e9:.6f} s emulated: "
                                                        f"{stop_cause(r.events)}")
        events = list(r.events)
        if r.tx:
            data = self._partial + r.tx
            *lines, self._partial = data.split(b"\n")
            t = r.t_ns
            for raw in lines:
                events.append({"type": "line", "t_ns": t, "text": raw.decode(errors="replace")})
        return sorted(events, key=lambda e: e["t_ns"]) if len(events) > 1 else events

    def _line(self, text: str) -> LogLine | None:
        try:
            return parse_line(text)
        except LogLineError as exc:
            raise HilError("--firmware", str(self.elf), f"printed a malformed line: {exc}") from None

    def start(self) -> None:
        """Boot the firmware up to its boot line; checks the budget line against the config's."""
        from tinydsm.codegen.pico import budget_line

        want = budget_line(self.robot)
        deadline = 2_000_000_000
        while self.boot is None or (self.store_line is None and self.entry == "boot2"):
            if self.now_ns >= deadline:
                raise HilError("--firmware", str(self.elf), "printed no budget and boot line within 2 s emulated "
                                                            "(is its [firmware] log the link?)")
            for ev in self._run(deadline, ("line",)):
                if ev["type"] != "line":
                    continue
                line = self._line(ev["text"])
                if line is None:
                    continue
                if line.tag == "tinydsm":
                    if line.text != want:
                        raise HilError("--firmware", str(self.elf), f"is a firmware of another config: its budget "
                                                                    f"line is {line.text!r}, this config's {want!r}")
                    self.budget_text = line.text
                elif line.tag == "boot":
                    self.boot = line
                    self.pwm_top = line["pwm_top"]
                elif line.tag in STORE_LINES:
                    self.store_line = line
        if not self.budget_text:
            raise HilError("--firmware", str(self.elf), "printed no budget line before its boot line")
        if self.store_line is not None:
            said = f"{self.store_line.tag}: {self.store_line.text}"
            text = (f"restored generation {self.store_line['generation']} from slot {self.store_line.text}"
                    if self.store_line.tag == "restored" else f"clean start: {self.store_line.text}")
            if text != self.store_want:
                raise HilError("--firmware", str(self.elf), f"booted its store to {text!r}; the model's store "
                                                            f"says {self.store_want!r} ({said})")
        if self.store_line is None:  # the bare test firmware: its dsm_init comes after its boot line
            return
        # the images before the first step (the store's boot: dsm_init's, or the restored one), as
        # verify's step -1; the firmware's seed is built in, and another one's shows in its random state
        d = self._compare_image(-1)
        if d is not None and d.side == FIRMWARE and d.where is not None and d.where.field.startswith("rng"):
            raise HilError("--firmware", str(self.elf), f"is built with another seed: its image after boot holds "
                                                        f"another random state than seed {self.experiment.seed}'s "
                                                        f"({d.where.tag}.{d.where.field}: Python {d.python}, firmware "
                                                        f"{d.native}); give the --seed it was built with")
        self.divergence = d

    # -- the camera -------------------------------------------------------------------------

    def _maybe_send(self, moving: bool) -> None:
        """The next frame, when the robot rests and the previous one is out (SimCamera.due)."""
        t = self.now_ns
        if not self.camera.due(t, moving):
            return
        burst = self.faults.burst(t / 1e9)
        if burst is not None:
            self.bridge.send(burst, at_ns=t, gap_ns=0)  # unpaced: the FIFO overruns
        packet, frame = self.camera.frame(t)
        self.counts["frames_sent"] += 1
        if self.faults.silent(t / 1e9):
            self.faults.counts["silenced"] += 1
            return
        data = self.faults.corrupt(frame)
        if data:
            _, last = self.bridge.send(data, at_ns=t, gap_ns=self.gap_ns)
            self.camera.on_air(last + self.gap_ns)

    def _accepted(self, state_hex: str) -> PosePacket:
        state = bytes.fromhex(state_hex)
        start = _OFFSETS["coded"]
        decoded = cobs_decode(state[start:start + FRAME_CODED])  # the frame the parser just took
        if decoded is None:
            raise HilError("--firmware", str(self.elf), f"accepted a frame that is no COBS: {state_hex}")
        p = PosePacket(*struct.unpack_from("<iiiI", decoded))
        self.counts["frames_accepted"] += 1
        sent = self.camera.sent.get(p.seq)
        if sent != p:  # the model is fed it too, so the images agree: only this count sees it
            self.counts["corrupt_accepted"] += 1
            if self.first_corrupt is None:
                self.first_corrupt = (self.agent.step_count, p, sent)
        return p

    # -- one step ---------------------------------------------------------------------------

    def step(self) -> HilStep:
        """Run the firmware to its next step or timeout line, moving the world with it, then
        compare. Raises HilError when the firmware hangs or stops."""
        t0, asleep0 = self.now_ns, self._asleep_ns
        accepted: list[PosePacket] = []
        served: list[tuple[int, int]] = []  #: (sensor, value) per ADC read the world answered
        scalars: list[ScalarPacket] = []
        actions: list[Driven] = []
        current: Driven | None = None
        end: LogLine | None = None
        reads = 0  #: pose lines so far
        last_progress = self.now_ns
        while end is None:
            moving = current is not None
            self._maybe_send(moving)
            horizon = self.now_ns + HUNG_NS if moving else self.camera.horizon(self.now_ns)
            for ev in self._run(min(horizon, last_progress + HUNG_NS),
                                ("line", "motor", "watch", "led", "adc", "reset")):
                kind = ev["type"]
                if kind == "watchdog_reset":  # the chip boots afresh: every step after would differ, unexplained
                    raise HilError("--firmware", str(self.elf), f"was reset by its watchdog at {ev['t_ns'] / 1e9:.3f} s "
                                                                f"emulated, in step {self.agent.step_count}: it stopped "
                                                                f"feeding it for [firmware] watchdog_ms = "
                                                                f"{self.robot.firmware.watchdog_ms:,} ms (a hang)")
                if kind == "adc":
                    served.append(self._answer(ev))
                elif kind == "led":
                    self.camera.led(ev)
                elif kind == "watch":
                    ok = int.from_bytes(bytes.fromhex(ev["data"])[:4], "little")  # frames_ok at offset 0
                    if ok > self._frames_ok:  # a good frame (not the parser's initialisation)
                        accepted.append(self._accepted(ev["data"]))
                        last_progress = ev["t_ns"]
                    self._frames_ok = ok
                elif kind in ("motor_on", "motor_off") and current is not None:
                    current.record(ev)
                elif kind == "line":
                    line = self._line(ev["text"])
                    last_progress = ev["t_ns"]
                    if line is None:
                        continue
                    if line.tag == "pose":  # the read's frame, as the firmware reports it to a host
                        self._check_pose(line, accepted, reads)
                        reads += 1
                    elif line.tag == "scalar":  # the packet an ADC read gave the DSM
                        scalars.append(self._check_scalar(line, served, len(scalars)))
                    elif line.tag == "act":
                        if actions:
                            actions[-1].leds_end = dict(self.camera.leds_shown)
                        current = Driven(line, ev["t_ns"], self._motors)
                        actions.append(current)
                    elif line.tag in ("step", "timeout"):
                        if actions:
                            actions[-1].leds_end = dict(self.camera.leds_shown)
                        end = line
                    elif line.tag == "error":
                        raise HilError("--firmware", str(self.elf), f"halted: {ev['text']}")
                if current is not None and current.done:
                    self.camera.move(current.motion())
                    current = None
            if self.now_ns - last_progress >= HUNG_NS:
                raise HilError("--firmware", str(self.elf), f"said nothing for {HUNG_NS // 10**9} s emulated "
                                                            f"at {self.now_ns / 1e9:.3f} s")
        if len(scalars) != len(served):
            raise HilError("--firmware", str(self.elf), f"answered {len(served)} ADC reads in step "
                                                        f"{self.agent.step_count}; it printed {len(scalars)} scalar lines")
        step = HilStep(None, end, t0, self.now_ns, (self.now_ns - t0) - (self._asleep_ns - asleep0), accepted,
                       motions=[self._measured(a) for a in actions], scalars=scalars)
        self._compare(step, actions)
        step.events.extend(self.camera.between_steps(self.now_ns // 1_000_000))
        return step

    def _check_pose(self, line: LogLine, accepted: list[PosePacket], k: int) -> None:
        """The k-th pose line names the k-th frame the parser accepted: what a host's link sees.
        (Its step is not compared: after a restore the firmware's lines before the first step
        line count from 0, its act lines' too.)"""
        took = accepted[k].seq if k < len(accepted) else None
        if line["seq"] != took:
            raise HilError("--firmware", str(self.elf), f"reported read {k} of step {self.agent.step_count} as seq "
                                                        f"{line['seq']}; its parser accepted "
                                                        f"{'no frame' if took is None else f'seq {took}'}")

    def _answer(self, ev: dict) -> tuple[int, int]:
        """An ADC conversion: the world's reading of the sensor on its channel, now, with the
        LEDs as their pins show them; the bridge completes the conversion with its counts."""
        try:
            p = self.camera.adc(ev)
        except KeyError:
            raise HilError("--firmware", str(self.elf), f"read ADC input {ev['channel']}, which no sensor of robot "
                                                        f"{self.robot.name} is on") from None
        self.bridge.adc(p.value >> 16)
        self.counts["adc_reads"] += 1
        return self.camera.adc_sensor[ev["channel"]], p.value

    def _check_scalar(self, line: LogLine, served: list[tuple[int, int]], k: int) -> ScalarPacket:
        """The k-th scalar line names the k-th reading the world gave the ADC; its packet."""
        got = served[k] if k < len(served) else None
        if got != (line["sensor"], line["value"]):
            raise HilError("--firmware", str(self.elf), f"reported scalar read {k} of step {self.agent.step_count} "
                                                        f"as sensor {line['sensor']} value {line['value']}; the world "
                                                        f"answered {'no read' if got is None else got}")
        return ScalarPacket(line["value"], line["seq"])

    def _measured(self, a: Driven) -> dict:
        """An action's pins as measured: each motor's (by its [sas] index) and each LED's at its end."""
        out = {str(self._motors[k]): {"level": a.on[k]["level"], "top": a.on[k]["top"] + 1, "dir": a.on[k]["dir"],
                                      "on_ns": a.off[k]["on_ns"] if k in a.off else None} for k in sorted(a.on)}
        out |= {str(self._leds[k]): {"level": level, "top": top} for k, (level, top) in sorted(a.leds_end.items())}
        return out

    # -- the comparison ---------------------------------------------------------------------

    def _compare_image(self, t: int) -> Divergence | None:
        image = self.bridge.read(self._image_at, self.image_bytes)
        d = image_divergence(t, self.agent, image, FIRMWARE)
        if d is None:
            for side, other in self.others:
                d = image_divergence(t, self.agent, other.image, side)
                if d is not None:
                    break
        return d

    def _compare(self, step: HilStep, actions: list[Driven]) -> None:
        io = ReplayIO(step.accepted, step.scalars)
        timed_out = step.line.tag == "timeout"
        t = self.agent.step_count
        try:
            res = self.agent.step(io)
        except ReplayError:
            res = None
        step.result = res
        for side, other in self.others:
            from tinydsm.toolchain.target import TargetFault  # only with the other sides: unicorn

            try:
                other.replay(step.accepted, step.scalars)
            except (RuntimeError, TargetFault, ValueError) as exc:  # a code, a fault, a full mailbox
                if res is not None:  # where the model stepped: that side left it (as verify.lockstep says)
                    self.divergence = Divergence(t, "result", f"the {side} step failed: {exc}", side=side)
                    return
                # else it ran out of the packets, as the model did
        if timed_out:
            self.counts["timeouts"] += 1
        if (res is None) != timed_out:
            what = "timed out" if timed_out else "completed"
            self.divergence = Divergence(t, "result", f"the firmware's step {what} on {len(step.accepted)} packets; "
                                                      f"the model's {'completed' if res else 'ran out of them'}",
                                         side=FIRMWARE)
            return
        if res is not None:
            step.events.extend(res.events)
            d = self._compare_result(t, res, step.line, actions)
            if d is not None:
                self.divergence = d
                return
        self.divergence = self._compare_image(t)

    def _compare_result(self, t: int, res: StepResult, line: LogLine, actions: list[Driven]) -> Divergence | None:
        def div(detail: str) -> Divergence:
            return Divergence(t, "result", detail, side=FIRMWARE)

        for field_, ours in (("step", res.step), ("skill", res.selected), ("f", res.f_new),
                             ("learning", int(res.learning)), ("accepted", int(res.accepted)),
                             ("actions", len(res.actions))):
            if line[field_] != ours:
                return div(f"{field_}: Python {ours}, {FIRMWARE} {line[field_]}")
        if len(actions) != len(res.actions):
            return Divergence(t, "actions", f"Python {len(res.actions)} actions, {FIRMWARE} {len(actions)}",
                              side=FIRMWARE)
        top = self.pwm_top
        for i, (full, a) in enumerate(zip(res.actions, actions)):
            logged = a.act.commands
            if len(logged) != len(full):
                return Divergence(t, "actions", f"action {i}: Python {len(full)} commands, {FIRMWARE} {len(logged)}",
                                  side=FIRMWARE)
            for j, (c, (force, tau, duty)) in enumerate(zip(full, logged)):
                driver = self._drivers[j]
                level = (duty_level(c.value, top) if driver == "motor" else led_level(c.value, top) if driver == "led"
                         else 0)  # an actuator with no driver drives no level
                got = {"force": force, "tau": tau, "duty": duty}
                want = {"force": c.value, "tau": c.tau_ms, "duty": level}
                for name in want:
                    if got[name] != want[name]:
                        return Divergence(t, "actions", f"action {i} actuator {j} {name}: Python {want[name]}, "
                                                        f"{FIRMWARE} {got[name]}", side=FIRMWARE)
            for k, j in enumerate(self._motors):
                d = self._compare_motor(t, i, k, j, full[j], a)
                if d is not None:
                    return d
            if max((c.tau_ms for c in full), default=0) > 0:  # an action of no time may end before the wrap
                for k, j in enumerate(self._leds):
                    level = led_level(full[j].value, top)
                    shown, period = a.leds_end.get(k, (0, 0))
                    if shown != level or (level and period != top):
                        return Divergence(t, "actions", f"action {i} LED {j} pin: Python level {level} of {top}, "
                                                        f"{FIRMWARE} {shown} of {period} at the action's end",
                                          side=FIRMWARE)
        return None

    def _compare_motor(self, t: int, i: int, k: int, j: int, c: Command, a: Driven) -> Divergence | None:
        """Action i's motor k ([sas] actuator j) against its command c: the pins drove
        its level at the period, in its direction, for its tau."""
        top = self.pwm_top
        level = duty_level(c.value, top)
        on, off = a.on.get(k), a.off.get(k)
        if level == 0:
            if on is not None:
                return Divergence(t, "actions", f"action {i} motor {j}: driven at level {on['level']} "
                                                f"for a zero duty", side=FIRMWARE)
            return None
        if on is None or off is None:
            return Divergence(t, "actions", f"action {i} motor {j}: level {level} commanded, the pin "
                                            f"{'never rose' if on is None else 'never fell'}", side=FIRMWARE)
        self.counts["reversed_tails"] += int(off["reversed_tail"])
        pins = {"level": on["level"], "top": on["top"] + 1, "dir": on["dir"],
                "tau": round(off["on_ns"] / 1e6), "dir_changed": off["dir_changed"],
                "reversed_tail": off["reversed_tail"]}
        need = {"level": level, "top": top, "dir": c.value < 0, "tau": c.tau_ms, "dir_changed": False,
                "reversed_tail": False}
        for name in need:
            if pins[name] != need[name]:
                return Divergence(t, "actions", f"action {i} motor {j} pin {name}: Python {need[name]}, "
                                                f"{FIRMWARE} {pins[name]}", side=FIRMWARE)
        return None

    # -- a run ------------------------------------------------------------------------------

    def steps(self) -> Iterator[HilStep]:
        """Boot, then step until the experiment's duration or the first divergence."""
        self.start()
        while self.divergence is None and self.now_ns < self.experiment.duration_ms * 1_000_000:
            yield self.step()

    @property
    def asleep_share(self) -> float:
        return self._asleep_ns / self.now_ns if self.now_ns else 0.0

    def close(self) -> None:
        self.bridge.close()

    def __enter__(self) -> "Hil":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _store(robot: RobotConfig, seed: int, image: bytes | None):
    """A model store (tinydsm.model.persist) holding ``image`` as its one snapshot (blank without
    one), and the agent its boot gives: ``image``'s, or a fresh one of ``seed``."""
    from tinydsm.model.persist import Flash, Store, robot_geometry
    from tinydsm.experiments.power_cuts import accepts_image

    fresh = Agent(robot, seed)
    store = Store(Flash(), robot_geometry(robot, len(fresh.memory.sram)), fresh.state.get("plan_hash"),
                  lambda img: accepts_image(robot, img))
    store.boot()
    if image is not None:
        store.save(image)
    boot = store.boot()
    return store, (fresh if boot.image is None else Agent.from_image(robot, boot.image))


def _other_sides(robot: RobotConfig, seed: int, sides: tuple[str, ...]) -> list[tuple[str, object]]:
    from tinydsm.toolchain.verify import HOST, TARGET

    out: list[tuple[str, object]] = []
    if HOST in sides:
        from tinydsm.toolchain.native import NativeAgent

        out.append((HOST, NativeAgent(robot, seed)))
    if TARGET in sides:
        from tinydsm.toolchain.target_agent import TargetAgent

        out.append((TARGET, TargetAgent(robot, seed)))
    return out
