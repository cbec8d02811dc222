"""commands/stops.py in-process: SIGTERM raised as Terminated, once; what the handlers are after."""

from __future__ import annotations

import os
import signal
import time

import pytest

from tinydsm.cli.commands import stops


@pytest.fixture
def handlers(monkeypatch):
    """Whatever a test does to the handlers, the test process gets its own back."""
    saved = {sig: signal.getsignal(sig) for sig in stops.STOPS}
    monkeypatch.setattr(stops, "_signalled", False)
    yield
    for sig, handler in saved.items():
        signal.signal(sig, handler)


@pytest.mark.parametrize("sig, raised", [(signal.SIGTERM, stops.Terminated), (signal.SIGINT, KeyboardInterrupt)])
def test_the_first_signal_raises_and_every_later_one_is_ignored_for_good(handlers, sig, raised):
    with pytest.raises(raised):
        with stops.stop_signals():
            os.kill(os.getpid(), sig)
            time.sleep(5)  # the handler raises at once
    assert all(signal.getsignal(s) is signal.SIG_IGN for s in stops.STOPS)  # not restored
    os.kill(os.getpid(), signal.SIGINT)  # ignored: nothing happens
    os.kill(os.getpid(), signal.SIGTERM)


def test_terminated_is_a_keyboard_interrupt_so_every_ctrl_c_clean_up_runs_for_it():
    assert issubclass(stops.Terminated, KeyboardInterrupt)


def test_a_keyboard_interrupt_raised_by_code_restores_the_handlers(handlers):
    before = {s: signal.getsignal(s) for s in stops.STOPS}
    with pytest.raises(KeyboardInterrupt):
        with stops.stop_signals():
            raise KeyboardInterrupt
    assert {s: signal.getsignal(s) for s in stops.STOPS} == before


def test_a_signal_ignored_from_the_start_stays_ignored(handlers):
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # as `nohup` or a shell's background job starts us
    with stops.stop_signals():
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
        os.kill(os.getpid(), signal.SIGINT)  # nothing happens


def test_work_that_must_not_be_split_completes_through_a_signal(handlers):
    with stops.stop_signals():
        with stops.stops_ignored():
            os.kill(os.getpid(), signal.SIGTERM)
            done = True
        assert done and signal.getsignal(signal.SIGTERM) is not signal.SIG_IGN  # handled again after


@pytest.mark.parametrize("exc, code, word", [(stops.Terminated(), 143, "terminated"),
                                             (KeyboardInterrupt(), 130, "interrupted")])
def test_the_line_and_status_of_a_stopped_command(capsys, exc, code, word):
    assert stops.report_stop(exc, "tinydsm run") == code
    assert capsys.readouterr().err == f"tinydsm run: {word}; nothing written\n"
