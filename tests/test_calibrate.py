"""The road calibration (compare.studies.calibrate, `python -m compare calibrate`): its runs
through compare.api.simulate, its resume after an interrupt or a full disk, and its output
directory. (The scoring by hand is in test_reproduce.py.)

Engine logic, not physics: apart from the first test the runs are a stand-in for
compare.api.simulate that answers at once, so a search of two points (2 x 69 runs at
--pairs-every 199) takes no time.
"""

import errno
import os
from types import SimpleNamespace

import numpy as np
import pytest

from firetruck_core import OutputGrid

from compare import api, cli
from compare.studies import calibrate
from helpers import disk_fills_after, one_line_error

SEARCH = ["calibrate", "--lambda", "20,30", "--v", "50", "--pairs-every", "199", "--quiet"]
PER_POINT = 23 * 3  # every parameter at levels 1, 2 and 100 %


@pytest.fixture
def runs(monkeypatch):
    """A stand-in for compare.api.simulate (an RMS that depends on the parameters) that
    counts its runs; `runs.stop_after = N` interrupts the N+1st, as Ctrl-C would."""
    counter = SimpleNamespace(n=0, stop_after=None)
    t = calibrate.GRID.times()

    def simulate(model, params, **options):
        if counter.stop_after is not None and counter.n >= counter.stop_after:
            raise KeyboardInterrupt
        counter.n += 1
        level = params["m"] / 7200 + params["k_rs"] / 4e5 + params["lambda"] / 20
        return SimpleNamespace(ok=True, body_acceleration=np.sin(t) * level)

    monkeypatch.setattr(api, "simulate", simulate)
    return counter


def point_files(out):
    return sorted(p.name for p in (out / calibrate.POINTS).iterdir())


def test_a_point_is_the_analytic_model_run_at_its_defaults(monkeypatch):
    """The truth: analytic_model.simulate with the point's settings, as run_point called it
    before it went through compare.api (record shortened to 11 s, two parameters)."""
    from analytic_model import Settings, simulate
    from firetruck_core import nominal, rms_of

    grid = OutputGrid(t_end=11.0)
    monkeypatch.setattr(calibrate, "GRID", grid)
    monkeypatch.setattr(calibrate, "NAMES", ("k_rs", "s_rs"))
    point = calibrate.Point(0.02, 20.0, 60.0, gravity=True, rear_road="zero-before-delay")
    data = calibrate.run_point(point, 199, 100_000)
    base = nominal().replace({"A": 0.02, "lambda": 20.0, "v": 60.0})
    settings = Settings(gravity=True, rear_road="zero-before-delay", max_steps=100_000, grid=grid)
    assert sorted(data["rms"]) == sorted(f"{p}:{lvl}" for p in ("k_rs", "s_rs")
                                         for lvl in (1, 2, 100))
    for key, rms in data["rms"].items():
        name, lvl = key.split(":")
        r = simulate(base.replace({name: base[name] * int(lvl) / 100}), settings)
        expected = [rms_of(grid.times(), r.body_acceleration, t0)
                    for t0 in calibrate.T_STARTS] if r.ok else None
        assert rms == expected, key  # bit for bit


def test_an_interrupt_keeps_the_finished_points_and_the_same_command_resumes(
        tmp_path, runs, capsys):
    out = tmp_path / "cal"
    runs.stop_after = PER_POINT + 10  # inside the second point
    assert cli.main([*SEARCH, "--out", str(out)]) == cli.EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert err == (f"interrupted: finished points are kept in {out / calibrate.POINTS}; "
                   "rerun the same command to resume\n")
    assert point_files(out) == ["A0.02_lambda20_v50_nogravity_as-written_K199_S100000.json"]
    runs.n, runs.stop_after = 0, None
    assert cli.main([*SEARCH, "--out", str(out)]) == cli.EXIT_OK
    assert runs.n == PER_POINT  # the second point only
    assert len(point_files(out)) == 2
    page = capsys.readouterr().out
    assert page.startswith("# Road calibration") and "| 0.02 | 30 | 50 |" in page


def test_a_full_disk_is_exit_3_and_keeps_the_finished_points(tmp_path, runs, capsys):
    out = tmp_path / "cal"
    with pytest.MonkeyPatch.context() as disk:
        disk_fills_after(disk, 1)  # the first point's file; then the disk is full
        assert cli.main([*SEARCH, "--out", str(out)]) == cli.EXIT_STORE_WRITE
    err = capsys.readouterr().err
    one_line_error(err)
    assert os.strerror(errno.ENOSPC) in err and "lambda30" in err
    assert "finished points are kept" in err and runs.n == 2 * PER_POINT
    assert point_files(out) == ["A0.02_lambda20_v50_nogravity_as-written_K199_S100000.json"]
    assert cli.main([*SEARCH, "--out", str(out)]) == cli.EXIT_OK  # space again
    assert runs.n == 3 * PER_POINT


@pytest.mark.parametrize("where, code", [("", cli.EXIT_BAD_INPUT), (" ", cli.EXIT_BAD_INPUT),
                                         ("file", cli.EXIT_BAD_INPUT),
                                         ("file/cal", cli.EXIT_BAD_INPUT),
                                         ("/proc/firetruck-cal", cli.EXIT_STORE_WRITE),
                                         ("/proc/self", cli.EXIT_STORE_WRITE)])
def test_an_unusable_out_is_one_line_before_any_run(tmp_path, monkeypatch, runs, capsys,
                                                    where, code):
    monkeypatch.chdir(tmp_path)  # an empty --out must not mean this directory
    (tmp_path / "file").write_text("not a directory")
    assert cli.main([*SEARCH, "--out", where]) == code
    one_line_error(capsys.readouterr().err)
    assert runs.n == 0 and sorted(p.name for p in tmp_path.iterdir()) == ["file"]
    assert (tmp_path / "file").read_text() == "not a directory"


def test_a_damaged_point_file_is_rerun_or_refused(tmp_path, runs, capsys):
    out = tmp_path / "cal"
    (out / calibrate.POINTS).mkdir(parents=True)
    ours = out / calibrate.POINTS / "A0.02_lambda20_v50_nogravity_as-written_K199_S100000.json"
    ours.write_text('{"point": {"A": 0.02')  # cut short: a point of this search, rerun
    assert cli.main([*SEARCH, "--out", str(out)]) == cli.EXIT_OK
    assert runs.n == 2 * PER_POINT and calibrate.read_point(ours, 199, 100_000) is not None
    capsys.readouterr()
    other = out / calibrate.POINTS / "A0.02_lambda99_v50_nogravity_as-written_K199_S100000.json"
    other.write_text("[]")  # not of this search: it would be in the landscape, refused
    runs.n = 0
    assert cli.main([*SEARCH, "--out", str(out)]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    one_line_error(err)
    assert str(other) in err and runs.n == 0


@pytest.mark.parametrize("blocked", [calibrate.PAGE, calibrate.TABLE, calibrate.FIGURE])
def test_a_result_file_that_cannot_be_written_is_one_line_exit_3(tmp_path, runs, capsys,
                                                                 blocked):
    out = tmp_path / "cal"
    (out / blocked).mkdir(parents=True)  # a directory where the file goes
    assert cli.main([*SEARCH, "--out", str(out)]) == cli.EXIT_STORE_WRITE
    err = capsys.readouterr().err
    one_line_error(err)
    assert f"cannot write {out / blocked}: it is a directory" in err
    assert len(point_files(out)) == 2  # the points are kept: the same command resumes


def test_a_point_made_with_another_max_steps_is_not_reused(tmp_path, runs):
    """The step budget is in a point file's name (its failed runs depend on it): a search
    with another --max-steps runs its points again, the same one reuses them; a file named
    before the name held it counts where its record's max_steps is the one asked for."""
    out = tmp_path / "cal"
    assert cli.main([*SEARCH, "--out", str(out)]) == cli.EXIT_OK  # default --max-steps 100000
    assert runs.n == 2 * PER_POINT
    assert point_files(out) == [f"A0.02_lambda{x}_v50_nogravity_as-written_K199_S100000.json"
                                for x in (20, 30)]
    runs.n = 0
    assert cli.main([*SEARCH, "--max-steps", "5000", "--out", str(out)]) == cli.EXIT_OK
    assert runs.n == 2 * PER_POINT  # not the 100000-step points
    runs.n = 0
    assert cli.main([*SEARCH, "--max-steps", "5000", "--out", str(out)]) == cli.EXIT_OK
    assert runs.n == 0  # resumed: nothing to run
    # the old name (docs/calibration's points): used for its own max_steps only
    points = out / calibrate.POINTS
    for x in (20, 30):
        new = points / f"A0.02_lambda{x}_v50_nogravity_as-written_K199_S100000.json"
        new.rename(points / f"A0.02_lambda{x}_v50_nogravity_as-written_K199.json")
    assert cli.main([*SEARCH, "--out", str(out)]) == cli.EXIT_OK
    assert runs.n == 0
