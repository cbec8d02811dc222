import sys

from tinydsm.cli.commands.stops import report_stop, settle, stop_signals

try:
    with stop_signals():  # first, so that a signal during the imports stops the command cleanly too
        from tinydsm.cli import main

        code = main()
        settle()  # its exit status is decided
except KeyboardInterrupt as exc:  # came before main() took over: nothing was started
    code = report_stop(exc, "tinydsm")
sys.exit(code)
