"""The ride-comfort page (compare.studies.ride, `python -m compare ride`)."""

import json
import math
import subprocess
import sys

import pytest

from compare.studies import ride
from firetruck_core.metrics import comfort

LINEAR = {name: 1.0 for name in ("s_fs", "s_rs", "s_ft", "s_rt", "d_fs", "d_rs")}


def test_a_linear_truck_on_the_next_class_feels_twice_the_acceleration():
    """Truth: one class up multiplies the displacement PSD by 4, so the same seed gives the
    same profile times 2; a linear truck (small-angle kinematics, every exponent 1) answers
    with exactly twice the response, so every metric doubles."""
    runs = ride.comfort_runs(["analytic"], classes="AB", speeds=(40, 80), seeds=1, base=LINEAR)
    by = {(r["class"], r["v"]): r for r in runs}
    for v in (40, 80):
        for metric in ("rms", "rms_wk", "vdv_wk", "peak"):
            assert by[("B", v)][metric] / by[("A", v)][metric] == pytest.approx(2.0, rel=1e-6)


@pytest.mark.slow
def test_the_page_from_the_command_line(tmp_path):
    out = tmp_path / "ride"
    argv = [sys.executable, "-m", "compare", "ride", "--out", str(out), "--model", "analytic",
            "--classes", "AC", "--speeds", "40:80:40", "--seeds", "2", "--oat-levels",
            "50:150:50", "--quiet"]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    page = (out / ride.PAGE).read_text()
    data = json.loads((out / ride.DATA).read_text())
    assert (out / ride.SPEED_FIGURE).stat().st_size > 0
    assert (out / ride.RANKING_FIGURE).stat().st_size > 0
    # every cell of the table is the mean over the seeds of the stored runs
    for c in "AC":
        for v in (40, 80):
            values = [r["rms_wk"] for r in data["runs"] if (r["class"], r["v"]) == (c, v)]
            cell = data["comfort"]["rms_wk"]["analytic"][c][str(v)]
            assert len(values) == 2 and cell["mean"] == pytest.approx(sum(values) / 2, rel=1e-12)
            assert data["bands"]["analytic"][c][str(v)] == comfort(cell["mean"])
            assert f"{cell['mean']:.3g}" in page
    # the two OAT rankings rank the same 21 parameters (A and lambda belong to the sine)
    for output, x in data["oat"]["outputs"].items():
        rankings = [r["ranking"] for r in x["roads"].values()]
        assert sorted(rankings[0]) == sorted(rankings[1]) and len(rankings[0]) == 21
        assert "A" not in rankings[0] and "lambda" not in rankings[0]
        rho = x["correlation"]["spearman"]
        assert math.isfinite(rho) and -1 <= rho <= 1
        assert f"`{output}` Spearman {rho:.2f}" in page


@pytest.mark.parametrize("flag, value, message", [
    ("--classes", "AZ", "ISO 8608 classes A-H"),
    ("--speeds", "0:20:10", "'v'"),
    ("--speeds", "fast", "START:STOP:STEP"),
    ("--seeds", "0", "at least 1"),
    ("--oat-levels", "0:10:5", "levels"),
])
def test_bad_ride_options_are_one_line_exit_2(tmp_path, flag, value, message):
    done = subprocess.run([sys.executable, "-m", "compare", "ride", "--out", str(tmp_path),
                           flag, value], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1


# -- the comfort study through the engine: stores, resume, count, faults -------------------
#
# Engine logic, not physics: the records are 6 s (the RMS over the last second), set on
# ride.GRID, which the comfort stores' plans carry (to pool workers too).

import errno
import functools
import os

from firetruck_core import OutputGrid
from firetruck_core.road import RoadSpec

from compare import api, cli, store
from compare.engine import models as engine_models
from compare.engine import studies as engine_studies
from compare.engine.sweep import run_sweep
from helpers import disk_fills_after, one_line_error

SHORT = OutputGrid(t_end=6.0)
# 2 classes x 1 seed x 3 speeds of the analytic model: 2 stores of 3 runs
SMALL = ["ride", "--model", "analytic", "--classes", "AC", "--speeds", "40:60:10", "--seeds", "1",
         "--oat-model", "none"]


@pytest.fixture
def short(monkeypatch):
    monkeypatch.setattr(ride, "GRID", SHORT)


@pytest.fixture
def runs(monkeypatch):
    """Counts the runs made in this process; `runs.stop_after = N` interrupts the N+1st (as
    Ctrl-C would, inside the run)."""
    real = engine_models.evaluate
    counter = type("Runs", (), {"n": 0, "stop_after": None})()

    def evaluate(model, point):
        if counter.stop_after is not None and counter.n >= counter.stop_after:
            raise KeyboardInterrupt
        counter.n += 1
        return real(model, point)

    monkeypatch.setattr(engine_models, "evaluate", evaluate)
    return counter


def comfort_sessions(out):
    return {d.name: [s["new_runs"] for s in store.read_provenance(d)["sessions"]]
            for d in sorted((out / ride.COMFORT_DIR).iterdir())
            if (d / store.PROVENANCE).exists()}


def test_the_comfort_records_are_the_store_rows_and_the_speeds_exact(tmp_path, short):
    """Each record is the row of its model's store for its class and seed; the store's v is
    the speed itself (levels in percent of 1 km/h), so the run is simulate's at that speed."""
    records = ride.comfort_runs(["analytic"], classes="C", speeds=(7, 55), seeds=1,
                                out=tmp_path)
    rows = store.read_rows(ride.comfort_store(tmp_path, "analytic", "C", 0))
    assert [(r["level_pct"], r["value"]) for r in rows] == [(700, 7.0), (5500, 55.0)]
    for record, row in zip(records, rows):
        assert record["v"] == row["value"] and record["rms_wk"] == row["rms_wk"]
        alone = api.simulate("analytic", {"v": float(record["v"])}, grid=SHORT,
                             road=RoadSpec("iso8608", road_class="C", seed=0),
                             rms_t_start=ride.RMS_T_START)
        assert alone.metrics == {k: record[k] for k in alone.metrics}  # bit for bit
    one = ride.comfort_runs(["analytic"], classes="C", speeds=(40,), seeds=1,
                            out=tmp_path / "one")  # an OAT needs two levels: one is added
    assert [r["v"] for r in one] == [40]
    assert [r["level_pct"] for r in store.read_rows(
        ride.comfort_store(tmp_path / "one", "analytic", "C", 0))] == [4000, 4001]


def test_the_run_count_comes_first_then_a_rerun_runs_nothing(tmp_path, short, runs, capsys):
    out = tmp_path / "ride"
    assert cli.main([*SMALL, "--out", str(out)]) == cli.EXIT_OK
    first = capsys.readouterr().out.splitlines()[0]
    assert first == ("ride: 6 runs (comfort: 1 model x 2 classes x 1 seed x 3 speeds = 6, "
                     "OAT: none); those already in the stores are not rerun")
    assert runs.n == 6 and comfort_sessions(out) == {"analytic-A-seed0": [3],
                                                     "analytic-C-seed0": [3]}
    data = json.loads((out / ride.DATA).read_text())
    assert cli.main([*SMALL, "--out", str(out), "--quiet"]) == cli.EXIT_OK
    assert runs.n == 6  # all six were in the stores
    assert json.loads((out / ride.DATA).read_text())["runs"] == data["runs"]


def test_an_interrupt_keeps_the_finished_runs_and_the_same_command_resumes(
        tmp_path, short, runs, capsys):
    reference = tmp_path / "whole"
    assert cli.main([*SMALL, "--quiet", "--out", str(reference)]) == cli.EXIT_OK
    out, runs.n, runs.stop_after = tmp_path / "cut", 0, 4  # the 2nd store's 2nd run
    assert cli.main([*SMALL, "--quiet", "--out", str(out)]) == cli.EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert err.startswith(f"interrupted: finished runs are saved in {out}") and \
        err.count("\n") == 1
    assert comfort_sessions(out) == {"analytic-A-seed0": [3], "analytic-C-seed0": [1]}
    assert not (out / ride.PAGE).exists()
    runs.n, runs.stop_after = 0, None
    assert cli.main([*SMALL, "--quiet", "--out", str(out)]) == cli.EXIT_OK
    assert runs.n == 2  # only what was missing
    whole, resumed = (json.loads((d / ride.DATA).read_text()) for d in (reference, out))
    assert resumed["runs"] == whole["runs"] and resumed["comfort"] == whole["comfort"]


@pytest.mark.parametrize("flag, value, message", [
    ("--jobs", "0", "--jobs 0: need at least 1"),
    ("--seeds", "101", "at most 100"),
    ("--speeds", "500:2000:500", "at most 1000 km/h"),
    ("--oat-levels", "5", "levels"),
])
def test_options_are_refused_before_any_run_or_file(tmp_path, runs, capsys, flag, value,
                                                    message):
    out = tmp_path / "never"
    assert cli.main([*SMALL, "--out", str(out), flag, value]) == cli.EXIT_BAD_INPUT
    captured = capsys.readouterr()
    one_line_error(captured.err)
    assert message in captured.err and captured.out == ""  # refused before the count
    assert runs.n == 0 and not out.exists()


def test_a_store_of_other_speeds_is_refused_before_any_run(tmp_path, short, runs, capsys):
    out = tmp_path / "ride"
    assert cli.main([*SMALL, "--quiet", "--out", str(out)]) == cli.EXIT_OK
    runs.n = 0
    other = [*SMALL[:5], "--speeds", "30:60:10", *SMALL[7:]]
    assert cli.main([*other, "--quiet", "--out", str(out)]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    one_line_error(err)
    assert "other speeds" in err and "plan levels differ" in err and runs.n == 0


def test_a_store_another_ride_is_writing_is_refused(tmp_path, short, runs, capsys):
    out = tmp_path / "ride"
    directory = ride.comfort_store(out, "analytic", "A", 0)
    directory.mkdir(parents=True)
    with store.locked(directory):
        assert cli.main([*SMALL, "--quiet", "--out", str(out)]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    one_line_error(err)
    assert "is being written by another sweep" in err and runs.n == 0


def test_ride_jobs_runs_the_comfort_study_in_worker_processes(tmp_path, short):
    out = tmp_path / "ride"
    args = ["ride", "--model", "analytic", "--classes", "C", "--speeds", "40:50:10",
            "--seeds", "1", "--oat-model", "none", "--quiet", "--jobs", "2", "--out", str(out)]
    assert cli.main(args) == cli.EXIT_OK
    session, = store.read_provenance(ride.comfort_store(out, "analytic", "C", 0))["sessions"]
    assert session["executor"] == "ProcessPoolExecutor" and session["new_runs"] == 2


@pytest.mark.parametrize("where", ["file", "under a file", "empty"])
def test_an_out_that_is_no_directory_is_one_line_exit_2(tmp_path, runs, capsys, where):
    a_file = tmp_path / "file"
    a_file.write_text("not a directory")
    out = {"file": str(a_file), "under a file": str(a_file / "ride"), "empty": ""}[where]
    assert cli.main([*SMALL, "--out", out]) == cli.EXIT_BAD_INPUT
    one_line_error(capsys.readouterr().err)
    assert a_file.read_text() == "not a directory" and runs.n == 0


@pytest.mark.parametrize("out", ["/proc/firetruck-ride", "/proc/self"])
def test_an_out_that_cannot_be_written_is_one_line_exit_3_before_any_run(runs, capsys, out):
    assert cli.main([*SMALL, "--quiet", "--out", out]) == cli.EXIT_STORE_WRITE
    err = capsys.readouterr().err
    one_line_error(err)
    assert "cannot create the directory" in err and runs.n == 0


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only directory")
def test_an_unwritable_out_is_one_line_exit_3_before_any_run(tmp_path, runs, capsys):
    out = tmp_path / "ride"
    out.mkdir()
    out.chmod(0o555)
    try:
        assert cli.main([*SMALL, "--quiet", "--out", str(out)]) == cli.EXIT_STORE_WRITE
    finally:
        out.chmod(0o755)
    one_line_error(capsys.readouterr().err)
    assert runs.n == 0


def test_a_full_disk_mid_study_is_exit_3_and_the_same_command_resumes(
        tmp_path, short, runs, monkeypatch, capsys):
    out = tmp_path / "ride"
    monkeypatch.setattr(engine_studies, "run_sweep", functools.partial(run_sweep, flush_s=1e9))
    with pytest.MonkeyPatch.context() as disk:
        # the first store's provenance, empty table, table and session; then the disk is full
        disk_fills_after(disk, 4)
        assert cli.main([*SMALL, "--quiet", "--out", str(out)]) == cli.EXIT_STORE_WRITE
    err = capsys.readouterr().err
    one_line_error(err)
    assert os.strerror(errno.ENOSPC) in err and "rerun the same command to resume" in err
    assert comfort_sessions(out) == {"analytic-A-seed0": [3]} and runs.n == 3
    assert cli.main([*SMALL, "--quiet", "--out", str(out)]) == cli.EXIT_OK  # space again
    assert comfort_sessions(out) == {"analytic-A-seed0": [3], "analytic-C-seed0": [3]}
    assert runs.n == 6


@pytest.mark.parametrize("blocked", [ride.DATA, ride.SPEED_FIGURE, ride.PAGE])
def test_a_page_file_that_cannot_be_written_is_one_line_exit_3(tmp_path, short, capsys,
                                                               blocked):
    out = tmp_path / "ride"
    (out / blocked).mkdir(parents=True)  # a directory where the file goes
    assert cli.main([*SMALL, "--quiet", "--out", str(out)]) == cli.EXIT_STORE_WRITE
    err = capsys.readouterr().err
    one_line_error(err)
    assert f"cannot write {out / blocked}: it is a directory" in err
    assert not any(p.name.endswith(".tmp") for p in out.iterdir())


def test_sigterm_keeps_the_finished_runs_and_exits_130(tmp_path, wait_for_first_flush):
    # 81 speeds of 50 s records (about 40 s): the first save comes after 2 s, runs left
    out = tmp_path / "ride"
    proc = subprocess.Popen([sys.executable, "-m", "compare", "ride", "--model", "analytic",
                             "--classes", "C", "--speeds", "20:100:1", "--seeds", "1",
                             "--oat-model", "none", "--quiet", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    directory = ride.comfort_store(out, "analytic", "C", 0)
    wait_for_first_flush(proc, directory)
    proc.terminate()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == cli.EXIT_INTERRUPTED, err
    assert err == (f"interrupted: finished runs are saved in {out}; rerun the same command "
                   "to resume\n")
    saved = store.read_rows(directory)
    session, = store.read_provenance(directory)["sessions"]
    assert session["interrupted"] and session["new_runs"] == len(saved) < 81
