"""Interrupts are interrupts everywhere: inside an Exudyn solve, serial or pooled, during
start-up, and a second signal while the first is being handled.

The truth for the signal tests is the table of the same sweep run without interruption
(apart from wall_s): an interrupted run leaves no row, and the resume fills in the rest.
"""

import functools
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from firetruck_core.parameters import nominal
from compare import cli
from compare import store
from mbs_model.truck import SolveFailed, Truck
from helpers import wait_for_first_flush, without_timing

def sigint_as_in_a_terminal():
    """A test run started in the background (`cmd &` in a script) inherits SIGINT ignored, and
    the sweep keeps a signal ignored at its start: restore it, as a terminal has it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


# 40 MBS runs near nominal at accuracy 1e-4 (0.15-0.45 s each): the first save comes after
# 2 s, with runs left on any machine, so the signal after it comes before the end.
MBS = ["sweep", "--model", "mbs", "--params", "m", "--levels", "95:134", "--accuracy", "1e-4",
       "--quiet"]
MBS_RUNS = 40


class Interrupting:
    """A force-law value that raises `exc` when the law computes with it, as a signal
    handler would in the middle of a Python user function."""

    def __init__(self, exc):
        self.exc = exc

    def __mul__(self, other):
        raise self.exc

    __rmul__ = __mul__


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), SystemExit(1)])
def test_an_interrupt_inside_an_exudyn_solve_propagates_as_keyboard_interrupt(exc):
    truck = Truck("python")
    truck.set_parameters(nominal())
    truck.P["A"] = Interrupting(exc)  # read by the tire law at every evaluation
    with pytest.raises(KeyboardInterrupt) as raised:
        truck.run("RK44", 1e-3, 0.1, 0.01)
    assert raised.value.__cause__ is not None  # Exudyn wrapped it; we unwrapped it


def test_an_error_inside_an_exudyn_solve_is_still_a_failed_run():
    truck = Truck("python")
    truck.set_parameters(nominal())
    truck.P["A"] = Interrupting(ValueError("a broken force law"))
    with pytest.raises(SolveFailed, match="a broken force law"):
        truck.run("RK44", 1e-3, 0.1, 0.01)


@functools.lru_cache(maxsize=None)
def uninterrupted() -> str:
    directory = Path(tempfile.mkdtemp(prefix="mbs-reference-")) / "store"
    assert cli.main([*MBS, "--out", str(directory)]) == cli.EXIT_OK
    return without_timing((directory / store.RESULTS).read_text())


@pytest.mark.slow
@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_mbs_runs_stops_the_sweep_and_the_resume_is_the_same_table(
        tmp_path, signum, jobs):
    out = tmp_path / "s"
    proc = subprocess.Popen([sys.executable, "-m", "compare", *MBS, "--jobs", str(jobs),
                             "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=sigint_as_in_a_terminal)
    wait_for_first_flush(proc, out, timeout_s=180)
    assert proc.poll() is None, "the sweep ended before the signal"
    if signum == signal.SIGINT:
        os.killpg(proc.pid, signum)  # Ctrl-C: the whole process group, workers too
    else:
        proc.send_signal(signum)  # kill, a batch scheduler: the sweep process only
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == cli.EXIT_INTERRUPTED, err
    assert err.startswith("interrupted:") and "Traceback" not in err, err
    saved = store.read_rows(out)
    assert 0 < len(saved) < MBS_RUNS
    assert all(r["status"] == "ok" for r in saved)  # the interrupted run left no row
    assert cli.main([*MBS, "--out", str(out)]) == cli.EXIT_OK
    assert without_timing((out / store.RESULTS).read_text()) == uninterrupted()


def _mapped(pid: int, name: str) -> bool:
    try:
        return name in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def test_ctrl_c_during_start_up_is_exit_130_without_a_traceback(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "compare", "sweep", "--params", "m",
                             "--levels", "99:100", "--quiet", "--out", str(tmp_path / "s")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=sigint_as_in_a_terminal)
    deadline = time.time() + 60
    while not _mapped(proc.pid, "numba") and proc.poll() is None and time.time() < deadline:
        time.sleep(0.002)  # until it is importing numba: the middle of the start-up
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == cli.EXIT_INTERRUPTED, err
    assert err == "interrupted\n" and out == ""
    assert not (tmp_path / "s").exists()  # it was still starting: nothing written


def test_a_second_sigterm_while_stopping_exits_130(tmp_path):
    out = tmp_path / "s"
    proc = subprocess.Popen([sys.executable, "-m", "compare", "sweep", "--params", "m_f,m_r",
                             "--levels", "1:200", "--jobs", "2", "--quiet", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wait_for_first_flush(proc, out, timeout_s=120)
    assert proc.poll() is None, "the sweep ended before the signal"
    while proc.poll() is None:  # SIGTERM again and again, until it has gone
        proc.send_signal(signal.SIGTERM)
        time.sleep(0.01)
    err = proc.stderr.read()
    assert proc.returncode == cli.EXIT_INTERRUPTED, err
    assert err.startswith("interrupted") and "Traceback" not in err, err
    assert "interrupted again (SIGTERM): exiting now" in err  # the second one did it
    assert 0 < len(store.read_rows(out)) < 400  # the last complete table


def test_a_signal_ignored_at_start_stays_ignored():
    from compare.cli import interrupts

    before = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as in a background job
    try:
        previous = interrupts.install()
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL  # handled
        interrupts.restore(previous)
        assert signal.getsignal(signal.SIGTERM) is previous[signal.SIGTERM]
    finally:
        signal.signal(signal.SIGINT, before)
