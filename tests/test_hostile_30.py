"""Issue #30, the rest of the hostile pass: model lists, global designs, modes, roads and
stores. Each test reproduces one case of the issue (it failed before its fix) and names its
truth; most are a refusal in one line naming the option, or the exit code the faults page
(docs/faults.md) gives the case.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import analytic_model.modes
from compare import cli
from compare import store
from firetruck_core.modes import compare_modes
from helpers import one_line_error

TESTS = Path(__file__).parent
ROOT = TESTS.parent
LINEAR = ["--model", "models_for_tests:linear", "--quiet"]


def run(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def refused(argv, capsys, what, code=cli.EXIT_BAD_INPUT):
    got, out, err = run(argv, capsys)
    assert got == code, (got, out, err)
    one_line_error(err)
    assert what in err, err
    return err


def python_m_compare(*argv, **kwargs):
    """`python -m compare ARGV` in a child process (the tests' models importable)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), str(ROOT)])}
    return subprocess.run([sys.executable, "-m", "compare", *argv], capture_output=True,
                          text=True, env=env, cwd=ROOT, timeout=300, **kwargs)


# -- global designs: groups, sizes, ranges ------------------------------------------------

def test_a_group_named_like_an_ungrouped_parameter_is_refused(tmp_path, capsys):
    """Truth: the group x3 = [x2] would absorb the ungrouped x3 into x2's group (it was
    {"mass": [x1], "x3": [x2, x3]}, exit 0); as 'x1=x2;x2=x1' is refused."""
    refused(["gsa", "--method", "sobol", *LINEAR, "--params", "x1,x2,x3",
             "--groups", "mass=x1;x3=x2", "--samples", "8", "--out", str(tmp_path / "g")],
            capsys, "group 'x3' has the name of parameter 'x3', which is not in it")
    assert not (tmp_path / "g").exists()


def test_a_group_named_after_its_own_member_is_kept(tmp_path, capsys):
    """Truth: x3 = [x2, x3] names the group after one of its own members: no parameter is
    absorbed, the grouping is what was asked."""
    code, _, err = run(["gsa", "--method", "sobol", *LINEAR, "--params", "x1,x2,x3",
                        "--groups", "x3=x2,x3", "--samples", "8", "--out", str(tmp_path)],
                       capsys)
    assert code == cli.EXIT_OK, err
    assert store.read_provenance(tmp_path)["design"]["groups"] == ["x1", "x3", "x3"]


@pytest.mark.parametrize("size, message", [
    (["--method", "sobol", "--samples", "-1"], "--samples -1: must be a whole number >= 1"),
    (["--method", "sobol", "--samples", "0"], "--samples 0: must be a whole number >= 1"),
    (["--method", "morris", "--trajectories", "0"],
     "--trajectories 0: must be a whole number >= 1")])
def test_design_sizes_name_the_option(tmp_path, capsys, size, message):
    """Truth: the option given on the command line (it was the Python argument name)."""
    refused(["gsa", *size, *LINEAR, "--out", str(tmp_path / "s")], capsys, message)


@pytest.mark.parametrize("argv", [["--range", "-50:150"], ["--range=-50:150"]])
def test_a_range_starting_with_a_minus_is_a_value(tmp_path, capsys, argv):
    """Truth: the range's own check (LOW >= 0), not argparse's 'expected one argument'."""
    refused(["gsa", "--method", "sobol", *argv, *LINEAR, "--samples", "8",
             "--out", str(tmp_path / "r")], capsys,
            "--range '-50:150': need 0 <= LOW < HIGH")


def test_a_negative_level_is_a_value(tmp_path, capsys):
    refused(["sweep", "--levels", "-5:10:1", "--quiet", "--out", str(tmp_path / "l")],
            capsys, "--levels '-5:10:1': need 1 <= START")


# -- modes ----------------------------------------------------------------------------------

@pytest.mark.parametrize("model", ["analytic", pytest.param("mbs", marks=pytest.mark.slow)])
@pytest.mark.parametrize("point", ["s_rt=0.01", "s_fs=1e300", "b=1e300"])
def test_modes_without_a_usable_linearisation_are_refused(capsys, model, point):
    """Truth: s_rt = 0.01 under gravity has a static tire deflection of ~1e-200 m (W / k)
    ** 100, so its tangent stiffness and frequency (it printed 2.4e62 Hz) are round-off;
    s_fs = 1e300 has no equilibrium in floating point (a traceback), b = 1e300 overflows
    the matrices (a RuntimeWarning, then 'array must not contain infs or NaNs')."""
    err = refused(["modes", "--model", model, "--gravity", "--set", point], capsys,
                  "no usable linearisation at this point")
    assert "Warning" not in err


def test_modes_of_a_nominal_point_are_usable():
    """Truth: the nominal modes (0.96 to 8.72 Hz, a spread of 82 in omega^2) pass the
    conditioning check: it refuses round-off, not the truck."""
    r = analytic_model.modes.modes(gravity=True)
    assert 0.9 < r["frequencies_hz"][0] < r["frequencies_hz"][-1] < 9.0


def test_modes_of_both_models_exit_1_when_they_disagree(capsys, monkeypatch):
    """Truth: an MBS whose frequencies are 1 % off the analytic model's (the modes as the
    analytic model gives them, scaled), beyond the 0.1 % agreement; the same pair unscaled
    agrees (exit 0)."""
    from compare.engine import models

    def modes(model, params, gravity):
        r = analytic_model.modes.modes(params, gravity=gravity)
        if model == "mbs":
            r = {**r, "frequencies_hz": [1.01 * f for f in r["frequencies_hz"]]}
        return r

    monkeypatch.setattr(models, "modes", modes)
    code, out, err = run(["modes", "--gravity"], capsys)
    assert code == cli.EXIT_FAILED, (out, err)
    assert "the models disagree" in err
    code, out, err = run(["modes", "--gravity", "--json"], capsys)
    assert code == cli.EXIT_FAILED and "the models disagree" in err
    assert set(json.loads(out)) == {"analytic", "mbs"}
    a = analytic_model.modes.modes(gravity=True)
    assert compare_modes(a, a)["agree"]


# -- OAT of a parameter whose base is 0 -------------------------------------------------

def test_a_sweep_of_a_parameter_whose_base_is_0_is_refused(tmp_path, capsys):
    """Truth: level / 100 x 0 = 0 at every level (it ran c_ft at 0 three times and called
    it "not sensitive"); sweep has no range in the parameter's units, so the message says
    how: a nonzero base, or gsa's --bounds."""
    refused(["sweep", "--set", "c_ft=0", "--params", "c_ft,m", "--levels", "50:150:50",
             "--quiet", "--out", str(tmp_path / "s")], capsys,
            "parameter 'c_ft' has base value 0, so every level in percent of it is 0")
    assert not (tmp_path / "s").exists()


# -- models that misbehave -------------------------------------------------------------------

@pytest.mark.parametrize("argv", [["simulate"], ["sweep", "--levels", "50:100:50"]])
def test_a_model_whose_parameters_raise_is_refused_in_one_line(tmp_path, capsys, argv):
    """Truth: the model's own KeyError, named with the model (it was a traceback)."""
    refused([*argv, "--model", "models_hostile:raising_parameters",
             *(["--out", str(tmp_path / "s")] if argv[0] == "sweep" else [])], capsys,
            "reading its `parameters` raised KeyError")


def test_the_api_refuses_a_model_whose_parameters_raise_naming_it():
    """Truth: the model object's own KeyError (it propagated from hasattr as a KeyError)."""
    import compare
    import models_hostile

    with pytest.raises(ValueError, match="reading its `parameters` raised KeyError"):
        compare.OAT(models=(models_hostile.raising_parameters,), levels=(50, 100)).plan()


@pytest.mark.parametrize("argv", [["simulate"], ["sweep", "--levels", "50:100:50"]])
def test_a_model_that_closes_stdout_cannot_take_the_tools_output(tmp_path, argv):
    """Truth: the model closes file descriptor 1 during its run (it was EBADF, a traceback).
    A model runs with its standard output pointed elsewhere (compare.engine.guard), so what
    it closes is its own: the tool prints its result, exit 0, and a sweep's runs are in
    the store."""
    out = ["--out", str(tmp_path / "s")] if argv[0] == "sweep" else []
    proc = python_m_compare(*argv, "--model", "models_hostile:closes_stdout", *out)
    assert proc.returncode == cli.EXIT_OK, proc.stderr
    assert "Traceback" not in proc.stderr
    if out:
        assert len(store.read_rows(tmp_path / "s")) == 2
    else:
        assert proc.stdout.strip() == "models_hostile:closes_stdout: output 1"


def test_a_models_sys_exit_3_in_simulate_is_a_failed_run(capsys):
    """Truth: exit 3 is the tool's "cannot write"; the model's sys.exit(3) is its run
    failing (exit 1, saying so)."""
    code, out, err = run(["simulate", "--model", "models_hostile:exits_3"], capsys)
    assert code == cli.EXIT_FAILED, err
    assert "FAILED" in out and "sys.exit(3)" in out and "Traceback" not in err


def test_a_series_of_another_length_is_a_failed_rung_not_bad_usage(capsys):
    """Truth: series_10's y has 10 samples on an 11-sample time grid, a fault of the model
    (it was "operands could not be broadcast", exit 2); series_11 against itself passes."""
    code, out, err = run(["verify", "--model", "models_hostile:series_11,"
                          "models_hostile:series_10"], capsys)
    assert code == cli.EXIT_FAILED, err
    assert "FAIL  series" in out and "shapes (11,) and (10,)" in out
    code, out, _ = run(["verify", "--model", "models_hostile:series_11,"
                        "models_hostile:series_11"], capsys)
    assert "PASS  series" in out


# -- --out: symbolic links, a read-only file system ------------------------------------------

@pytest.mark.parametrize("link, what", [
    ("loop", "it is a symbolic link to loop, which does not exist"),
    ("dangling", "which does not exist (a loop or a dangling link)"),
    ("loop/sub", "a loop of symbolic links")])
def test_an_out_that_is_a_broken_symlink_says_so(tmp_path, capsys, link, what):
    """Truth: the links made here (it said "File exists")."""
    (tmp_path / "loop").symlink_to("loop")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere" / "x")
    refused(["sweep", *LINEAR, "--levels", "50:100:50", "--out", str(tmp_path / link)],
            capsys, what)
    assert not (tmp_path / "nowhere").exists()


def test_a_read_only_file_system_is_exit_3_for_a_new_store_as_for_an_existing(
        tmp_path, capsys, monkeypatch):
    """Truth: mkdir failing with EROFS (as on a read-only mount; measured there: exit 3
    for both, with `mount -o ro`) is "cannot write", exit 3, as every write into an
    existing store on it (it was exit 2 for a new store)."""
    import errno
    import pathlib

    def read_only(self, *args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(self))

    monkeypatch.setattr(pathlib.Path, "mkdir", read_only)
    refused(["sweep", *LINEAR, "--levels", "50:100:50", "--out", str(tmp_path / "new")],
            capsys, "Read-only file system", code=cli.EXIT_STORE_WRITE)


# -- a CSV road shorter than the record ---------------------------------------------------------

@pytest.fixture
def short_road(tmp_path):
    """A profile from -20 to 99.95 m: the nominal record (50 s at 50 km/h) drives 694 m."""
    s = np.arange(-20.0, 100.0, 0.05)
    path = tmp_path / "short.csv"
    path.write_text("distance_m,elevation_m\n"
                    + "".join(f"{x:.4f},{0.01 * np.sin(x):.6f}\n" for x in s))
    return path


def test_a_csv_road_shorter_than_the_record_is_refused_before_the_first_run(
        tmp_path, capsys, short_road):
    """Truth: v t_end = 50/3.6 m/s x 50 s = 694.4 m > 99.95 m, so every run would fail
    (it failed them all and, with --quiet, said nothing); refused in one line, even with
    --quiet, before the store exists."""
    err = refused(["sweep", "--road", f"csv:{short_road}", "--params", "m",
                   "--levels", "99:100", "--quiet", "--out", str(tmp_path / "s")], capsys,
                  "the road profile covers s = -20..99.95 m; this run needs")
    assert "--road" in err and not (tmp_path / "s").exists()


def test_the_api_refuses_a_short_road_before_writing(tmp_path, short_road):
    import compare
    from firetruck_core.road import parse_road

    study = compare.OAT(params=["m"], levels=(99, 100),
                        options={"road": parse_road(f"csv:{short_road}")})
    with pytest.raises(compare.api.ArgumentError, match="this run needs"):
        study.run(tmp_path / "s", progress=False)
    assert not (tmp_path / "s").exists()


def test_an_error_estimate_of_minus_1_is_none_on_every_surface(tmp_path, capsys):
    """Truth: the store's rule (an estimate is a finite number >= 0, else none): -1.0 is no
    estimate in the store and in `simulate --json` alike (it printed -1.0)."""
    code, out, _ = run(["simulate", "--model", "models_hostile:negative_estimate", "--json"],
                       capsys)
    assert code == cli.EXIT_OK
    assert json.loads(out)["runs"]["models_hostile:negative_estimate"]["error_estimate"] is None
    code, _, err = run(["sweep", "--model", "models_hostile:negative_estimate", "--levels",
                        "50:100:50", "--quiet", "--out", str(tmp_path)], capsys)
    assert code == cli.EXIT_OK, err
    assert [r["error_estimate"] for r in store.read_rows(tmp_path)] == [None, None]


# -- report: outputs near the largest float, many parameters ------------------------------------

def test_a_report_of_outputs_near_1e308_is_drawn_and_its_si_is_finite(tmp_path, capsys):
    """Truth: huge = 1e308 x: its outputs at 50, 100, 150 % are 5e307, 1e308, 1.5e308, so
    SI = 100 x (relative change) / 50 = 2 and 1 (it was inf, 100 x 5e307 overflowing), and
    the figures are drawn (it was "arange: cannot compute length", exit 2)."""
    assert run(["sweep", "--model", "models_hostile:huge", "--levels", "50:150:50",
                "--quiet", "--out", str(tmp_path)], capsys)[0] == cli.EXIT_OK
    code, out, err = run(["report", str(tmp_path), "--json", "--dpi", "30"], capsys)
    assert code == cli.EXIT_OK, err
    assert "Warning" not in err
    assert json.loads(out)["models"]["models_hostile:huge"]["x"]["si_worst"] == \
        pytest.approx(2.0, rel=1e-12)
    assert (tmp_path / "output.png").stat().st_size > 0  # named by its output (issue 29)


def test_the_figures_of_many_parameters_show_the_most_sensitive_and_say_so(tmp_path, capsys):
    """Truth: wide_100's SI of x_i is proportional to i + 1, so the 24 panels drawn are
    x99..x76; the figure stays 6 panels high (it was 25 rows, 10500 px at 150 dpi) and its
    title says how many were left out."""
    import matplotlib.image

    from compare.reports import oat, oat_figures

    assert run(["sweep", "--model", "models_hostile:wide_100", "--levels", "99:100",
                "--quiet", "--out", str(tmp_path)], capsys)[0] == cli.EXIT_OK
    report = oat.build(tmp_path, "output")
    assert oat_figures.shown_params(report) == [f"x{i}" for i in range(99, 75, -1)]
    fig = oat_figures.rms_figure(report)
    assert len([ax for ax in fig.axes if ax.get_visible()]) == oat_figures.MAX_PANELS
    assert "the 24 most sensitive of 100 parameters" in fig._suptitle.get_text()
    assert "76 left out" in fig._suptitle.get_text()
    assert run(["report", str(tmp_path), "--dpi", "150"], capsys)[0] == cli.EXIT_OK
    for name in ("output.png", "si.png"):  # the figure named by its output (issue 29)
        height, width = matplotlib.image.imread(tmp_path / name).shape[:2]
        assert height <= 6 * 2.8 * 150 + 1 and width <= 4 * 3.4 * 150 + 1


# -- runs failed by a changed input ---------------------------------------------------------------

def test_runs_failed_by_a_road_edited_mid_sweep_are_rerun_once_it_is_restored(
        tmp_path, capsys, monkeypatch):
    """Truth: the road file's content. It is edited after the first run and restored after
    the sweep: the runs that read the edited file failed saying so, and the same command
    then reruns exactly those (it ran nothing and kept them failed for ever), ending with
    every run ok, as a sweep on the unedited file."""
    import analytic_model

    road = tmp_path / "road.csv"
    s = np.arange(-20.0, 800.0, 0.05)
    road.write_text("distance_m,elevation_m\n"
                    + "".join(f"{x:.2f},{0.02 * np.sin(2 * np.pi * x / 15):.6f}\n" for x in s))
    original = road.read_text()
    calls = []
    simulate = analytic_model.simulate

    def edits_the_road_after_one_run(params, settings=None):
        if len(calls) == 1:
            road.write_text(original.replace("distance_m,elevation_m\n",
                                             "distance_m,elevation_m\n-20.05,0.0\n"))
        calls.append(1)
        return simulate(params, settings)

    monkeypatch.setattr(analytic_model, "simulate", edits_the_road_after_one_run)
    argv = ["sweep", "--road", f"csv:{road}", "--params", "m", "--levels", "98:100",
            "--quiet", "--out", str(tmp_path / "s"), "--max-steps", "200000"]
    assert run(argv, capsys)[0] == cli.EXIT_OK
    rows = store.read_rows(tmp_path / "s")
    assert [r["status"] for r in rows] == ["ok", "failed", "failed"]
    assert all("has changed since this road was read" in r["reason"] for r in rows[1:])
    road.write_text(original)  # restored
    monkeypatch.setattr(analytic_model, "simulate", simulate)
    assert run(argv, capsys)[0] == cli.EXIT_OK
    rows = store.read_rows(tmp_path / "s")
    assert [r["status"] for r in rows] == ["ok", "ok", "ok"]
    assert [s["new_runs"] for s in store.read_provenance(tmp_path / "s")["sessions"]] == [3, 2]
