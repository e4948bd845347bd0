"""Faults and abuse: kill -9 mid-sweep, damaged stores, crawling and hanging runs,
crashing workers, determinism, unwritable or full output directories.

Engine logic, not physics: plans are small, and where the physics is not the
point the record is 2 s (the `small_plan` fixture). Crashes and hangs come from the
task functions of the `faults` fixture (tests/conftest.py: importable by spawned workers).
"""

import csv
import functools
import io
import json
import random
import subprocess
import sys
import time

import pytest

from compare import cli

from compare import store

from compare.engine import sweep
from compare.engine.executors import executor_factory
from compare.engine.plan import Plan
from compare.engine import studies as engine_studies
from compare.engine.sweep import run_sweep
from helpers import disk_fills_after


# -- kill -9 at random moments ------------------------------------------------

@pytest.mark.slow
def test_kill_9_at_random_moments_then_resume(tmp_path, processes, results, without_timing):
    # 600 runs: more than six attempts of at most 3.5 s can finish on an idle machine, so the
    # sweep is still running at every kill (a smaller plan finished first and left < 5 kills).
    args = ["sweep", "--params", "m_f,k_rt,c_ft", "--levels", "1:200", "--quiet"]
    reference = tmp_path / "whole"
    assert cli.main([*args, "--out", str(reference)]) == cli.EXIT_OK

    cut, rng = tmp_path / "cut", random.Random(20250612)
    kills, saved = 0, [0]
    for attempt in range(12):
        jobs = ["--jobs", "2"] if attempt % 2 else []  # serial and pooled sweeps alike
        proc = subprocess.Popen([sys.executable, "-m", "compare", *args, *jobs, "--out", str(cut)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.2, 3.5))  # start-up, mid-run, mid-write: anywhere
        workers = processes.children(proc.pid)
        if proc.poll() is not None:
            break  # it finished first
        proc.kill()  # SIGKILL: no cleanup at all
        proc.wait()
        kills += 1
        if (cut / store.PROVENANCE).exists():
            rows = store.read_rows(cut)  # strict: every row on disk is whole and unique
            assert len(rows) >= saved[-1]  # a kill never loses saved rows
            saved.append(len(rows))
        deadline = time.time() + 10  # orphaned pool workers notice and exit
        while any(processes.alive(w) for w in workers) and time.time() < deadline:
            time.sleep(0.1)
        assert not any(processes.alive(w) for w in workers), \
            "pool workers outlived the killed sweep"
        if kills == 6:
            break
    assert kills >= 5
    assert cli.main([*args, "--out", str(cut)]) == cli.EXIT_OK
    assert len(store.read_rows(cut)) == 600  # none lost, none twice (read_rows refuses twice)
    assert without_timing(results(cut)) == without_timing(results(reference))


def test_sigterm_saves_what_finished_and_exits_130(tmp_path, wait_for_first_flush):
    # The whole study: it cannot finish before the signal, however fast the machine.
    proc = subprocess.Popen([sys.executable, "-m", "compare", "sweep", "--quiet",
                             "--out", str(tmp_path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wait_for_first_flush(proc, tmp_path)
    proc.terminate()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == cli.EXIT_INTERRUPTED and err.startswith("interrupted:")
    saved = store.read_rows(tmp_path)
    session, = store.read_provenance(tmp_path)["sessions"]
    assert session["interrupted"] and session["new_runs"] == len(saved) < 4600


# -- damaged stores -----------------------------------------------------------

def test_damaged_rows_are_rerun_never_trusted(tmp_path, small_plan, results, without_timing):
    whole = run_sweep(small_plan, tmp_path)
    good = results(tmp_path)
    lines = good.splitlines(keepends=True)  # header, then m at 50..150, k_rt at 50..150
    lines[1] = lines[1].replace(",ok,", ",failed,")  # still parses: caught by its check
    cells = lines[2].split(",")
    cells[5] = cells[5][:-1] + ("1" if cells[5][-1] != "1" else "2")  # one digit of an rms
    lines[2] = ",".join(cells)
    lines[3] = "\x00\x00\x00\x00\n"  # a block of zeros
    lines[6] = lines[6] + lines[6]  # twice: neither copy is trusted
    lines[-1] = lines[-1][:-5]  # torn in its last column, no newline
    (tmp_path / store.RESULTS).write_text("".join(lines))

    with pytest.raises(store.StoreError, match="line 2: not a valid row"):
        store.read_rows(tmp_path)  # the report refuses the store while it holds them

    again = run_sweep(small_plan, tmp_path)
    assert again.new == 5  # m at 50, 75, 100; k_rt at 50 (twice) and 150
    assert len(again.rejected) == 6
    assert any("check does not match" in r for r in again.rejected)
    assert any("appears twice" in r for r in again.rejected)
    assert without_timing(results(tmp_path)) == without_timing(good)
    assert [r["rms"] for r in again.rows] == [r["rms"] for r in whole.rows]


def test_sweep_cli_warns_about_rows_it_reruns(tmp_path, capsys):
    args = ["sweep", "--params", "m_f", "--levels", "99:100", "--quiet", "--out", str(tmp_path)]
    assert cli.main(args) == cli.EXIT_OK
    with open(tmp_path / store.RESULTS, "a") as f:
        f.write("analytic,small-angle,m_f,99,1,2")  # a torn append
    capsys.readouterr()
    assert cli.main(args) == cli.EXIT_OK
    err = capsys.readouterr().err
    assert err.startswith("warning: 1 row(s)") and "line 4" in err


@pytest.mark.parametrize("damage, message", [
    (lambda d: (d / store.PROVENANCE).write_text('{"format": "firetruck-oat sw'), "invalid JSON"),
    (lambda d: (d / store.PROVENANCE).write_text("[]"), "not a sweep provenance file"),
    (lambda d: (d / store.RESULTS).write_text("model,kinematics,param\n"), "unexpected header"),
    (lambda d: (d / store.RESULTS).write_bytes(b""), "unexpected header"),
])
def test_a_damaged_header_or_provenance_refuses_the_store(tmp_path, capsys, damage, message,
                                                           one_line_error):
    args = ["sweep", "--params", "m_f", "--levels", "99:100", "--quiet", "--out", str(tmp_path)]
    assert cli.main(args) == cli.EXIT_OK
    damage(tmp_path)
    capsys.readouterr()
    assert cli.main(args) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    one_line_error(err)
    assert message in err


def as_format_1(directory, n_rows: int, with_check: bool, results) -> None:
    """Turn a store into one as the format 1 code wrote it: no error_estimate column, checks
    over the cells only (`with_check`) or no check column and no engine record in its
    sessions (the code before the check column)."""
    prov = json.loads((directory / store.PROVENANCE).read_text())
    prov["format"] = store.FORMAT_1
    if not with_check:
        prov["sessions"] = [{"started": s["started"], "finished": s["finished"],
                             "new_runs": s["new_runs"]} for s in prov["sessions"]]
    (directory / store.PROVENANCE).write_text(json.dumps(prov))
    rows = list(csv.DictReader(io.StringIO(results(directory))))[:n_rows]
    header = [*store.COLUMNS_1, "check"] if with_check else list(store.COLUMNS_1)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        r = {"kinematics": prov["plan"]["kinematics"][r["model"]], **r}  # format 1 had it
        cells = {c: r[c] for c in store.COLUMNS_1}
        w.writerow([*cells.values(), *([store.check(cells, None, store.COLUMNS_1)]
                                       if with_check else [])])
    (directory / store.RESULTS).write_text(out.getvalue())


@pytest.mark.parametrize("with_check", [False, True])
def test_a_format_1_store_is_resumed_and_upgraded(tmp_path, with_check, small_plan, results):
    whole = run_sweep(small_plan, tmp_path)
    as_format_1(tmp_path, 5, with_check, results)
    assert len(store.read_rows(tmp_path)) == 5  # readable as it is (the report)
    resumed = run_sweep(small_plan, tmp_path)
    assert resumed.new == 5 and not resumed.rejected
    assert [r["rms"] for r in store.read_rows(tmp_path)] == [r["rms"] for r in whole.rows]
    # rewritten, checked, in format 2: its rows have no metrics, so it stays rms-only
    assert results(tmp_path).splitlines()[0] == ",".join(store.COLUMNS_2)
    prov = store.read_provenance(tmp_path)
    assert prov["format"] == store.FORMAT_2 and prov["upgraded"][0]["from"] == store.FORMAT_1


# -- runs that crawl or hang --------------------------------------------------

def test_budgets_stop_crawling_runs_and_are_part_of_the_plan(tmp_path, capsys):
    # s_rs at 1 % of nominal crawls at a tiny step from the start.
    args = ["sweep", "--params", "s_rs", "--levels", "1:101:50", "--quiet", "--max-steps", "20000",
            "--hard-wall-s", "30", "--out", str(tmp_path / "steps")]
    assert cli.main(args) == cli.EXIT_OK
    rows = store.read_rows(tmp_path / "steps")
    assert [r["status"] for r in rows] == ["failed", "ok", "ok"]
    assert rows[0]["reason"].startswith("step budget exceeded") and rows[0]["rms"] is None
    prov = store.read_provenance(tmp_path / "steps")
    assert prov["plan"]["options"]["max_steps"] == 20000
    assert prov["settings"]["analytic"]["max_steps"] == 20000
    assert prov["sessions"][0]["hard_wall_s"] == 30  # how it ran, not what it is

    capsys.readouterr()
    assert cli.main([*args[:-4], "--max-steps", "30000", *args[-4:]]) == cli.EXIT_BAD_INPUT
    assert "max_steps" in capsys.readouterr().err  # a different budget is a different sweep

    # The wall budget is checked between 5 s chunks of simulated time.
    assert cli.main(["sweep", "--params", "m_f", "--levels", "99:100", "--quiet",
                     "--max-wall-s", "1e-9", "--out", str(tmp_path / "wall")]) == cli.EXIT_FAILED
    rows = store.read_rows(tmp_path / "wall")
    assert all(r["reason"].startswith("wall-time budget exceeded") for r in rows)


def test_mbs_budgets_are_part_of_the_plan_record():
    record = Plan(models=("mbs",), options={"max_steps": 7, "max_wall_s": 9.0}).record()
    assert record["settings"]["mbs"]["max_steps"] == 7
    assert record["settings"]["mbs"]["max_wall_s"] == 9.0


def test_a_run_that_hangs_in_a_worker_is_killed_at_the_hard_wall_limit(tmp_path, small_plan,
                                                                        faults):
    serial = run_sweep(small_plan, tmp_path / "serial")
    # 6 s: well above a worker's start-up (imports), which the clock may include.
    hung = run_sweep(small_plan, tmp_path / "hung", make_executor=executor_factory(2),
                     task_fn=faults.hang_on_bad, hard_wall_s=6.0)
    bad = [r for r in hung.rows if r["status"] == "failed"]
    assert [(r["param"], r["level_pct"]) for r in bad] == [faults.BAD]
    assert bad[0]["reason"] == "exceeded hard wall limit of 6 s (worker killed)"
    assert hung.worker_deaths == 1
    others = [r["rms"] for r in hung.rows if r is not bad[0]]
    assert others == [r["rms"] for r in serial.rows if (r["param"], r["level_pct"]) !=
                      faults.BAD]
    assert store.read_provenance(tmp_path / "hung")["sessions"][0]["pools_replaced"] == 1


def test_the_default_hard_wall_limit_leaves_room_for_the_model_budget(small_plan):
    assert sweep.default_hard_wall_s(small_plan) == 2 * 600 + 60
    assert sweep.default_hard_wall_s(Plan(params=("m",), levels=(1, 2),
                                          options={"max_wall_s": 5.0})) == 70


# -- workers that crash -------------------------------------------------------

@pytest.mark.parametrize("fault, code", [("exit_on_bad", "exit code 3"),
                                         ("segfault_on_bad", "-11 (SIGSEGV)")])
def test_a_worker_crash_is_a_failed_row_and_the_sweep_goes_on(tmp_path, small_plan, faults,
                                                              fault, code):
    task_fn = getattr(faults, fault)
    serial = run_sweep(small_plan, tmp_path / "serial")
    crashed = run_sweep(small_plan, tmp_path / "crash", make_executor=executor_factory(2),
                        task_fn=task_fn, max_pending=4)
    bad = [r for r in crashed.rows if r["status"] == "failed"]
    assert [(r["param"], r["level_pct"]) for r in bad] == [faults.BAD]
    assert code in bad[0]["reason"] and bad[0]["reason"].startswith("worker process died")
    assert bad[0]["rms"] is None
    # In flight with others, then alone: two pools lost, never more.
    assert crashed.worker_deaths == 2
    good = [(r["param"], r["level_pct"], r["rms"]) for r in crashed.rows if r is not bad[0]]
    assert good == [(r["param"], r["level_pct"], r["rms"]) for r in serial.rows
                    if (r["param"], r["level_pct"]) != faults.BAD]
    # A resume does not run the culprit again: it is a result.
    assert run_sweep(small_plan, tmp_path / "crash", make_executor=executor_factory(2),
                     task_fn=task_fn).new == 0


# -- determinism --------------------------------------------------------------

def test_the_same_plan_gives_byte_identical_results_serial_or_parallel(tmp_path, small_plan,
                                                                       results, without_timing):
    run_sweep(small_plan, tmp_path / "a")
    run_sweep(small_plan, tmp_path / "b")
    run_sweep(small_plan, tmp_path / "pool", make_executor=executor_factory(2), max_pending=3)
    a = results(tmp_path / "a")
    assert a != without_timing(a)  # the timing column was really there
    assert without_timing(results(tmp_path / "b")) == without_timing(a)
    assert without_timing(results(tmp_path / "pool")) == without_timing(a)


# -- unwritable or full output directory --------------------------------------

def test_an_unusable_out_directory_is_one_line_exit_2(tmp_path, one_line_error):
    a_file = tmp_path / "file"
    a_file.write_text("not a directory")
    for out in (a_file / "store", a_file):
        done = subprocess.run([sys.executable, "-m", "compare", "sweep", "--params", "m_f",
                               "--levels", "99:100", "--quiet", "--out", str(out)],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == cli.EXIT_BAD_INPUT, done.stderr
        one_line_error(done.stderr)
        assert "cannot create the store" in done.stderr and done.stdout == ""
    assert a_file.read_text() == "not a directory"


def test_a_full_disk_mid_sweep_is_exit_3_and_claims_nothing_partial(tmp_path, monkeypatch,
                                                                    capsys, one_line_error):
    args = ["sweep", "--params", "m_f", "--levels", "1:40", "--quiet", "--out", str(tmp_path)]
    monkeypatch.setattr(engine_studies, "run_sweep", functools.partial(run_sweep, flush_s=0.1))
    disk_fills_after(monkeypatch, 3)  # provenance, empty table, one flush; then full
    assert cli.main(args) == cli.EXIT_STORE_WRITE
    err = capsys.readouterr().err
    one_line_error(err)
    assert "No space left on device" in err and "results.csv" in err
    kept = store.read_rows(tmp_path)  # the last complete table, every row whole
    assert 0 < len(kept) < 40
    assert store.read_provenance(tmp_path)["sessions"] == []  # no session claimed
    assert sorted(p.name for p in tmp_path.iterdir()) == [store.PROVENANCE, store.RESULTS]

    monkeypatch.undo()  # space again: the same command resumes
    assert cli.main(args) == cli.EXIT_OK
    assert len(store.read_rows(tmp_path)) == 40
    assert json.loads((tmp_path / store.PROVENANCE).read_text())["sessions"][0]["new_runs"] \
        == 40 - len(kept)


def test_a_full_disk_at_the_start_runs_nothing(tmp_path, monkeypatch, capsys, one_line_error):
    disk_fills_after(monkeypatch, 0)
    code = cli.main(["sweep", "--params", "m_f", "--levels", "99:100", "--quiet",
                     "--out", str(tmp_path / "s")])
    assert code == cli.EXIT_STORE_WRITE
    err = capsys.readouterr().err
    one_line_error(err)
    assert "provenance.json" in err and "No space left" in err
    assert list((tmp_path / "s").iterdir()) == []  # no temporary file left behind
