"""The HIL rig: rp2040js (bridge.mjs) driven from Python, the bare test firmware's link pacing,
PWM and pin measurement, and its lockstep with the world and the model (tinydsm/hil/).

They need node with rp2040js (npm ci at the root; scripts/setup) and arm-none-eabi-g++; the
full Pico SDK firmware's run needs PICO_SDK_PATH and RP2040_BOOTROM too, and skips without."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tinydsm.hil import bridge
from tinydsm.toolchain import testfw
from tinydsm.hil.faults import LinkFaults
from tinydsm.hil.lockstep import Hil, byte_ns
from tinydsm.cli import main
from tinydsm.cli.commands.common import RESULTS_MANIFEST
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.protocol.frame import encode_frame
from tinydsm.protocol.pwm import duty_level

pytestmark = [pytest.mark.skipif(not bridge.available(), reason=bridge.why_unavailable() or ""),
              pytest.mark.skipif(not testfw.available(), reason="no arm-none-eabi-g++ (scripts/toolchain)")]

ROBOT = load_robot()


@pytest.fixture(scope="module")
def elf():
    return testfw.build(ROBOT, 1)


def _bridge(elf) -> bridge.Bridge:
    pins = ROBOT.pins
    return bridge.Bridge(elf, motors=[(m.pwm, m.dir) for _, m in pins.motors], uart=pins.uart, entry="vectors")


def test_the_test_firmware_boots_at_its_reset_vector_without_a_bootrom(elf):
    from tinydsm.codegen.pico import budget_line

    with _bridge(elf) as b:
        r = b.run(10_000_000, stop=("line",))
        assert r.stop == "line" and r.tx.decode().rstrip("\n") == budget_line(ROBOT)


def test_bytes_are_paced_at_the_baud_and_a_burst_overruns_the_fifo(elf):
    gap = byte_ns(ROBOT.pins.baud)
    with _bridge(elf) as b:
        start, end = b.send(bytes(20), at_ns=1_000_000, gap_ns=gap)
        assert (start, end) == (1_000_000, 1_000_000 + 19 * gap)
        r = b.run(end + gap)
        assert (r.rx_fed, r.rx_dropped) == (20, 0)
        b.send(bytes(64), gap_ns=0)  # all at once: the 32-entry FIFO keeps 32
        r = b.run(r.t_ns + 1000)
        assert r.rx_dropped == 32


def test_a_frame_drives_the_pwm_and_the_pins_are_measured(elf):
    """The firmware's act line, the PWM level and period, the direction pin and the on-time."""
    gap = byte_ns(ROBOT.pins.baud)
    with _bridge(elf) as b:
        t = b.run(10_000_000, stop=()).t_ns
        events, lines = [], b""
        for k in range(2):
            b.send(encode_frame(440 << 16, 290 << 16, 0, k), at_ns=t, gap_ns=gap)
            t += 5_000_000
        r = b.run(t + 2_000_000_000, stop=())
        events, lines = r.events, r.tx.decode().splitlines()
        act = next(line for line in lines if line.startswith("act "))
        fields = dict(f.split("=") for f in act.split()[1:])
        on = {e["motor"]: e for e in events if e["type"] == "motor_on"}
        off = {e["motor"]: e for e in events if e["type"] == "motor_off"}
        for k in (0, 1):
            force, tau = int(fields[f"force{k}"]), int(fields[f"tau{k}"])
            assert on[k]["level"] == duty_level(force, on[k]["top"] + 1) == int(fields[f"duty{k}"])
            assert on[k]["dir"] == (force < 0)
            period = on[k]["top"] + 1  # 8 ns a count at 125 MHz
            assert abs(off[k]["on_ns"] - tau * 1_000_000) <= 8 * period


@pytest.mark.parametrize("learner", ["sa", "q"])
def test_the_test_firmware_develops_image_for_image_with_the_model(elf, learner):
    robot = ROBOT.with_learner(learner)
    exp = ExperimentConfig(minutes=0.5, seed=2)
    with Hil(robot, exp, testfw.build(robot, 2), entry="vectors") as h:
        steps = list(h.steps())
        assert h.divergence is None, h.divergence.line()
        assert len([s for s in steps if s.result is not None]) >= 15
        assert h.counts["corrupt_accepted"] == 0 and h.asleep_share > 0.9


def test_faults_on_the_link_never_reach_the_dsm():
    """1 % of the bytes hit by noise, flips and drops; a silence longer than the link's
    timeout; a burst that overruns the FIFO: the firmware stays identical to the model fed
    the packets it accepted, and no corrupt pose is accepted."""
    faults = LinkFaults(0.01, 3, silence=(10.0, 2.5), burst_at=5.0)
    exp = ExperimentConfig(minutes=0.4, seed=3)
    with Hil(ROBOT, exp, testfw.build(ROBOT, 3), entry="vectors", faults=faults) as h:
        list(h.steps())
        assert h.divergence is None, h.divergence.line()
        assert h.counts["corrupt_accepted"] == 0
        assert h.counts["timeouts"] >= 1 and h.counts["rx_dropped"] > 0
        assert faults.counts["noise"] and faults.counts["flips"] and faults.counts["drops"]


def test_a_corrupt_frame_the_firmware_accepts_fails_the_run(tmp_path, capsys, monkeypatch):
    """docs/hil.md: corrupt_accepted must stay 0. The model is fed what the parser accepted, so
    the sides still agree on a corrupt pose; the count alone sees it, and the run says so and
    exits 1. Here the camera's record of frame 5 differs from the frame it put on the link."""
    from tinydsm.sim.camera import SimCamera

    real = SimCamera.frame

    def misrecorded(self, now_ns):
        p, frame = real(self, now_ns)
        if p.seq == 5:
            self.sent[p.seq] = dataclasses.replace(p, x=p.x + 1)
        return p, frame

    monkeypatch.setattr(SimCamera, "frame", misrecorded)
    out = tmp_path / "hil"
    assert main(["hil", "--test-firmware", "--minutes", "0.2", "--model-only", "--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert "identical:" not in text and ", corrupt accepted 1, " in text
    last = text.splitlines()[-1]
    assert last.startswith("corrupt frames accepted: 1 (must be 0: the link let a pose the camera did not send "
                           "reach the DSM); the first in step "), last
    assert ": seq 5, (x, y, psi) = (" in last and "the camera sent (x, y, psi) = (" in last
    summary = json.loads((out / "summary.json").read_text())["hil"]
    assert summary["link"]["corrupt_accepted"] == 1


def test_a_mutant_firmware_is_caught(elf, monkeypatch):
    """The model is fed the firmware's packets: a firmware whose image differs is a divergence."""
    exp = ExperimentConfig(minutes=0.2, seed=1)
    with Hil(ROBOT, exp, elf, entry="vectors") as h:
        real = h.bridge.read

        def flipped(address, length):
            data = bytearray(real(address, length))
            if address == h._image_at and h.agent.step_count >= 3:  # after step 2
                data[100] ^= 1
            return bytes(data)

        monkeypatch.setattr(h.bridge, "read", flipped)
        list(h.steps())
        assert h.divergence is not None and h.divergence.step == 2 and "image byte 0x64" in h.divergence.line()


def test_a_side_whose_step_fails_where_the_model_stepped_is_a_divergence(elf, tmp_path, capsys, monkeypatch):
    """The host build (or the unicorn image) refusing a step the model and the firmware
    completed is that side's divergence at that step, as tinydsm verify reports it: exit 1
    with the line, no NativeError trace."""
    from tinydsm.toolchain.native import NativeAgent, NativeError

    real = NativeAgent.replay

    def refuses(self, poses, scalars=()):
        if self.step_count == 3:
            raise NativeError(7, "dsm_replay_step")
        return real(self, poses, scalars)

    monkeypatch.setattr(NativeAgent, "replay", refuses)
    with Hil(ROBOT, ExperimentConfig(minutes=0.2, seed=1), elf, entry="vectors", sides=("C++",)) as h:
        steps = list(h.steps())
    assert h.divergence is not None and h.divergence.side == "C++" and steps[-1].line["step"] == 3
    assert h.divergence.line().startswith("diverged at step 3: result the C++ step failed: dsm_replay_step")
    out = tmp_path / "hil"
    assert main(["hil", "--test-firmware", "--minutes", "0.2", "--out", str(out)]) == 1
    assert "diverged at step 3: result the C++ step failed: dsm_replay_step" in capsys.readouterr().out


def _rom_like(tmp_path):
    """16 KiB with the bootrom's magic at 0x10 and nothing else: what load_bootrom checks."""
    rom = tmp_path / "rom-like.bin"
    rom.write_bytes(bytes(16) + b"Mu\x01\x02" + bytes(16384 - 20))
    return rom


def test_a_bootrom_that_is_none_is_one_line_before_the_firmware_runs(tmp_path, capsys):
    """A file of the bootrom's size that is no bootrom (zeros, a flash dump) would let the SDK
    firmware fault at its first ROM call, at 0.000001 s, blamed on --firmware: it is refused,
    naming --bootrom; rp2040js's bootrom.ts form is read and checked the same way."""
    for name, data in (("zeros.bin", bytes(16384)), ("flash.bin", bytes(range(256)) * 64)):
        rom = tmp_path / name
        rom.write_bytes(data)
        magic = data[16:19].hex(" ")
        assert main(["hil", "--bootrom", str(rom), "--firmware", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
        assert capsys.readouterr().err == (f"tinydsm hil: error: --bootrom = '{rom}': is no RP2040 bootrom: its bytes "
                                           f"at 0x10 are {magic}, not the ROM's magic 4d 75 01 ('Mu', 1)\n")
    good = _rom_like(tmp_path).read_bytes()
    words = ",\n".join(f"0x{int.from_bytes(good[i:i + 4], 'little'):08x}" for i in range(0, 16384, 4))
    ts = tmp_path / "bootrom.ts"
    ts.write_text(f"export const bootromB1 = new Uint32Array([\n{words}\n]);\n")
    assert bridge.load_bootrom(ts) == good
    ts.write_text(ts.read_text().replace("0x0201754d", "0x00000000"))
    with pytest.raises(bridge.BridgeError, match="is no RP2040 bootrom"):
        bridge.load_bootrom(ts)
    assert not (tmp_path / "o").exists()


def test_a_rate_the_config_s_link_cannot_carry_is_one_line_naming_its_baud(tmp_path, capsys):
    """--rate's bound and its message are the config's baud's: a 21-byte frame of 10-bit bytes
    takes 1.82 ms at 115,200 baud (500 frames/s the camera's bound) and 21.87 ms at 9,600 (45)."""
    from importlib import resources

    slow = tmp_path / "slow.toml"
    builtin = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
    slow.write_text(builtin + "\n[pins]\nbaud = 9600\n")
    for config, rate, said in (
            ([], "501", "must be in [1, 500] frames/s (a 21-byte frame takes 1.82 ms at the config's 115,200 baud)"),
            (["--config", str(slow)], "46",
             "must be in [1, 45] frames/s (a 21-byte frame takes 21.87 ms at the config's 9,600 baud)")):
        assert main(["hil", "--test-firmware", *config, "--rate", rate, "--out", str(tmp_path / "o")]) == 2
        assert capsys.readouterr().err == f"tinydsm hil: error: --rate = {rate}: {said}\n"
    assert not (tmp_path / "o").exists()


def test_a_firmware_of_another_config_and_bad_input_are_one_line(tmp_path, capsys):
    assert main(["hil", "--test-firmware", "--link-faults", "2", "--out", str(tmp_path / "o")]) == 2
    assert "--link-faults" in capsys.readouterr().err
    env = {k: v for k, v in os.environ.items() if k != "RP2040_BOOTROM"}
    r = subprocess.run([sys.executable, "-m", "tinydsm", "hil", "--out", str(tmp_path / "o")], capture_output=True,
                       text=True, env=env)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "bootrom" in r.stderr
    bad = tmp_path / "rom.bin"
    bad.write_bytes(bytes(100))
    assert main(["hil", "--bootrom", str(bad), "--firmware", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.endswith(f": is 100 bytes, not the RP2040 B1 bootrom's 16,384\n")
    from tinydsm.model.agent import Agent
    from tinydsm.plan.scale import with_copies

    bigger = testfw.build(with_copies(ROBOT, "ML", 3), 1)
    rom = _rom_like(tmp_path)  # a bootrom to the checks: the firmware is refused before it would run
    assert main(["hil", "--bootrom", str(rom), "--firmware", str(bigger), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "another config" in err and not (tmp_path / "o").exists()
    big = len(Agent(with_copies(ROBOT, "ML", 3), 1).memory.sram)
    assert big >= 1000 and f"has a {big:,}-byte dsm_image; robot millirobot's is 840 B: " in err, err
    from tinydsm.toolchain import target_build

    bare = target_build.build(ROBOT).elf  # the runtime's test image: a dsm_image, no link
    assert main(["hil", "--bootrom", str(rom), "--firmware", str(bare), "--out", str(tmp_path / "o")]) == 2
    assert "has no link_frames symbol" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_an_empty_firmware_or_bootrom_is_refused_not_taken_for_none(tmp_path, capsys, monkeypatch):
    """--firmware "" is not "build the config's" (nor the current folder searched for ELFs), and
    --bootrom "" is not "take RP2040_BOOTROM": each is refused naming it; a device is no ELF."""
    monkeypatch.delenv("PICO_SDK_PATH", raising=False)  # a build would be refused naming it instead
    monkeypatch.setenv("RP2040_BOOTROM", str(_rom_like(tmp_path)))
    noelf = tmp_path / "noelf"
    noelf.write_bytes(bytes(100))
    for argv, said in ((["--firmware", ""], "--firmware = '': must name a firmware ELF or the folder it is in"),
                       (["--bootrom", "", "--firmware", str(noelf)], "--bootrom = '': must name a file"),
                       (["--firmware", "/dev/null"], "--firmware = '/dev/null': is not a regular file")):
        assert main(["hil", *argv, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and said in err, err
    # the test firmware runs without a bootrom: one given beside it is refused, not ignored
    assert main(["hil", "--test-firmware", "--bootrom", str(noelf), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.endswith(": goes with the SDK firmware only: --test-firmware runs without one\n")
    # a bootrom that came from the environment is named as the variable, not as a --bootrom never given
    monkeypatch.setenv("RP2040_BOOTROM", str(noelf))
    assert main(["hil", "--firmware", str(noelf), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tinydsm hil: error: RP2040_BOOTROM = ") and err.endswith(": is 100 bytes, not the RP2040 "
                                                                                     "B1 bootrom's 16,384\n"), err
    assert not (tmp_path / "o").exists()


@pytest.mark.skipif(not (shutil.which("cmake") and shutil.which("arm-none-eabi-gcc")), reason="no cmake or ARM gcc")
def test_an_sdk_the_firmware_cannot_be_built_with_is_one_line(tmp_path, capsys, monkeypatch):
    """PICO_SDK_PATH at an SDK 1.x (the project's CMakeLists refuses it): cmake's own message
    in one line naming PICO_SDK_PATH, exit 2, no CalledProcessError trace, nothing left
    behind (no --out, no build folder)."""
    from tinydsm.toolchain import sdk_build

    sdk = tmp_path / "pico-sdk-1.5.1"
    (sdk / "external").mkdir(parents=True)
    (sdk / "external" / "pico_sdk_import.cmake").write_text(
        "set(PICO_PLATFORM rp2040)\nset(PICO_SDK_VERSION_MAJOR 1)\nset(PICO_SDK_VERSION_STRING 1.5.1)\n"
        "macro(pico_sdk_init)\nendmacro()\n")
    monkeypatch.setenv("PICO_SDK_PATH", str(sdk))
    root = tmp_path / "cache"
    monkeypatch.setattr(sdk_build, "BUILD_ROOT", root)
    out = tmp_path / "o"
    assert main(["hil", "--bootrom", str(_rom_like(tmp_path)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tinydsm hil: error: PICO_SDK_PATH = ") and err.count("\n") == 1, err
    assert err.endswith(f": the firmware's cmake configure failed (exit 1): the Pico SDK at {sdk} is 1.5.1; this "
                        "project needs 2.x\n"), err
    assert not out.exists() and list(root.iterdir()) == []


def test_the_first_error_of_a_failed_build_is_its_cause():
    from tinydsm.toolchain.native_build import first_error

    cmake = ("-- Configuring\nCMake Error at /sdk/external/pico_sdk_import.cmake:1 (message):\n  SDK location was not "
             "specified.\n  Please set PICO_SDK_PATH\nCall Stack (most recent call first):\n"
             "  CMakeLists.txt:17 (include)\n\n-- Configuring incomplete, errors occurred!\n")
    assert first_error(cmake) == "SDK location was not specified. Please set PICO_SDK_PATH"
    gcc = "[ 10%] Building CXX object\n/p/src/main.cpp:3:10: fatal error: pico/stdlib.h: No such file\ncompilation\n"
    assert first_error(gcc) == "/p/src/main.cpp:3:10: fatal error: pico/stdlib.h: No such file"
    assert first_error("make: *** [all] Killed\n") == "make: *** [all] Killed"
    assert first_error("") == "no output"


def test_the_bare_test_firmware_given_as_an_sdk_build_is_one_line(elf, tmp_path, capsys):
    """--firmware with the bare test firmware (no boot2): refused naming what it is, before
    it would run into rp2040js's warnings at the flash base."""
    assert main(["hil", "--bootrom", str(_rom_like(tmp_path)), "--firmware", str(elf), "--out",
                 str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err == (f"tinydsm hil: error: --firmware = '{elf}': has no .boot2 section: not a Pico "
                                       "SDK build (the bare test firmware runs with --test-firmware)\n")
    assert not (tmp_path / "o").exists()


def test_a_firmware_that_faults_says_how_in_words(elf, tmp_path):
    """A BKPT at the reset handler: the HilError says what the core hit, where, in words (no
    event dict); rp2040js's warnings, the first and how many, and what stopped the core."""
    from elftools.elf.elffile import ELFFile

    from tinydsm.hil.lockstep import HilError, stop_cause

    data = bytearray(elf.read_bytes())
    with open(elf, "rb") as fh:
        segments = [(s["p_paddr"], s["p_offset"], s["p_filesz"]) for s in ELFFile(fh).iter_segments()
                    if s["p_type"] == "PT_LOAD"]
    at = lambda address: next(off + address - base for base, off, size in segments  # noqa: E731
                              if base <= address < base + size)
    reset = int.from_bytes(data[at(0x1000_0004):at(0x1000_0004) + 4], "little") & ~1
    data[at(reset):at(reset) + 2] = b"\x42\xbe"  # BKPT #0x42
    patched = tmp_path / "bkpt.elf"
    patched.write_bytes(bytes(data))
    with Hil(ROBOT, ExperimentConfig(minutes=0.1, seed=1), patched, entry="vectors") as h:
        with pytest.raises(HilError) as err:
            h.start()
    assert str(err.value) == (f"--firmware = '{patched}': stopped at 0.000000 s emulated: a BKPT or UDF instruction "
                              f"(code 66) at pc 0x{reset:08x}")
    warned = [{"type": "warning", "t_ns": 8, "text": f"[RP2040] Write to undefined address: {a:x}"} for a in (4, 8)]
    stopped = {"type": "warning", "t_ns": 9,
               "text": "[CortexM0Core] Warning: Instruction at -2 is not implemented yet!"}
    assert stop_cause([*warned, stopped]) == ("[RP2040] Write to undefined address: 4 (the first of 3 warnings), then "
                                              "[CortexM0Core] Warning: Instruction at -2 is not implemented yet!")
    assert stop_cause([]) == "rp2040js said no cause"


def test_a_firmware_folder_with_two_builds_is_one_line(elf, tmp_path, capsys):
    """--firmware DIR holding two robots' (or two seeds') builds: which one runs is not a guess
    (the first in name order, before): refused naming them."""
    for name in ("a/build/millirobot_firmware.elf", "b/build/millirobot_firmware.elf"):
        (tmp_path / name).parent.mkdir(parents=True)
        (tmp_path / name).write_bytes(elf.read_bytes())
    out = tmp_path / "o"
    assert main(["hil", "--bootrom", str(_rom_like(tmp_path)), "--firmware", str(tmp_path), "--out", str(out)]) == 2
    assert capsys.readouterr().err == (f"tinydsm hil: error: --firmware = '{tmp_path}': holds 2 firmware ELFs "
                                       "(a/build/millirobot_firmware.elf, b/build/millirobot_firmware.elf): name the "
                                       "one to run\n")
    assert not out.exists()


@pytest.mark.parametrize("fault, said", [
    (["--link-burst", "-1"], "--link-burst = -1.0: must be in [0, 3) emulated s: within the run"),
    (["--link-burst", "nan"], "--link-burst = nan: must be in [0, 3) emulated s: within the run"),
    (["--link-burst", "3"], "--link-burst = 3.0: must be in [0, 3) emulated s: within the run"),
    (["--link-silence", "1e9,1"], "--link-silence = '1e9,1': starts at or after the run's end (3 emulated s)"),
])
def test_a_link_fault_outside_the_run_is_one_line(fault, said, tmp_path, capsys):
    """A fault asked for must happen: a burst at nan went out at once, one at -1 at the first
    frame, and a burst or silence past the run's end never (the run said identical, untested)."""
    out = tmp_path / "o"
    assert main(["hil", "--test-firmware", "--minutes", "0.05", *fault, "--out", str(out)]) == 2
    assert capsys.readouterr().err == f"tinydsm hil: error: {said}\n"
    assert not out.exists()


def test_an_emulator_install_named_wrong_is_one_line(tmp_path, capsys, monkeypatch):
    """TINYDSM_NODE or TINYDSM_RP2040JS naming no node or no rp2040js (or another version of
    it) is refused in one line: not a FileNotFoundError trace from Popen, not the default
    install taken silently instead, not Node's stack trace from its require."""
    out = tmp_path / "o"
    argv = ["hil", "--test-firmware", "--minutes", "0.05", "--model-only", "--out", str(out)]
    fake = tmp_path / "other"
    fake.mkdir()
    (fake / "package.json").write_text('{"name": "rp2040js", "version": "1.3.0"}')
    (tmp_path / "left-pad").mkdir()
    (tmp_path / "left-pad" / "package.json").write_text('{"name": "left-pad", "version": "1.3.0"}')
    for var, value, said in (
            ("TINYDSM_NODE", str(tmp_path / "node"), f"TINYDSM_NODE = '{tmp_path / 'node'}' is no executable file (it "
                                                      "names the node that runs the emulated RP2040)"),
            ("TINYDSM_RP2040JS", str(tmp_path), f"TINYDSM_RP2040JS = '{tmp_path}' holds no package.json: it names the "
                                                 "rp2040js package's folder"),
            ("TINYDSM_RP2040JS", str(tmp_path / "left-pad"), f"{tmp_path / 'left-pad'} is the package 'left-pad', not "
                                                              "rp2040js"),
            ("TINYDSM_RP2040JS", str(fake), f"{fake} is rp2040js 1.3.0; the loop runs on {bridge.RP2040JS_VERSION}, "
                                            "which package.json pins: run npm ci at the project's root")):
        with monkeypatch.context() as m:
            m.setenv(var, value)
            assert main(argv) == 2
        assert capsys.readouterr().err == f"tinydsm hil: error: emulator: {said}\n"  # not --firmware, never given
    assert not out.exists()


def test_the_test_firmware_without_its_compiler_is_one_line(tmp_path, capsys, monkeypatch):
    """--test-firmware needs arm-none-eabi-g++ (not the SDK): without it one line that names
    it, not testfw's FileNotFoundError trace."""
    monkeypatch.setattr(testfw, "available", lambda: False)
    out = tmp_path / "o"
    assert main(["hil", "--test-firmware", "--minutes", "0.05", "--model-only", "--out", str(out)]) == 2
    assert capsys.readouterr().err == (f"tinydsm hil: error: runtime build: {testfw.CXX} is not installed "
                                       "(scripts/toolchain installs it)\n")
    assert not out.exists()


def test_a_firmware_that_is_no_elf_is_one_line(tmp_path, capsys):
    """--firmware names a user's file: one that is no ELF (or cannot be read) is refused in
    one line by tinydsm hil and by the emulated board the link talks to, no pyelftools trace."""
    from tinydsm.hil import board

    rom = _rom_like(tmp_path)
    fake = tmp_path / "robot_firmware.elf"
    fake.write_text("not an ELF\n")
    assert main(["hil", "--bootrom", str(rom), "--firmware", str(fake), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err == f"tinydsm hil: error: --firmware = '{fake}': is not an ELF file (the build's *_firmware.elf)\n"
    assert board.main(["--firmware", str(fake), "--bootrom", str(rom)]) == 2
    assert capsys.readouterr().err.splitlines() == [
        f"python -m tinydsm.hil.board: error: --firmware = '{fake}': is not an ELF file (the build's *_firmware.elf)"]
    assert board.main(["--firmware", str(tmp_path / "none.elf"), "--bootrom", str(rom)]) == 2
    assert "cannot be read (No such file or directory)" in capsys.readouterr().err
    assert board.main(["--firmware", str(fake), "--bootrom", ""]) == 2  # not taken for RP2040_BOOTROM
    assert capsys.readouterr().err.splitlines() == ["python -m tinydsm.hil.board: error: --bootrom = '': must name a file"]
    assert board.main(["--firmware", "", "--bootrom", str(rom)]) == 2  # not taken for none: no build
    assert capsys.readouterr().err.splitlines() == [
        "python -m tinydsm.hil.board: error: --firmware = '': must name a firmware ELF"]
    assert not (tmp_path / "o").exists()


def test_the_emulated_board_refuses_a_seed_its_firmware_cannot_hold(capsys):
    """The firmware's SEED is a uint64: -1 would build as 4294967295 (-1u) and a seed the
    link then refuses; refused in one line before a build, as tinydsm link refuses it."""
    from tinydsm.hil import board

    for seed in ("-1", str(1 << 64)):
        assert board.main(["--seed", seed, "--firmware", "unused.elf"]) == 2
        assert capsys.readouterr().err.splitlines() == [
            f"python -m tinydsm.hil.board: error: --seed = {seed}: must be in [0, 2**64)"]


def test_the_command_writes_the_run_and_says_identical(tmp_path, capsys):
    out = tmp_path / "hil"
    assert main(["hil", "--test-firmware", "--minutes", "0.3", "--seed", "2", "--model-only", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "identical:" in text
    assert {p.name for p in out.iterdir()} == {"trace.jsonl", "summary.json", "development.png", RESULTS_MANIFEST}
    # what ran and how fast: the firmware, and its awake time per step as the trace has it
    assert text.startswith("tinydsm hil: robot millirobot, learner sa, seed 2, 0.3 emulated min, ")
    assert "ADC reads" not in text  # no sensor on an ADC pin: no count of conversions
    import json
    import statistics

    awake = [r["firmware"]["awake_us"] for r in map(json.loads, (out / "trace.jsonl").read_text().splitlines())
             if "selected" in r]
    median, top = statistics.median(awake), max(awake)
    line = next(t for t in text.splitlines() if t.startswith("firmware: "))
    assert line == (f"firmware: {testfw.build(ROBOT, 2)} (the bare test firmware); awake per step "
                    f"{median / 1e3:.3f} ms median, {top / 1e3:.3f} ms max ({median * 1e3 / 8:,.0f} and "
                    f"{top * 1e3 / 8:,.0f} cycles at 125 MHz), against the paper's 10 to 30 ms a learning step")


def test_a_run_in_which_no_step_completed_is_one_line_and_exit_1(tmp_path, capsys):
    """The link silent for the whole run: every read times out and no step line comes. The run
    compared nothing, so it proves nothing: not "identical: 0 steps"."""
    out = tmp_path / "hil"
    argv = ["hil", "--test-firmware", "--minutes", "0.03", "--link-silence", "0,600", "--seed", "2", "--model-only",
            "--out", str(out)]
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1, captured
    assert captured.err.startswith("tinydsm hil: no step completed in 2.0 emulated s (--minutes 0.03): the firmware "
                                   "printed no step line, only 2 timeout lines (no pose within its 1,000 ms link "
                                   "timeout); nothing was compared, nothing written"), captured.err
    assert list(tmp_path.iterdir()) == []
    doc = " ".join((Path(__file__).resolve().parents[2] / "docs" / "hil.md").read_text().split())
    assert f"(`{captured.err.strip()}`)" in doc  # the line docs/hil.md quotes


def test_sigterm_leaves_no_node_process(elf, tmp_path):
    code = (f"from tinydsm.hil.bridge import Bridge\n"
            f"b = Bridge({str(elf)!r}, motors=[(2, 3), (4, 5)], entry='vectors')\n"
            f"print(b._proc.pid, flush=True)\n"
            f"b.run(10**15)\n")
    with subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True) as p:
        node = int(p.stdout.readline())
        time.sleep(0.5)
        p.send_signal(signal.SIGTERM)  # Python dies without its atexit: the death signal ends node
        p.wait(10)
    for _ in range(50):
        try:
            with open(f"/proc/{node}/stat") as fh:
                if fh.read().split()[2] == "Z":
                    break
        except FileNotFoundError:
            break
        time.sleep(0.1)
    else:
        pytest.fail(f"node {node} outlived its parent")


def test_an_emulator_that_dies_or_hangs_is_named_and_killed(elf):
    """rp2040js's process killed, or stopped (it answers nothing): a BridgeError that says so
    and where the emulated clock was, within reply_s for a hang, and no Node process left."""
    pins = ROBOT.pins
    for sig, said in ((signal.SIGKILL, "was killed by SIGKILL during its 'run' request, at 0.010000 s emulated"),
                      (signal.SIGSTOP, "answered nothing and its clock stood still for 2 s of wall time during its "
                                       "'run' request, at 0.010000 s emulated: it was killed")):
        b = bridge.Bridge(elf, motors=[(m.pwm, m.dir) for _, m in pins.motors], uart=pins.uart, entry="vectors",
                          reply_s=2.0)
        b.run(10_000_000)
        os.kill(b.process.pid, sig)
        t0 = time.monotonic()
        with pytest.raises(bridge.BridgeError) as err:
            b.run(20_000_000)
        assert str(err.value) == f"hil = 'node': the emulator (rp2040js in node) {said}"
        assert time.monotonic() - t0 < 10 and b.process.poll() is not None
    doc = " ".join((Path(__file__).resolve().parents[2] / "docs" / "hil.md").read_text().split())
    assert f"`bridge.REPLY_S` ({bridge.REPLY_S:g}) wall seconds" in doc


def test_a_slow_run_beats_and_is_no_hang(elf):
    """A run that takes longer than reply_s of wall time is no hang while its clock moves."""
    pins = ROBOT.pins
    with bridge.Bridge(elf, motors=[(m.pwm, m.dir) for _, m in pins.motors], uart=pins.uart, entry="vectors",
                       reply_s=1.5) as b:
        t0 = time.monotonic()
        r = b.run(120_000_000_000, stop=())  # 2 emulated minutes of an idle firmware: a few wall s
        assert r.stop == "until" and time.monotonic() - t0 > 1.5


def test_an_emulator_whose_clock_stands_still_is_taken_for_hung(elf, tmp_path, monkeypatch):
    """An emulator that beats but whose clock does not move (an alarm firing again and again at
    one instant) is hung too."""
    fake = tmp_path / "stuck.mjs"
    fake.write_text("import { writeSync } from 'node:fs';\n"
                    "import { createInterface } from 'node:readline';\n"
                    "createInterface({ input: process.stdin }).on('line', (line) => {\n"
                    "  if (JSON.parse(line).op !== 'run') {\n"
                    "    writeSync(1, '{\"ok\": true, \"ns_per_cycle\": 8}\\n');\n"
                    "    return;\n"
                    "  }\n"
                    "  for (;;) { writeSync(1, '{\"beat\": 7000}\\n'); const t = Date.now(); "
                    "while (Date.now() - t < 200); }\n"
                    "});\n")
    monkeypatch.setattr(bridge, "BRIDGE_JS", fake)
    b = bridge.Bridge(elf, motors=[], entry="vectors", reply_s=1.5)
    with pytest.raises(bridge.BridgeError, match="its clock stood still for 2 s of wall time during its 'run' "
                                                 "request, at 0.000007 s emulated: it was killed"):
        b.run(10_000_000)
    assert b.process.poll() is not None


def test_an_emulator_that_throws_is_one_line_with_its_error(tmp_path, capfd, monkeypatch):
    """An uncaught exception in Node: its error named in the one line, and Node's stack trace
    kept off the terminal (fd 2 holds that line alone)."""
    crash = tmp_path / "crash.mjs"
    crash.write_text("import { createInterface } from 'node:readline';\n"
                     "createInterface({ input: process.stdin }).on('line', () => {\n"
                     "  throw new TypeError('mcu.flash is undefined');\n"
                     "});\n")
    monkeypatch.setattr(bridge, "BRIDGE_JS", crash)
    out = tmp_path / "o"
    assert main(["hil", "--test-firmware", "--minutes", "0.05", "--model-only", "--out", str(out)]) == 2
    assert capfd.readouterr().err == ("tinydsm hil: error: hil = 'node': the emulator (rp2040js in node) exited with "
                                      "status 1 during its 'load' request, at 0.000000 s emulated; node said: "
                                      "TypeError: mcu.flash is undefined\n")
    assert not out.exists()


def test_an_emulator_that_prints_no_reply_or_warns_on_and_on_is_handled(elf, tmp_path, monkeypatch):
    """A line on the protocol's stdout that is no JSON is one BridgeError naming it, not a
    JSONDecodeError trace; Node's stderr (rp2040js's console.warn of every bad SIO access) is
    emptied past 1 MiB rather than left to fill the disk."""
    noisy = tmp_path / "noisy.mjs"
    noisy.write_text("import { writeSync } from 'node:fs';\n"
                     "import { createInterface } from 'node:readline';\n"
                     "createInterface({ input: process.stdin }).on('line', (line) => {\n"
                     "  if (JSON.parse(line).op === 'run') { writeSync(1, 'Read from invalid SIO address: 40\\n'); "
                     "return; }\n"
                     "  writeSync(2, 'x'.repeat(3 << 20));\n"
                     "  writeSync(1, '{\"ok\": true, \"ns_per_cycle\": 8}\\n');\n"
                     "});\n")
    monkeypatch.setattr(bridge, "BRIDGE_JS", noisy)
    b = bridge.Bridge(elf, motors=[], entry="vectors")
    assert os.fstat(b._stderr.fileno()).st_size == 0
    with pytest.raises(bridge.BridgeError) as err:
        b.run(10_000_000)
    assert str(err.value) == ("hil = 'node': the emulator printed what is no reply during its 'run' request, at "
                              "0.000000 s emulated: 'Read from invalid SIO address: 40'")
    assert b.process.poll() is not None


def test_an_emulator_that_dies_mid_run_is_one_line_and_nothing_written(tmp_path, capsys, monkeypatch):
    """tinydsm hil with its emulated board killed after a few steps: one line naming the
    cause, exit 2, no traceback, nothing written."""
    real, calls = bridge.Bridge.run, []

    def dies(self, until_ns, stop=()):
        calls.append(until_ns)
        if len(calls) == 40:
            os.kill(self.process.pid, signal.SIGKILL)
        return real(self, until_ns, stop)

    monkeypatch.setattr(bridge.Bridge, "run", dies)
    out = tmp_path / "hil"
    assert main(["hil", "--test-firmware", "--minutes", "0.3", "--model-only", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert len(calls) == 40 and captured.out == ""
    assert captured.err.startswith("tinydsm hil: error: hil = 'node': the emulator (rp2040js in node) was killed by "
                                   "SIGKILL during its 'run' request, at ") and captured.err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not (os.environ.get("PICO_SDK_PATH") and os.environ.get("RP2040_BOOTROM")),
                    reason="PICO_SDK_PATH and RP2040_BOOTROM are not both set: no Pico SDK firmware to run "
                           "(docs/hil.md)")
def test_the_pico_sdk_firmware_develops_image_for_image_with_the_model():
    from tinydsm.toolchain.sdk_build import build

    exp = ExperimentConfig(minutes=0.5, seed=1)
    rom = bridge.load_bootrom(os.environ["RP2040_BOOTROM"])
    with Hil(ROBOT, exp, build(ROBOT, 1), bootrom=rom, entry="boot2") as h:
        steps = list(h.steps())
        assert h.divergence is None, h.divergence.line()
        assert len(steps) >= 15 and h.boot["clk_sys_hz"] == 125_000_000


@pytest.mark.skipif(not (os.environ.get("PICO_SDK_PATH") and os.environ.get("RP2040_BOOTROM")),
                    reason="PICO_SDK_PATH and RP2040_BOOTROM are not both set: no Pico SDK firmware to run "
                           "(docs/hil.md)")
def test_a_firmware_of_another_seed_is_one_line_at_boot(tmp_path, capsys):
    """The seed is built into the firmware: one built with seed 1, run with --seed 2, would
    diverge at step 0 on a skill or a fitness with no word of why; its image after boot says it."""
    from tinydsm.toolchain.sdk_build import build

    elf, rom = build(ROBOT, 1), os.environ["RP2040_BOOTROM"]
    argv = ["hil", "--firmware", str(elf), "--bootrom", rom, "--minutes", "0.1", "--model-only", "--out",
            str(tmp_path / "o")]
    assert main([*argv, "--seed", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tinydsm hil: error: --firmware = '{elf}': is built with another seed: its image after "
                          "boot holds another random state than seed 2's (agent/state.rng[0]: Python "), err
    assert err.endswith("); give the --seed it was built with\n") and err.count("\n") == 1, err
    assert not (tmp_path / "o").exists()
    with Hil(ROBOT, ExperimentConfig(minutes=0.1, seed=1), elf, bootrom=bridge.load_bootrom(rom)) as h:
        h.start()
        assert h.divergence is None  # its own seed: the images after boot are equal


@pytest.mark.skipif(not (os.environ.get("PICO_SDK_PATH") and os.environ.get("RP2040_BOOTROM")),
                    reason="PICO_SDK_PATH and RP2040_BOOTROM are not both set: no Pico SDK firmware to run "
                           "(docs/hil.md)")
def test_the_pico_sdk_firmware_restores_a_preloaded_snapshot_and_decides_as_the_restored_model():
    """rp2040js drops the firmware's flash writes, so the restore is shown the other way round:
    a snapshot of a developed image is pre-loaded into the emulated flash; the firmware's boot
    says it restored it, and its steps after are the model's restored from the same image."""
    from tinydsm.toolchain.sdk_build import build
    from tinydsm.experiments.development import Development

    dev = Development(ROBOT, ExperimentConfig(minutes=1.0, seed=3))
    rows = list(dev.rows())
    image = bytes(dev.agent.memory.sram)
    exp = ExperimentConfig(minutes=0.5, seed=1)
    rom = bridge.load_bootrom(os.environ["RP2040_BOOTROM"])
    with Hil(ROBOT, exp, build(ROBOT, 1), bootrom=rom, entry="boot2", restore=image) as h:
        steps = list(h.steps())  # boots first: its store line must be the model store's
        assert h.store_want == "restored generation 1 from slot A"
        assert (h.store_line.tag, h.store_line["generation"], h.store_line.text) == ("restored", 1, "A")
        assert h.divergence is None, h.divergence.line()
        done = [s for s in steps if s.result is not None]
        assert done and done[0].result.step == rows[-1]["step"] + 1  # it went on from the snapshot's step
    with Hil(ROBOT, exp, build(ROBOT, 1), bootrom=rom, entry="boot2") as h:  # a blank store
        h.start()
        assert (h.store_line.tag, h.store_line.text) == ("clean", "no snapshot in flash")


@pytest.mark.skipif(not (os.environ.get("PICO_SDK_PATH") and os.environ.get("RP2040_BOOTROM")),
                    reason="PICO_SDK_PATH and RP2040_BOOTROM are not both set: no Pico SDK firmware to run "
                           "(docs/hil.md)")
def test_a_store_that_overlaps_the_firmware_is_refused_at_boot():
    """[persist] offset inside the firmware's own flash: the boot halts with its error line
    (call 4, code: where the firmware ends, in KiB) before any erase."""
    import dataclasses

    from tinydsm.toolchain.sdk_build import build, hil_robot
    from tinydsm.model.params import PersistConfig
    from tinydsm.protocol import log

    robot = dataclasses.replace(ROBOT, persist=PersistConfig(offset=0x8000, sectors=4, every_steps=20))
    elf = build(robot, 1)
    from elftools.elf.elffile import ELFFile

    with open(elf, "rb") as fh:
        end = ELFFile(fh).get_section_by_name(".symtab").get_symbol_by_name("__flash_binary_end")[0]["st_value"]
    end -= 0x1000_0000  # XIP_BASE: a flash offset
    assert end > robot.persist.offset
    pins = hil_robot(robot).pins
    with bridge.Bridge(elf, motors=[(m.pwm, m.dir) for _, m in pins.motors], uart=pins.uart,
                       bootrom=bridge.load_bootrom(os.environ["RP2040_BOOTROM"]), entry="boot2") as b:
        text = b.run(500_000_000, stop=()).tx.decode()
    lines = [log.parse_line(t) for t in text.splitlines()]
    errors = [ln for ln in lines if ln is not None and ln.tag == "error"]
    assert [(e["call"], e["code"]) for e in errors] == [(4, end >> 10)]
    assert not any(ln is not None and ln.tag in log.STORE_LINES for ln in lines)


@pytest.mark.skipif(not (os.environ.get("PICO_SDK_PATH") and os.environ.get("RP2040_BOOTROM")),
                    reason="PICO_SDK_PATH and RP2040_BOOTROM are not both set: no Pico SDK firmware to run "
                           "(docs/hil.md)")
def test_a_watchdog_reset_mid_run_stops_the_loop_saying_so():
    """The hanging build in the loop: steps 0 to 2 identical, then the watchdog resets the chip;
    the run stops there naming the reset and the step, not at the fresh boot's "step 0" as a
    divergence of the step counter ("step: Python 3, firmware 0")."""
    from tinydsm.hil.lockstep import HilError
    from tinydsm.toolchain.sdk_build import build

    elf = build(ROBOT, 1, defines={"TINYDSM_HANG_AT_STEP": "3"})  # the watchdog test's build
    rom = bridge.load_bootrom(os.environ["RP2040_BOOTROM"])
    done = []
    with Hil(ROBOT, ExperimentConfig(minutes=0.3, seed=1), elf, bootrom=rom) as h:
        with pytest.raises(HilError, match=r"was reset by its watchdog at \d+\.\d{3} s emulated, in step 3: it stopped "
                                           r"feeding it for \[firmware\] watchdog_ms = 2,000 ms \(a hang\)"):
            for st in h.steps():
                done.append(st.line["step"])
        assert done == [0, 1, 2] and h.divergence is None and h.counts["watchdog_resets"] == 1


@pytest.mark.skipif(not (os.environ.get("PICO_SDK_PATH") and os.environ.get("RP2040_BOOTROM")),
                    reason="PICO_SDK_PATH and RP2040_BOOTROM are not both set: no Pico SDK firmware to run "
                           "(docs/hil.md)")
def test_a_hung_loop_is_reset_by_the_watchdog_and_the_next_boot_says_so():
    """The test build TINYDSM_HANG_AT_STEP=3 steps 0 to 2, then hangs; the watchdog resets the
    chip WATCHDOG_MS after its last feed, keeping flash, REASON and the scratch registers;
    the next boot line reports the reset, and the firmware steps again from a clean start."""
    from tinydsm.toolchain.sdk_build import build

    from tinydsm.protocol.log import parse_line

    elf = build(ROBOT, 1, defines={"TINYDSM_HANG_AT_STEP": "3"})
    rom = bridge.load_bootrom(os.environ["RP2040_BOOTROM"])
    pins = ROBOT.pins
    gap = byte_ns(pins.baud)
    lines, resets = [], []
    with bridge.Bridge(elf, motors=[(m.pwm, m.dir) for _, m in pins.motors], uart=pins.uart, bootrom=rom,
                       entry="boot2") as b:
        for k in range(800):  # a pose every 10 ms, through the hang and the second boot
            b.send(encode_frame((440 + k % 7) << 16, 290 << 16, 0, k), at_ns=100_000_000 + k * 10_000_000,
                   gap_ns=gap)
        while sum(1 for _, line in lines if line.tag == "step") < 6:
            r = b.run(9_000_000_000, stop=("line", "reset"))
            assert r.stop != "until", f"no second boot's steps by 9 s emulated: {[str(x) for _, x in lines]}"
            resets += [e for e in r.events if e["type"] == "watchdog_reset"]
            lines += [(r.t_ns, parse_line(raw.decode())) for raw in r.tx.splitlines() if raw.strip()]
    tags = [(line.tag, line["step"] if line.tag == "step" else None) for _, line in lines
            if line.tag not in ("act", "pose")]
    # each boot's store line is a clean start: rp2040js drops the firmware's flash writes
    assert tags == [("tinydsm", None), ("boot", None), ("clean", None), ("step", 0), ("step", 1), ("step", 2),
                    ("tinydsm", None), ("boot", None), ("clean", None), ("step", 0), ("step", 1), ("step", 2)]
    boots = [line for _, line in lines if line.tag == "boot"]
    assert [boot["watchdog"] for boot in boots] == [0, 1]
    assert len(resets) == 1 and resets[0]["reason"] == 1  # REASON.TIMER, kept through the reset
    watchdog_ns = boots[0]["watchdog_ms"] * 1_000_000
    assert watchdog_ns == ROBOT.firmware.watchdog_ms * 1_000_000
    last_step_ns = [t for t, line in lines if line.tag == "step"][2]  # the loop fed the watchdog, then hung
    assert abs(resets[0]["t_ns"] - last_step_ns - watchdog_ns) < 5_000_000
