"""Inputs and environments a hostile (or unlucky) user gives the tool: empty --out, defaults
written out, special files as parameter files, encodings, tiny responses, an all-zero study,
full or unwritable report files, an unwritable HOME and install.

Each test names its truth; most are refusals (exit 2, one line naming what is wrong).
"""

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import compare
import models_for_tests
from firetruck_core import rms
from firetruck_core.response import OutputGrid
from compare import cli
from compare.reports import oat as report
from compare import store
from compare.engine.plan import Plan
from compare.cli.parsing import parse_levels
from compare.analysis.sensitivity import fuzzy_set, si_bounds, step_si, uncertain_steps
from helpers import disk_fills_after, one_line_error

from firetruck_core.metrics import METRICS

# a truck row's outputs beside its RMS (format 4: every metric)
TRUCK_METRICS = tuple(m for m in METRICS if m != "rms")

SWEEP = ["sweep", "--params", "m_f", "--levels", "99:100", "--quiet"]


def exit_2_one_line(capsys, argv, what):
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT, err
    one_line_error(err)
    assert what in err, err


# -- command line -------------------------------------------------------------------------

@pytest.mark.parametrize("argv", [[*SWEEP, "--out", ""], [*SWEEP, "--out", "  "],
                                  ["reproduce", "--out", ""], ["report", ""]])
def test_an_empty_directory_argument_is_refused(tmp_path, capsys, argv, monkeypatch):
    monkeypatch.chdir(tmp_path)  # it used to write the store here
    exit_2_one_line(capsys, argv, "is empty")
    assert list(tmp_path.iterdir()) == []


def test_a_default_written_out_on_resume_is_the_same_sweep(tmp_path, capsys):
    assert cli.main([*SWEEP, "--out", str(tmp_path)]) == cli.EXIT_OK
    # The analytic defaults in a sweep (analytic_model.Settings at the study accuracy
    # 1e-5): rtol 3e-8 (analytic_model.simulate.explicit_rtol), max_wall_s 600 s.
    assert cli.main([*SWEEP, "--rtol", "3e-8", "--max-wall-s", "600",
                     "--out", str(tmp_path)]) == cli.EXIT_OK
    assert len(store.read_provenance(tmp_path)["sessions"]) == 1  # nothing was rerun
    capsys.readouterr()
    exit_2_one_line(capsys, [*SWEEP, "--rtol", "1e-8", "--out", str(tmp_path)],
                    "analytic settings differ: rtol = 3e-08 stored, 1e-08 requested")


def test_stop_is_always_the_last_level():
    assert parse_levels("1:10:4") == (1, 5, 9, 10)
    assert parse_levels("1:200:10")[-2:] == (191, 200)
    assert parse_levels("10:200:10")[-1] == 200 and parse_levels("1:5") == (1, 2, 3, 4, 5)


def test_a_short_last_step_gives_an_si_per_1_percent(tmp_path):
    # Truth: the SI definition itself, RMS change in percent per 1 % of the parameter.
    assert cli.main(["sweep", "--params", "m_f", "--levels", "90:100:4", "--quiet",
                     "--out", str(tmp_path)]) == cli.EXIT_OK
    rows = {r["level_pct"]: r["rms"] for r in store.read_rows(tmp_path)}
    assert sorted(rows) == [90, 94, 98, 100]
    si = report.build(tmp_path)["results"]["analytic"]["m_f"]["si"]
    assert si[-1] == 100 * abs(rows[100] - rows[98]) / rows[98] / 2


# -- parameter files ----------------------------------------------------------------------

def test_a_fifo_or_a_device_is_not_a_parameter_file(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    for path, what in ((fifo, "is a FIFO"), ("/dev/zero", "is a device"),
                       (tmp_path, "is a directory")):
        done = subprocess.run([sys.executable, "-m", "compare", "simulate", "--params",
                               str(path)], capture_output=True, text=True, timeout=120)
        assert done.returncode == cli.EXIT_BAD_INPUT, done.stderr  # (it hung, or grew)
        one_line_error(done.stderr)
        assert what in done.stderr and str(path) in done.stderr


def test_a_huge_parameter_file_is_refused(tmp_path, capsys):
    big = tmp_path / "big.toml"
    big.write_text("[parameters]\n" + "# padding\n" * 200_000)
    exit_2_one_line(capsys, ["simulate", "--params", str(big)], "larger than")


def test_a_non_utf8_parameter_file_is_named(tmp_path, capsys):
    bad = tmp_path / "latin.toml"
    bad.write_bytes("name = 'Küti'\n[parameters]\nm = 3000\n".encode("latin-1"))
    exit_2_one_line(capsys, ["simulate", "--params", str(bad)], "latin.toml' is not UTF-8")


def test_a_toml_error_names_the_file(tmp_path, capsys):
    bad = tmp_path / "broken.toml"
    bad.write_text("[parameters\nm = 3000\n")
    exit_2_one_line(capsys, ["simulate", "--params", str(bad)], "broken.toml': invalid TOML")


def test_a_utf8_byte_order_mark_is_accepted(tmp_path, capsys):
    # Truth: the same file without the mark.
    text = "name = 'heavy'\n[parameters]\nm = 3500.0\n"
    plain, marked = tmp_path / "plain.toml", tmp_path / "marked.toml"
    plain.write_text(text, encoding="utf-8")
    marked.write_text(text, encoding="utf-8-sig")
    assert marked.read_bytes().startswith(b"\xef\xbb\xbf")
    results = []
    for path in (plain, marked):
        assert cli.main(["simulate", "--params", str(path), "--json"]) == cli.EXIT_OK
        results.append(json.loads(capsys.readouterr().out))
    assert results[0]["rms"] == results[1]["rms"] and results[1]["params"]["m"] == 3500.0


@pytest.mark.parametrize("argv", [
    ["simulate", "--params", "a.toml", "--param-file", "b.toml"],
    ["simulate", "--param-file", "a.toml", "--params", "b.toml"],
    ["sweep", "--param-file", "a.toml", "--param-file", "b.toml", "--out", "x"],
])
def test_two_parameter_files_are_refused(tmp_path, capsys, argv, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("a.toml", "b.toml"):
        (tmp_path / name).write_text("[parameters]\n")
    exit_2_one_line(capsys, argv, "a parameter file is already given (a.toml)")


# -- numbers ------------------------------------------------------------------------------

@pytest.mark.parametrize("c", [1e-170, 3e-160, 1e-300, 5e-324, 1e170, 1e300, 0.3])
def test_the_rms_of_tiny_and_huge_values_is_exact(c):
    # Truth: the RMS of +-c is |c|; of c at n and 0 at 3n it is |c|/2.
    assert rms(np.array([c, -c] * 2500)) == c
    assert rms(np.array([c] * 1000 + [0.0] * 3000)) == pytest.approx(c / 2, rel=1e-12)


def test_a_tiny_response_gives_a_finite_si():
    # Below 1e-154 the squares underflowed to an RMS of exactly 0, then SI = inf.
    a = np.sin(np.linspace(0, 20, 5001)) * 1e-170
    assert step_si(rms(a), rms(1.01 * a)) == pytest.approx(1.0, rel=1e-9)


def test_an_all_zero_study_has_no_most_sensitive_parameter(tmp_path, capsys):
    # Truth: A = 0 is a flat road; the truck does not move, every RMS is 0, so is every SI.
    assert cli.main(["sweep", "--set", "A=0", "--params", "m,k_rs", "--levels", "99:101",
                     "--quiet", "--out", str(tmp_path)]) == cli.EXIT_OK
    assert {r["rms"] for r in store.read_rows(tmp_path)} == {0.0}
    assert cli.main(["report", str(tmp_path), "--json"]) == cli.EXIT_OK
    got = json.loads(capsys.readouterr().out)
    assert got["most_sensitive"] == {"analytic": None}
    text = (tmp_path / report.REPORT_MD).read_text()
    assert "No sensitive parameter: every RMS is zero" in text
    assert "Most sensitive parameter" not in text


# -- uncertain steps ----------------------------------------------------------------------

def test_si_bounds_are_the_extremes_over_the_error_box():
    # Truth: brute force over a grid of the box RMS (1 +- e).
    rng = np.random.default_rng(7)
    for _ in range(200):
        a, b = rng.uniform(0.1, 2.0, 2)
        ea, eb = rng.uniform(0, 0.05, 2)
        low, high = si_bounds(a, b, ea, eb, 1)
        grid_a = a * (1 + ea * np.linspace(-1, 1, 201))
        grid_b = b * (1 + eb * np.linspace(-1, 1, 201))
        si = 100 * np.abs(grid_b[None, :] - grid_a[:, None]) / grid_a[:, None]
        assert low == pytest.approx(si.min(), abs=1e-9 + 1e-3 * si.max())
        assert high == pytest.approx(si.max(), rel=1e-9)
        assert low <= step_si(a, b) <= high


def test_the_report_lists_steps_whose_set_could_change(tmp_path):
    # A hand-made store: step 1-2 has SI 0.1 (set 1, at the boundary) with error estimates
    # of 1e-3: the set could be 1 or 2. Step 2-3 has SI 5 (set 4) and stays set 4 within
    # 1e-4. Step 3-4 has no estimate at its end: not judged.
    plan = Plan(params=("m",), levels=(1, 2, 3, 4))
    record = plan.record()
    store.open_store(tmp_path, record)
    values = {1: (1.0, 1e-3), 2: (1.001, 1e-3), 3: (1.001 * 1.05, 1e-4), 4: (1.1, None)}
    store.write_rows(tmp_path, [
        {"model": "analytic", "kinematics": "small-angle", "param": "m", "level_pct": lv,
         "value": plan.value("m", lv), "rms": r, "status": "ok", "reason": "", "wall_s": 0.0,
         "steps": 1, "function_evaluations": 1, "error_estimate": e,
         **dict.fromkeys(TRUCK_METRICS, r)}
        for lv, (r, e) in values.items()], record)
    rep, text = report.write(tmp_path)
    steps = json.loads((tmp_path / report.REPORT_JSON).read_text())["uncertain_steps"]
    assert [(s["level_pct"], s["level_next"], s["sets"]) for s in steps] == [(1, 2, [1, 2])]
    assert fuzzy_set(steps[0]["si"]) == 1 and steps[0]["si_high"] > 0.1
    assert rep["uncertain"]["judged"] == 2 and rep["uncertain"]["not_judged"] == 1
    assert "1 of 2 steps with error estimates" in text and "| analytic | `m` | 1-2 |" in text
    assert uncertain_steps(rep["rows"], ["analytic"], ["m"], [1, 2, 3, 4]) == rep["uncertain"]


# -- report files -------------------------------------------------------------------------

def _small_store(directory: Path) -> None:
    assert cli.main([*SWEEP, "--out", str(directory)]) == cli.EXIT_OK


def test_a_full_disk_while_writing_a_figure_is_exit_3_and_keeps_the_old_one(tmp_path, capsys,
                                                                             monkeypatch):
    _small_store(tmp_path)
    assert cli.main(["report", str(tmp_path)]) == cli.EXIT_OK
    before = (tmp_path / report.RMS_PNG).read_bytes()
    capsys.readouterr()
    disk_fills_after(monkeypatch, 2)  # report.md, report.json; then rms.png: disk full
    assert cli.main(["report", str(tmp_path)]) == cli.EXIT_STORE_WRITE
    err = capsys.readouterr().err
    one_line_error(err)
    assert "rms.png" in err and "No space left" in err
    assert (tmp_path / report.RMS_PNG).read_bytes() == before  # whole, the previous one
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def _without_privileges() -> list[str]:
    """A command prefix that runs without root's power to write anywhere (or [] if the tests
    do not run as root); None if that is not possible here."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        return None
    return [setpriv, "--bounding-set=-all", "--inh-caps=-all"]


def test_an_unwritable_store_directory_is_exit_3_for_the_report(tmp_path):
    prefix = _without_privileges()
    if prefix is None:
        pytest.skip("needs setpriv to drop root's privileges")
    _small_store(tmp_path / "s")
    (tmp_path / "s").chmod(0o555)
    try:
        done = subprocess.run([*prefix, sys.executable, "-m", "compare", "report",
                               str(tmp_path / "s")], capture_output=True, text=True,
                              timeout=300)
    finally:
        (tmp_path / "s").chmod(0o755)
    assert done.returncode == cli.EXIT_STORE_WRITE, done.stderr
    one_line_error(done.stderr)
    assert "report.md" in done.stderr and "Permission denied" in done.stderr


# -- any user -----------------------------------------------------------------------------

@pytest.mark.slow
def test_the_tool_starts_with_a_read_only_install_and_an_unwritable_home(tmp_path):
    """A shared install: the package directories and HOME are not writable (checked by
    running without root's privileges), so numba has neither of its cache places."""
    prefix = _without_privileges()
    if prefix is None:
        pytest.skip("needs setpriv to drop root's privileges")
    root = Path(__file__).resolve().parent.parent
    install, home, tmp = tmp_path / "install", tmp_path / "home", tmp_path / "tmp"
    for package in ("firetruck_core", "analytic_model", "compare", "mbs_model"):
        shutil.copytree(root / package, install / package,
                        ignore=shutil.ignore_patterns("__pycache__"))
    home.mkdir()
    tmp.mkdir()
    for path in [install, *install.rglob("*"), home]:
        path.chmod(path.stat().st_mode & ~0o222)
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(home),
           "TMPDIR": str(tmp), "PYTHONPATH": str(install)}
    try:
        done = subprocess.run([*prefix, sys.executable, "-m", "compare", "simulate", "--json"],
                              capture_output=True, text=True, timeout=600, env=env,
                              cwd=tmp)
    finally:
        for path in [install, *install.rglob("*"), home]:
            path.chmod(path.stat().st_mode | 0o200)
    assert done.returncode == cli.EXIT_OK, done.stderr
    assert json.loads(done.stdout)["status"] == "ok"
    assert not (install / "analytic_model" / "__pycache__").exists()
    cache, = tmp.glob("numba-cache-*")  # where the compiled functions went
    assert cache.stat().st_mode & 0o777 == 0o700 and any(cache.rglob("*.nbi"))
    assert math.isfinite(json.loads(done.stdout)["rms"])


def test_the_temporary_numba_cache_is_private(tmp_path):
    # Truth: a directory numba loads machine code from must be this user's alone.
    from analytic_model import _private_dir

    assert _private_dir(tmp_path / "fresh")
    assert (tmp_path / "fresh").stat().st_mode & 0o777 == 0o700
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)  # another user could have put files there
    assert not _private_dir(shared)
    (tmp_path / "link").symlink_to(tmp_path / "fresh")
    assert not _private_dir(tmp_path / "link")


# -- a user model's parameter names -----------------------------------------------------

def _model_with(name: str):
    def f(x):
        return 2.0 * x[name]

    f.parameters, f.name = {name: 1.0}, "f"
    return f


@pytest.mark.parametrize("name, why", [
    ("a\nb", "holds a line break, a tab or another control character"),
    ("a\x1fb", "holds a line break, a tab or another control character"),
    ("a\tb", "holds a line break, a tab or another control character"),
    ("a,b", "holds a comma, which separates names and values on the command line"),
    ("a=b", "holds an equals sign, which separates names and values on the command line"),
    ("", "is empty"),
    (" a", "has blanks at an end or several in a row"),
    ("a  b", "has blanks at an end or several in a row"),
])
@pytest.mark.parametrize("design", ["oat", "morris"])
def test_a_parameter_name_a_store_cannot_hold_is_refused_before_anything_is_written(
        tmp_path, name, why, design):
    """Truth: the store's cells are one line with their blanks collapsed, and the command
    line separates by commas and `=`; before, such a store was written and then refused."""
    study = (compare.OAT(models=_model_with(name), levels=[50, 100]) if design == "oat"
             else compare.Morris(models=_model_with(name), trajectories=2))
    with pytest.raises(ValueError) as info:
        study.run(tmp_path / "s")
    assert str(info.value) == f"model 'f': parameter name {name!r} {why}; rename it"
    assert "\n" not in str(info.value) and not (tmp_path / "s").exists()


def test_a_parameter_named_as_a_column_of_a_global_store_is_refused_before_writing(tmp_path):
    with pytest.raises(ValueError, match="parameter 'output' has the name of a column"):
        compare.Morris(models=models_for_tests.named_like_a_column, trajectories=2).run(
            tmp_path / "s")
    assert not (tmp_path / "s").exists()
    # in an OAT table a parameter's name is a cell, not a column: it is no clash there
    result = compare.OAT(models=models_for_tests.named_like_a_column, levels=[50, 100]).run(
        tmp_path / "oat")
    assert list(result.table["status"]) == ["ok", "ok"]


def test_a_provenance_with_a_name_a_store_cannot_hold_is_refused(tmp_path):
    compare.OAT(models=models_for_tests.linear, levels=[50, 100]).run(tmp_path)
    path = tmp_path / store.PROVENANCE
    record = json.loads(path.read_text())
    record["parameter_set"]["values"]["a,b"] = 1.0
    path.write_text(json.dumps(record))
    with pytest.raises(store.StoreError, match="parameter name 'a,b' that holds a comma"):
        store.read_provenance(tmp_path)


# -- levels from Python ------------------------------------------------------------------

@pytest.mark.parametrize("levels, message", [
    ([50.0, 100.0], "levels: 50.0 is not a whole percent"),
    ([50.5, 100], "levels: 50.5 is not a whole percent"),
    ([True, 50], "levels: True is not a whole percent"),
    (np.array([50.0, 100.0]), "is not a whole percent"),
    (5, "levels=5: not a sequence of whole percents"),
    ([100, 50], "levels: need two or more increasing whole percents"),
])
def test_levels_that_are_no_whole_percents_are_refused_before_writing(tmp_path, levels,
                                                                      message):
    """Truth: a store records its levels as whole numbers and refuses others when read; a
    refused plan writes nothing, and a correct plan into the same directory then works."""
    out = tmp_path / "s"
    with pytest.raises(ValueError) as info:
        compare.OAT(params=["m"], levels=levels, options={"grid": OutputGrid(t_end=2.0)}
                    ).run(out)
    assert message in str(info.value)
    assert not out.exists()
    with pytest.raises(ValueError, match="whole percent|increasing"):
        Plan(params=("m",), levels=levels if not isinstance(levels, int) else (levels,))
    result = compare.OAT(params=["m"], levels=np.arange(50, 101, 25),
                         options={"grid": OutputGrid(t_end=2.0)}).run(out)
    assert list(result.table["level_pct"]) == [50, 75, 100]
    assert compare.StudyResult(out).indices().loc[("analytic", "m"), "steps"] == 2


def test_a_record_that_would_not_read_back_is_never_written(tmp_path):
    """The last line of defence: whatever the plan let through, a new store's provenance is
    validated as the reader validates it before it is written."""
    record = Plan(params=("m",), levels=(50, 100)).record()
    record["plan"]["levels"] = [50.0, 100.0]
    with pytest.raises(store.StoreError, match="not created, the study's record would not "
                                               "read back"):
        store.open_store(tmp_path / "s", record)
    assert not (tmp_path / "s").exists()


# -- a resume with other parameters ------------------------------------------------------

def test_a_resume_with_other_params_names_them(tmp_path, capsys):
    out = str(tmp_path / "s")
    base = ["sweep", "--levels", "99:100", "--quiet", "--out", out]
    assert cli.main([*base, "--params", "m_f,k_rt"]) == cli.EXIT_OK
    exit_2_one_line(capsys, [*base, "--params", "m_f,k_rt,v"],
                    "plan params differ: the request adds v (stored ['m_f', 'k_rt'], "
                    "requested ['m_f', 'k_rt', 'v'])")
    exit_2_one_line(capsys, [*base, "--params", "k_rt,v"],
                    "plan params differ: the request adds v and leaves out m_f")
    exit_2_one_line(capsys, [*base, "--params", "k_rt,m_f"],
                    "plan params differ: the same, in another order")


def test_a_global_resume_with_other_params_or_bounds_names_them(tmp_path):
    out = tmp_path / "g"
    compare.Morris(models=models_for_tests.linear, params=["x1", "x2"], trajectories=2).run(out)
    with pytest.raises(store.StoreError, match=r"design params differ: the request adds x3 "
                                               r"\(stored \['x1', 'x2'\]"):
        compare.Morris(models=models_for_tests.linear, trajectories=2).run(out)
    with pytest.raises(store.StoreError, match=r"design bounds differ for x2 \(stored "
                                               r"\[0.5, 1.5\], requested \[0.0, 3.0\]\)"):
        compare.Morris(models=models_for_tests.linear, params=["x1", "x2"], trajectories=2,
                       bounds={"x2": (0, 3)}).run(out)


# -- matplotlib, quietly -------------------------------------------------------------------

def _reports_of_studies_with_no_results(tmp_path):
    for name, study in (("morris", compare.Morris(models=models_for_tests.linear_failing_above,
                                                  bounds={"x1": (2, 3)}, trajectories=2)),
                        ("sobol", compare.Sobol(models=models_for_tests.linear_failing_above,
                                                bounds={"x1": (2, 3)}, samples=2)),
                        ("oat", compare.OAT(models=models_for_tests.linear_failing_above,
                                            params=["x1"], levels=[200, 300]))):
        study.run(tmp_path / name)
        yield tmp_path / name
    empty = tmp_path / "empty"
    store.open_store(empty, Plan(models=("models_for_tests:linear",), levels=(50, 100)).record())
    yield empty


def test_the_report_of_a_study_without_results_draws_without_warnings(tmp_path, recwarn):
    """Truth: matplotlib's warnings (a legend without labelled artists, ...) are what an
    empty figure gave; every figure is drawn and no warning is left."""
    import warnings

    warnings.simplefilter("always")
    for directory in _reports_of_studies_with_no_results(tmp_path):
        written = compare.api.write_report(directory)
        assert all((directory / f).stat().st_size > 0 for f in written["files"])
    assert [str(w.message) for w in recwarn.list] == []


def test_the_report_with_an_unwritable_home_is_silent(tmp_path):
    """HOME=/dev/null: matplotlib cannot make its config and cache directories there (it
    logs a warning and uses a fresh temporary directory each time); the report points it at
    a private one instead, quietly."""
    directory = next(_reports_of_studies_with_no_results(tmp_path))
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {k: v for k, v in os.environ.items()
           if k not in ("MPLCONFIGDIR", "XDG_CONFIG_HOME", "XDG_CACHE_HOME")}
    env.update(HOME="/dev/null", TMPDIR=str(tmp))
    done = subprocess.run([sys.executable, "-m", "compare", "report", str(directory),
                           "--json"], capture_output=True, text=True, env=env,
                          cwd=Path(__file__).resolve().parent.parent)
    assert done.returncode == cli.EXIT_OK and done.stderr == "", done.stderr
    mpl_dir, = tmp.glob("matplotlib-*")
    assert mpl_dir.stat().st_mode & 0o777 == 0o700


@pytest.mark.parametrize("command", [["sweep", "--levels", "50:100:50"],
                                     ["gsa", "--method", "morris"]])
def test_the_command_line_refuses_such_a_name_in_one_line(tmp_path, capsys, command):
    out = tmp_path / "s"
    exit_2_one_line(capsys, [*command, "--model", "models_for_tests:badly_named", "--quiet",
                             "--out", str(out)], "parameter name 'a\\nb' holds a line break")
    assert not out.exists()
