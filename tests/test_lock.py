"""Concurrent writers of one store: the lock (flock, holder named, stale lock taken over), the
report of a store being written, and merge-on-write where no lock can be had.

Engine logic, not physics. The truth is the table an uninterrupted single sweep writes: with
two writers nothing may be lost, nothing twice, nothing of another sweep.
"""

import json
import os
import socket
import subprocess
import sys
import time

import pytest

from firetruck_core.parameters import nominal
from firetruck_core.response import OutputGrid
from compare import cli
from compare import store
from compare.engine.plan import Plan
from compare.engine.sweep import run_sweep
from helpers import one_line_error, wait_for_first_flush, without_timing

SHORT = {"grid": OutputGrid(t_end=2.0)}
PLAN = Plan(params=("m", "k_rt"), levels=(50, 75, 100, 125, 150), options=SHORT)
# Long enough to be still running while the test looks at it (300 full runs, 6 s or more).
LONG = ["sweep", "--params", "m_f,m_r", "--levels", "1:150", "--quiet"]
COPIES = ["sweep", "--params", "m_f", "--levels", "1:150", "--quiet"]  # 150 runs, twice

# Runs `python -m compare ARGV` on a file system without flock (every flock fails ENOLCK).
NO_FLOCK = ("import errno, fcntl, os, runpy, sys\n"
            "def flock(fd, op): raise OSError(errno.ENOLCK, os.strerror(errno.ENOLCK))\n"
            "fcntl.flock = flock\n"
            "sys.argv = ['compare', *sys.argv[1:]]\n"
            "runpy.run_module('compare', run_name='__main__')\n")


def sweep_process(argv, out, *, flock=True):
    prefix = ["-m", "compare"] if flock else ["-c", NO_FLOCK]
    return subprocess.Popen([sys.executable, *prefix, *argv, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def test_a_second_writer_in_this_process_is_refused_naming_the_holder(tmp_path):
    with store.locked(tmp_path) as lock:
        assert lock.problem is None and lock.stale is None
        with pytest.raises(store.StoreLocked, match=f"pid {os.getpid()}") as refused:
            store.acquire(tmp_path)
        assert f"host {socket.gethostname()}" in str(refused.value)
        assert store.writer(tmp_path)["pid"] == os.getpid()  # what the report sees
    assert store.writer(tmp_path) is None
    assert not (tmp_path / store.LOCK).exists()  # released and removed
    with store.locked(tmp_path):  # free again
        pass


def test_a_lock_left_by_a_dead_holder_is_taken_over_and_recorded(tmp_path):
    dead = {"host": socket.gethostname(), "pid": 999999999, "started": "2026-01-01T00:00:00"}
    (tmp_path / store.LOCK).write_text(json.dumps(dead))  # the file, but nobody holds it
    assert store.writer(tmp_path) is None
    result = run_sweep(PLAN, tmp_path)
    assert result.stale_lock == dead
    assert store.read_provenance(tmp_path)["sessions"][-1]["stale_lock"] == dead


def test_a_second_sweep_is_refused_the_report_says_in_progress_and_a_kill_leaves_a_stale_lock(
        tmp_path, capsys):
    out = tmp_path / "s"
    proc = sweep_process(LONG, out)
    try:
        wait_for_first_flush(proc, out, timeout_s=120)
        assert proc.poll() is None, "the sweep ended before the test could look at it"
        holder = f"host {socket.gethostname()}, pid {proc.pid}, started "
        capsys.readouterr()
        for other in ([], ["--set", "A=0.03"]):  # the same sweep, or another: the lock first
            assert cli.main([*LONG, *other, "--out", str(out)]) == cli.EXIT_BAD_INPUT
            err = capsys.readouterr().err
            one_line_error(err)
            assert "is being written by another sweep" in err and holder in err

        assert cli.main(["report", str(out), "--json"]) == cli.EXIT_OK
        done = capsys.readouterr()
        assert done.err.startswith("note: a sweep is writing into") and holder in done.err
        got = json.loads(done.out)
        assert got["in_progress"]["pid"] == proc.pid and got["missing_runs"] > 0
        assert "**In progress**" in (out / "report.md").read_text()
    finally:
        proc.kill()  # SIGKILL: the kernel releases the lock, the holder info stays
        proc.wait()
    assert json.loads((out / store.LOCK).read_text())["pid"] == proc.pid
    assert cli.main([*LONG, "--out", str(out)]) == cli.EXIT_OK
    assert store.read_provenance(out)["sessions"][-1]["stale_lock"]["pid"] == proc.pid
    assert len(store.read_rows(out)) == 300


def test_a_writer_merges_what_another_saved(tmp_path):
    run_sweep(PLAN, tmp_path)
    whole = store.read_rows(tmp_path)
    record = PLAN.record()
    mine, theirs = whole[:4], whole[4:]
    (tmp_path / store.RESULTS).write_text(store.format_rows(theirs, record))  # saved by another
    assert store.write_rows(tmp_path, mine, record) == store.sort_rows(whole, record)
    assert store.read_rows(tmp_path) == store.sort_rows(whole, record)  # nothing lost


def test_a_writer_whose_store_became_another_sweep_writes_nothing(tmp_path):
    run_sweep(PLAN, tmp_path)
    before = (tmp_path / store.RESULTS).read_text()
    other = Plan(params=PLAN.params, levels=PLAN.levels, options=SHORT,
                 base=nominal().replace(A=0.03))
    with pytest.raises(store.StoreError, match="now holds a different sweep"):
        store.write_rows(tmp_path, [], other.record())
    assert (tmp_path / store.RESULTS).read_text() == before


@pytest.mark.slow
def test_without_a_lock_two_copies_of_one_sweep_lose_nothing(tmp_path):
    # The case: a second copy started later, killed after the first finished, used
    # to leave only what it had in memory.
    whole = tmp_path / "whole"
    assert cli.main([*COPIES, "--out", str(whole)]) == cli.EXIT_OK
    out = tmp_path / "s"
    first = sweep_process(COPIES, out, flock=False)
    wait_for_first_flush(first, out, timeout_s=120)
    second = sweep_process(COPIES, out, flock=False)
    try:
        _, err = first.communicate(timeout=600)
        assert first.returncode == cli.EXIT_OK, err
        assert "warning: the store was not locked" in err and "No locks available" in err
        time.sleep(2.5)  # the second saves (merging) at least once more
    finally:
        second.kill()
        second.wait()
    assert without_timing((out / store.RESULTS).read_text()) == \
        without_timing((whole / store.RESULTS).read_text())  # read_rows-strict: all, once
    assert store.read_provenance(out)["sessions"][0]["lock"].startswith("unavailable: flock")


def test_without_a_lock_two_different_sweeps_never_mix(tmp_path):
    out = tmp_path / "s"
    args = ["sweep", "--params", "m_f", "--levels", "1:40", "--quiet"]
    procs = [sweep_process([*args, "--set", f"A={a}"], out, flock=False) for a in (0.02, 0.03)]
    codes, errs = zip(*[(p.wait(timeout=600), p.stderr.read()) for p in procs])
    assert sorted(codes) == [cli.EXIT_OK, cli.EXIT_BAD_INPUT], errs
    loser = errs[codes.index(cli.EXIT_BAD_INPUT)]
    assert "different sweep" in loser and loser.count("\n") == 1  # (after the lock warning)
    winner_a = 0.02 if codes[0] == cli.EXIT_OK else 0.03
    prov = store.read_provenance(out)
    assert prov["parameter_set"]["values"]["A"] == winner_a
    assert len(store.read_rows(out)) == 40  # every row checked against that sweep
