"""``tinydsm link``: the host end of a real robot's pose link; ``tinydsm link calibrate``: the camera.

``link`` sends the generated firmware pose frames from a source (an ArUco camera, a
replayed file, or the simulated world), follows its log with the model in lockstep
(tinydsm.link.session), and writes what ``tinydsm run`` writes: trace.jsonl, summary.json
and development.png, staged and moved into --out only at the end (Ctrl-C leaves --out as
it was). ``link calibrate`` writes the camera's calibration file from a ChArUco board.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from tinydsm.config.experiment import DEFAULT_MINUTES, DEFAULT_SEED, MAX_MINUTES
from tinydsm.config.files import write_whole
from tinydsm.link import defaults
from tinydsm.model.errors import ConfigError, UsageError
from tinydsm.model.fixed import q16_to_float
from tinydsm.sim.defaults import DEFAULT_RATE_HZ

from .common import add_config, add_out, check_counts, check_frame_rate, output_folder, positive, progress, robot_from, \
    write_json, write_jsonl

__all__ = ["add_arguments", "run", "FILES"]

#: Every file the command may write into --out (commands/common.py output_folder).
FILES = ("trace.jsonl", "summary.json", "development.png")

DEFAULT_OUT = "out/link"


class _Given(argparse.Action):
    """An option of link itself: stored as argparse stores one, and noted as given, for link
    calibrate to refuse (one before the word calibrate is link's, which calibrate would ignore:
    ``link --camera 2 calibrate`` would calibrate camera 0)."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        setattr(namespace, self.dest, values)
        namespace.link_options = [*namespace.link_options, (option_string, values)]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.register("action", None, _Given)  # every option below (calibrate's parser has its own, argparse's)
    p.set_defaults(link_options=[])
    add_config(p)
    p.add_argument("--port", metavar="PORT", help="the serial port of the pose link: the radio or USB-serial adapter "
                                                  "wired to the firmware's link UART (e.g. /dev/ttyUSB0)")
    p.add_argument("--log-port", metavar="PORT", help="where the firmware's log arrives, when not on --port: the "
                                                      "board's USB port (/dev/ttyACM0) with [firmware] log = \"usb\"")
    p.add_argument("--baud", type=int, metavar="B", help="the link's baud (default: the config's [pins] baud)")
    p.add_argument("--source", metavar="aruco|replay|sim", help="where the poses come from: a camera (needs the "
                   "[camera] extra), a trace.jsonl or CSV (--file), or the simulated world the firmware drives")
    p.add_argument("--camera", type=int, default=0, metavar="N", help="aruco: the camera's index (default 0)")
    p.add_argument("--calibration", metavar="F", help="aruco: the calibration file (tinydsm link calibrate)")
    p.add_argument("--file", metavar="F", help="replay: a trace.jsonl of tinydsm run, or a CSV of t, x, y, psi "
                                               "(s, mm, mm, deg)")
    p.add_argument("--rate", type=float, metavar="HZ",  # its default depends on --emulator: run() gives it
                   help=f"replay and sim: frames per second (default {defaults.REPLAY_RATE_HZ:g}, a camera's; 0: as "
                        f"fast as the link goes; with --emulator {DEFAULT_RATE_HZ}, tinydsm hil's)")
    p.add_argument("--minutes", type=float, default=DEFAULT_MINUTES, metavar="M",
                   help=f"how long to develop, at most {MAX_MINUTES:g} (default {DEFAULT_MINUTES:g}; sim: simulated "
                        "minutes)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, metavar="N",
                   help=f"the firmware's DSM seed and the sim world's, 0 to 2**64 - 1 (default {DEFAULT_SEED}, the "
                        "generated firmware's)")
    p.add_argument("--emulator", metavar="SOCKET",
                   help="sim: the side channel of an emulated board (tinydsm/hil/board.py) whose link is --port: "
                        "the link runs on its emulated clock and the world moves by its motor pins, as in "
                        "tinydsm hil")
    p.add_argument("--settle-ms", type=int, default=defaults.SETTLE_MS, metavar="MS",
                   help=f"after an action's tau, wait this long before sending its pose (default {defaults.SETTLE_MS})")
    g = p.add_argument_group("aruco markers")
    g.add_argument("--dictionary", default=defaults.MARKER_DICTIONARY, metavar="NAME",
                   help=f"cv2.aruco dictionary (default {defaults.MARKER_DICTIONARY})")
    g.add_argument("--marker-id", type=int, default=defaults.MARKER_ID, metavar="ID",
                   help=f"the robot's marker (default {defaults.MARKER_ID})")
    g.add_argument("--marker-mm", type=float, default=defaults.MARKER_MM, metavar="MM",
                   help=f"its black square's side (default {defaults.MARKER_MM:g})")
    g.add_argument("--marker-height-mm", type=float, metavar="MM",
                   help="its height over the world marker's plane (default: measured over the first frames)")
    g.add_argument("--world-marker-id", type=int, metavar="ID",
                   help="a marker flat on the floor that fixes the arena frame (default: none, the first pose does)")
    g.add_argument("--world-marker-mm", type=float, default=defaults.WORLD_MARKER_MM, metavar="MM",
                   help=f"its side (default {defaults.WORLD_MARKER_MM:g})")
    at = ",".join(f"{v:g}" for v in defaults.WORLD_MARKER_POSE)  # as the option is written: X,Y,PSI
    g.add_argument("--world-marker-at", default=at, metavar="X,Y,PSI",
                   help=f"where the world marker lies in the arena, mm, mm, deg (default {at})")
    add_out(p, DEFAULT_OUT)
    sub = p.add_subparsers(dest="link_action", metavar="calibrate", parser_class=type(p))
    c = sub.add_parser("calibrate", help="calibrate the camera from a ChArUco board: the file --calibration reads",
                       description="calibrate the camera from a ChArUco board: the file --calibration reads")
    c.add_argument("--camera", type=int, default=0, metavar="N", help="the camera's index (default 0)")
    c.add_argument("--images", metavar="DIR", help="calibrate from these images of the board instead of a camera")
    c.add_argument("--views", type=int, default=20, metavar="N", help="views of the board to take (default 20)")
    squares = "x".join(map(str, defaults.BOARD_SQUARES))  # as the option is written: CxR
    c.add_argument("--squares", default=squares, metavar="CxR",
                   help=f"the board's squares across x down (default {squares})")
    c.add_argument("--square-mm", type=float, default=defaults.BOARD_SQUARE_MM, metavar="MM",
                   help=f"a square's side, measured (default {defaults.BOARD_SQUARE_MM:g})")
    c.add_argument("--marker-mm", type=float, default=defaults.BOARD_MARKER_MM, metavar="MM",
                   help=f"a marker's side, measured (default {defaults.BOARD_MARKER_MM:g})")
    c.add_argument("--dictionary", default=defaults.BOARD_DICTIONARY, metavar="NAME",
                   help=f"the board's markers (default {defaults.BOARD_DICTIONARY})")
    c.add_argument("--print-board", metavar="PNG", help="write the board to print (10 px/mm) and stop")
    c.add_argument("-o", "--out", default="camera.json", metavar="F", help="the calibration file (default camera.json)")
    c.set_defaults(_run=run_calibrate)


# -- tinydsm link -------------------------------------------------------------------------------


def _check_source(args: argparse.Namespace) -> None:
    """--source is one of SOURCES, and no option of another source is given: it would do nothing
    (a --file beside --source sim is no replay), so it is refused, as budget refuses one that
    does not apply."""
    from tinydsm.link.sources import SOURCES

    if args.source is None:
        raise UsageError("--source", None, f"required: one of {', '.join(SOURCES)}")
    if args.source not in SOURCES:
        raise UsageError("--source", args.source, f"unknown source; choose one of {', '.join(SOURCES)}")
    for option, value, goes in (("--emulator", args.emulator, ("sim",)), ("--file", args.file, ("replay",)),
                                ("--rate", args.rate, ("replay", "sim")), ("--calibration", args.calibration, ("aruco",)),
                                ("--world-marker-id", args.world_marker_id, ("aruco",)),
                                ("--marker-height-mm", args.marker_height_mm, ("aruco",))):
        if value is not None and args.source not in goes:
            raise UsageError(option, value, f"goes with --source {' or '.join(goes)} only")


def _source(args: argparse.Namespace, robot):
    """What makes the pose source of --source (its options checked by _check_source), and checks the rest of them."""
    from tinydsm.link.sources import ReplaySource

    if args.source == "replay":
        if args.file is None:
            raise UsageError("--file", None, "required with --source replay: a trace.jsonl or a CSV of t, x, y, psi")
        return lambda: ReplaySource(args.file)
    if args.source == "sim" and args.emulator is not None:
        from tinydsm.config.experiment import load_experiment
        from tinydsm.link.emulated import BoardClock, EmulatedSim

        if args.log_port not in (None, args.port):
            raise UsageError("--log-port", args.log_port, "an emulated board's log is on its link (--port)")
        if args.rate != int(args.rate):
            raise UsageError("--rate", args.rate, "with --emulator, must be a whole number of frames/s "
                                                  "(tinydsm hil's --rate)")
        check_frame_rate(int(args.rate), robot.pins.baud)  # as tinydsm hil bounds it
        experiment = load_experiment(None, minutes=args.minutes, seed=args.seed)
        return lambda: EmulatedSim(robot, experiment, int(args.rate), BoardClock(args.emulator))
    if args.source == "sim":
        from tinydsm.link.sim import SimSource

        return lambda: SimSource(robot, args.seed)
    from tinydsm.link.aruco import ArucoSource, MarkerSetup, require_cv2
    from tinydsm.link.calibration import CameraCalibration

    require_cv2()
    if args.calibration is None:
        raise UsageError("--calibration", None, "required with --source aruco (tinydsm link calibrate writes it)")
    cal = CameraCalibration.load(args.calibration)
    try:
        at = tuple(float(v) for v in args.world_marker_at.split(","))
    except ValueError:
        at = ()
    if len(at) != 3 or not all(math.isfinite(v) for v in at):
        raise UsageError("--world-marker-at", args.world_marker_at, "must be X,Y,PSI (mm, mm, deg), three finite "
                                                                    "numbers")
    for name in ("marker_mm", "world_marker_mm", "marker_height_mm"):
        value = getattr(args, name)
        if value is not None and not math.isfinite(value):
            raise UsageError(f"--{name.replace('_', '-')}", value, "must be a finite number (mm)")
        if value is not None:  # a height too: the robot's marker rides above the floor's
            positive(f"--{name.replace('_', '-')}", value)
    if args.marker_height_mm is not None and args.world_marker_id is None:  # the first pose's plane is the world's
        raise UsageError("--marker-height-mm", args.marker_height_mm, "goes with --world-marker-id only: without a "
                         "world marker the robot marker's own plane is the world's, at height 0")
    setup = MarkerSetup(dictionary=args.dictionary, robot_id=args.marker_id, robot_mm=args.marker_mm,
                        world_id=args.world_marker_id, world_mm=args.world_marker_mm, world_pose=at,
                        height_mm=args.marker_height_mm)
    return lambda: ArucoSource(args.camera, cal, setup)


def _progress_text(row: dict, counts) -> str:
    fit = " ".join(f"{name} {s['f']:.2f}" for name, s in row["skills"].items())
    return (f"step {row['step']} | {fit} | frames {counts.frames_accepted} accepted, {counts.frames_rejected} "
            f"rejected, {counts.lost} lost")


def run(args: argparse.Namespace) -> int:
    if args.link_action is not None:  # pragma: no cover - argparse routes calibrate to run_calibrate
        return run_calibrate(args)
    from tinydsm.link.port import open_port
    from tinydsm.link.session import Divergence, LinkSession, LinkSettings, SessionEnded
    from tinydsm.experiments.plots import plot_development
    from tinydsm.experiments.summary import format_summary, summarise

    check_counts(args)
    _check_source(args)  # before --rate takes its default
    if args.rate is None:  # an emulated board's is tinydsm hil's, any other source's a camera's
        args.rate = float(DEFAULT_RATE_HZ if args.emulator is not None else defaults.REPLAY_RATE_HZ)
    if not 0 <= args.rate <= 1000 or args.rate != args.rate:
        raise UsageError("--rate", args.rate, "must be from 0 to 1000 frames per second")
    if not 0 <= args.settle_ms <= 10_000:
        raise UsageError("--settle-ms", args.settle_ms, "must be from 0 to 10000")
    robot = robot_from(args, develops=True)
    if robot.firmware.log == "none" and args.emulator is None:  # an emulated board's log is the HIL build's
        raise ConfigError("firmware.log", "none", "the firmware prints no log, and tinydsm link follows its log: "
                                                  "generate it with log = \"usb\" (with --log-port) or \"link\"")
    make_source = _source(args, robot)
    if args.port is None:
        raise UsageError("--port", None, "required: the serial port of the robot's pose link (e.g. /dev/ttyUSB0)")
    if args.emulator is None:  # the ports must be where the config's firmware writes its log
        if robot.firmware.log == "usb" and args.log_port is None:
            raise UsageError("--log-port", None, "required: [firmware] log = \"usb\" prints the log on the board's "
                                                 "USB port (e.g. /dev/ttyACM0), not on --port; or generate the "
                                                 "firmware with log = \"link\"")
        if robot.firmware.log == "link" and args.log_port not in (None, args.port):
            raise UsageError("--log-port", args.log_port, "[firmware] log = \"link\" prints the log on --port: "
                                                          "leave --log-port out")
    baud = args.baud if args.baud is not None else robot.pins.baud
    with output_folder(args.out, "link", FILES) as stage:  # --out is checked before the port is opened
        source = make_source()
        port = open_port(args.port, baud)
        log_port = None if args.log_port in (None, args.port) else open_port(args.log_port, baud, "--log-port")
        settings = LinkSettings(settle_ms=args.settle_ms, rate_hz=args.rate)
        session = LinkSession(robot, port, source, seed=args.seed, settings=settings, log_port=log_port)
        rows: list[dict] = []
        end, why = "time", ""
        try:
            with progress(args.minutes, f"link {args.port}") as bar:
                def on_row(row: dict, s: LinkSession) -> None:
                    rows.append(row)
                    bar.update(row["t_end_ms"] / 60_000 - bar.n)
                    if "selected" in row:  # not a link timeout's row
                        bar.set_postfix_str(_progress_text(row, s.counts), refresh=False)

                end = session.run(args.minutes, on_row)
        except KeyboardInterrupt:
            timeout = f" ({session.boot['link_timeout_ms']} ms)" if session.boot is not None else ""
            print(f"tinydsm link: stopped sending; the firmware stops the motors after its link timeout{timeout}",
                  flush=True)
            raise
        except (SessionEnded, Divergence) as exc:  # the steps so far are written, exit 1
            end, why = ("diverged" if isinstance(exc, Divergence) else exc.end), str(exc)
        finally:
            source.close()
            port.close()
            if log_port is not None:
                log_port.close()
        steps = [r for r in rows if "selected" in r]  # the others: link timeouts
        if not steps and end == "time":  # every attempt timed out (a robot out of view): a result, as hil says it
            c = session.counts
            # frames sent and none good: what a radio at another baud than the firmware's gives
            hint = ": is --baud the firmware's, and --port its radio?" if c.frames_sent and not c.frames_accepted else ""
            print(f"tinydsm link: no step completed in {args.minutes:g} min: the firmware printed no step line, "
                  f"only {c.timeouts} timeout line{'s' if c.timeouts != 1 else ''} ({c.frames_sent} frames sent, "
                  f"{c.frames_accepted} accepted, {c.frames_rejected} rejected, {c.lost} readings lost){hint}; "
                  "nothing written", file=sys.stderr)
            return 1
        if not steps:
            from tinydsm.link.session import LinkError

            hint = f" (a firmware of another --seed than {args.seed}, or of another config?)" \
                if end == "diverged" else ""
            raise LinkError("--port", args.port, f"no step completed: {why or 'the source gave no pose'}{hint}")
        write_jsonl(stage / "trace.jsonl", rows)
        summary = summarise(robot, steps, seed=args.seed, minutes=rows[-1]["t_end_ms"] / 60_000)
        data = summary.to_json()
        data["link"] = {"source": args.source, "port": args.port, "baud": baud, "end": end, "why": why,
                        **vars(session.counts)}
        write_json(stage / "summary.json", data)
        plot_development(steps, [s.name for s in robot.skills], stage / "development.png",
                         f"{robot.name}: {robot.learner.kind}, linked ({args.source})",
                         f_threshold=q16_to_float(robot.im.f_threshold))
    out = Path(args.out)
    print(format_summary(summary, "link"))
    c = session.counts
    print(f"link: {c.frames_sent} frames sent, {c.frames_accepted} accepted, {c.frames_rejected} rejected, "
          f"{c.lost} readings lost, {c.timeouts} link timeouts")
    print(f"wrote {out / 'trace.jsonl'}, {out / 'summary.json'}, {out / 'development.png'}")
    if why:  # it ended early (SessionEnded, Divergence)
        print(f"tinydsm link: {why}")
        return 1
    return 0


# -- tinydsm link calibrate -----------------------------------------------------------------------


def run_calibrate(args: argparse.Namespace) -> int:
    from tinydsm.link.aruco import require_cv2
    from tinydsm.link.calibrate import MIN_VIEWS, BoardSpec, board_image, calibrate, capture
    from tinydsm.link.calibration import CameraCalibration

    if args.link_options:
        option, value = args.link_options[0]
        raise UsageError(option, value, "is an option of tinydsm link, given before calibrate, which ignores it: "
                                        "link calibrate's options follow the word calibrate")
    cv2 = require_cv2("--camera", args.camera)
    try:
        cols, rows = (int(v) for v in args.squares.lower().split("x"))
    except ValueError:
        raise UsageError("--squares", args.squares, "must be CxR, e.g. 7x5") from None
    for name in ("square_mm", "marker_mm"):
        positive(f"--{name.replace('_', '-')}", getattr(args, name))
    if not hasattr(cv2.aruco, args.dictionary) or not args.dictionary.startswith("DICT_"):
        raise UsageError("--dictionary", args.dictionary, "is not a cv2.aruco dictionary (e.g. DICT_5X5_100)")
    spec = BoardSpec(squares=(cols, rows), square_mm=args.square_mm, marker_mm=args.marker_mm,
                     dictionary=args.dictionary)
    spec.check()
    if args.print_board is not None:  # an empty one is refused, not taken for none (a calibration)
        if not args.print_board:
            raise UsageError("--print-board", args.print_board, "must name a file (a .png path)")
        path = Path(args.print_board)
        image = board_image(spec)
        try:  # encoded here, written below: a file OpenCV cannot open is one line with its reason, not its warning
            encoded, data = cv2.imencode(path.suffix, image)
        except cv2.error:  # no writer for the file's extension
            encoded = False
        if not encoded:
            raise UsageError("--print-board", args.print_board, "cannot be written (a .png path?)")
        write_whole("--print-board", args.print_board, data.tobytes())
        print(f"wrote {path}: print it at 254 dpi (10 px/mm), measure a square and a marker, and pass "
              "--square-mm and --marker-mm as measured")
        return 0
    positive("--views", args.views)
    if args.images is None and args.views < MIN_VIEWS:  # refused before the views are shown, not after
        raise UsageError("--views", args.views, f"must be at least {MIN_VIEWS}: a calibration needs that many")
    CameraCalibration.check_writable(args.out)  # before the views, which take minutes to show
    if args.images is not None:  # an empty one is refused, not taken for none (the camera) nor for "."
        folder = Path(args.images)
        if not args.images or not folder.is_dir():
            raise UsageError("--images", args.images, "is not a folder")
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg", ".bmp"))
        frames = [cv2.imread(str(f), cv2.IMREAD_GRAYSCALE) for f in files]
        if not frames or any(f is None for f in frames):
            raise UsageError("--images", args.images, "holds no readable image (.png, .jpg, .bmp)")
    else:
        with progress(args.views, f"calibrate camera {args.camera}", unit="views") as bar:
            frames = capture(args.camera, args.views, spec, on_view=lambda n: bar.update(1))
    cal = calibrate(frames, spec)
    cal.save(args.out)
    k = cal.camera_matrix
    print(f"tinydsm link calibrate: {cal.views} views, {cal.image_size[0]}x{cal.image_size[1]} px, "
          f"fx {k[0][0]:.1f} fy {k[1][1]:.1f} cx {k[0][2]:.1f} cy {k[1][2]:.1f}, reprojection error "
          f"{cal.rms_px:.3f} px")
    print(f"wrote {args.out}")
    return 0
