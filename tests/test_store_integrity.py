"""Damaged store files: every damage is refused with one line (exit 2) or repaired by a rerun,
never a traceback; rows are checked against the plan and the sweep they belong to.

Engine logic, not physics. The truth is the store of an undamaged sweep: what a damaged copy
may still give is exactly that table (or, for the report, a subset of its rows).
"""

import contextlib
import copy
import csv
import functools
import io
import json
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from firetruck_core.parameters import nominal
from firetruck_core.response import OutputGrid
from compare import cli
from compare.engine import models
from compare.engine import trucks  # the seam where a Truck runs its package
from compare.reports import oat as report
from compare import store
from compare.engine.plan import Plan
from compare.engine.sweep import run_sweep
from helpers import one_line_error, without_timing

SWEEP = ["sweep", "--params", "m_f,k_rt", "--levels", "99:100", "--quiet"]
SHORT = {"grid": OutputGrid(t_end=2.0)}


@functools.lru_cache(maxsize=None)
def reference() -> Path:
    """An undamaged store (made once per test session)."""
    directory = Path(tempfile.mkdtemp(prefix="store-reference-")) / "store"
    assert cli.main([*SWEEP, "--out", str(directory)]) == cli.EXIT_OK
    return directory


def fresh_copy(tmp: Path) -> Path:
    target = tmp / "store"
    shutil.copytree(reference(), target)
    return target


def run(argv) -> tuple[int, str, str]:
    """cli.main in this process, with its output captured (any exception propagates)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


def reference_table() -> str:
    return without_timing((reference() / store.RESULTS).read_text())


def edit_provenance(directory: Path, change) -> None:
    data = json.loads((directory / store.PROVENANCE).read_text())
    change(data)
    (directory / store.PROVENANCE).write_text(json.dumps(data))


def _del(*path):
    def change(data):
        for key in path[:-1]:
            data = data[key]
        del data[path[-1]]
    return change


def _set(value, *path):
    def change(data):
        for key in path[:-1]:
            data = data[key]
        data[path[-1]] = value
    return change


PROVENANCE_DAMAGE = {
    "non-UTF-8 byte": lambda d: (d / store.PROVENANCE).write_bytes(
        (d / store.PROVENANCE).read_bytes().replace(b'"plan"', b'"pl\xe9an"', 1)),
    "byte-order mark": lambda d: (d / store.PROVENANCE).write_bytes(
        b"\xef\xbb\xbf" + (d / store.PROVENANCE).read_bytes()),
    "UTF-16": lambda d: (d / store.PROVENANCE).write_bytes(
        (d / store.PROVENANCE).read_text().encode("utf-16")),
    "truncated": lambda d: (d / store.PROVENANCE).write_bytes(
        (d / store.PROVENANCE).read_bytes()[:100]),
    "empty": lambda d: (d / store.PROVENANCE).write_bytes(b""),
    "deeply nested": lambda d: (d / store.PROVENANCE).write_text("[" * 100000 + "]" * 100000),
    "a directory": lambda d: ((d / store.PROVENANCE).unlink(), (d / store.PROVENANCE).mkdir()),
    "a FIFO": lambda d: ((d / store.PROVENANCE).unlink(), os.mkfifo(d / store.PROVENANCE)),
    "other format": lambda d: edit_provenance(d, _set("firetruck-oat sweep store 9", "format")),
    "no plan": lambda d: edit_provenance(d, _del("plan")),
    "no sessions": lambda d: edit_provenance(d, _del("sessions")),
    "no parameter_set": lambda d: edit_provenance(d, _del("parameter_set")),
    "no settings": lambda d: edit_provenance(d, _del("settings")),
    "no created": lambda d: edit_provenance(d, _del("created")),
    "no git_revision": lambda d: edit_provenance(d, _del("git_revision")),
    "no plan.levels": lambda d: edit_provenance(d, _del("plan", "levels")),
    "plan a list": lambda d: edit_provenance(d, _set([], "plan")),
    "levels a string": lambda d: edit_provenance(d, _set("99:100", "plan", "levels")),
    "levels not whole": lambda d: edit_provenance(d, _set([99.5, 100], "plan", "levels")),
    "levels booleans": lambda d: edit_provenance(d, _set([True, 2], "plan", "levels")),
    "levels decreasing": lambda d: edit_provenance(d, _set([100, 99], "plan", "levels")),
    "levels out of range": lambda d: edit_provenance(d, _set([0, 100], "plan", "levels")),
    "levels one": lambda d: edit_provenance(d, _set([100], "plan", "levels")),
    "unknown param in plan": lambda d: edit_provenance(d, _set(["m_f", "nope"], "plan", "params")),
    "params a string": lambda d: edit_provenance(d, _set("m_f", "plan", "params")),
    "unknown model": lambda d: edit_provenance(d, _set(["nope"], "plan", "models")),
    "bad kinematics": lambda d: edit_provenance(d, _set({"analytic": "curved"}, "plan",
                                                        "kinematics")),
    "kinematics a list": lambda d: edit_provenance(d, _set(["small-angle"], "plan", "kinematics")),
    "negative value": lambda d: edit_provenance(d, _set(-1.0, "parameter_set", "values", "m_f")),
    "value a string": lambda d: edit_provenance(d, _set("heavy", "parameter_set", "values",
                                                        "m_f")),
    "value missing": lambda d: edit_provenance(d, _del("parameter_set", "values", "m_f")),
    "unknown value": lambda d: edit_provenance(d, _set(1.0, "parameter_set", "values", "zeta")),
    "top level overflows": lambda d: (  # 200 % of 1e308 is inf
        edit_provenance(d, _set(1e308, "parameter_set", "values", "m_f")),
        edit_provenance(d, _set([99, 200], "plan", "levels"))),
    "name a number": lambda d: edit_provenance(d, _set(5, "parameter_set", "name")),
    "settings of the model missing": lambda d: edit_provenance(d, _del("settings", "analytic")),
    "sessions an object": lambda d: edit_provenance(d, _set({}, "sessions")),
    "a session a number": lambda d: edit_provenance(d, _set([1], "sessions")),
    "created a number": lambda d: edit_provenance(d, _set(5, "created")),
}


@pytest.mark.parametrize("damage", PROVENANCE_DAMAGE)
@pytest.mark.parametrize("command", ["sweep", "report"])
def test_a_damaged_provenance_is_refused_in_one_line(tmp_path, damage, command):
    directory = fresh_copy(tmp_path)
    PROVENANCE_DAMAGE[damage](directory)
    argv = [*SWEEP, "--out", str(directory)] if command == "sweep" else ["report", str(directory)]
    code, out, err = run(argv)
    assert code == cli.EXIT_BAD_INPUT, err
    one_line_error(err)
    assert store.PROVENANCE in err


def _rows(directory: Path) -> list[dict]:
    return list(csv.DictReader(io.StringIO((directory / store.RESULTS).read_text())))


def _header(directory: Path) -> tuple:
    """The header of the store's format (format 4: its declared outputs' columns)."""
    return (*store.table_of(store.read_provenance(directory)).columns, "check")


def _write_rows(directory: Path, rows: list[dict], header=None) -> None:
    header = header or _header(directory)
    if "kinematics" in header:  # a layout before format 4: each row says its kinematics
        kinematics = store.read_provenance(directory)["plan"]["kinematics"]
        rows = [{"kinematics": kinematics[r["model"]], **r} for r in rows]
    out = io.StringIO()
    w = csv.DictWriter(out, header, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    (directory / store.RESULTS).write_text(out.getvalue())


def forge(directory: Path, change) -> None:
    """Change a cell of the first row and give the row a correct check for this sweep: what a
    hand edit that knows the check would leave."""
    rows = _rows(directory)
    change(rows[0])
    prov = store.read_provenance(directory)
    rows[0]["check"] = store.check(rows[0], store.digest(prov), store.table_of(prov).columns)
    _write_rows(directory, rows)


RESULTS_DAMAGE = {
    # damage that costs only its row: the sweep reruns it, the report refuses until then
    "non-UTF-8 byte": ("row", lambda d: (d / store.RESULTS).write_bytes(
        (d / store.RESULTS).read_bytes().replace(b",ok,", b",\xffk,", 1))),
    "forged value": ("row", lambda d: forge(d, lambda r: r.update(value="1.5"))),
    "forged parameter": ("row", lambda d: forge(d, lambda r: r.update(param="k_fs"))),
    "forged level": ("row", lambda d: forge(d, lambda r: r.update(level_pct="98"))),
    "forged model": ("row", lambda d: forge(d, lambda r: r.update(model="mbs"))),
    "negative error estimate": ("row", lambda d: forge(d, lambda r: r.update(
        error_estimate="-1e-3"))),
    "error estimate changed": ("row", lambda d: _edit_cell(d, "error_estimate", "1e-3")),
    # damage that refuses the table
    "byte-order mark": ("table", lambda d: (d / store.RESULTS).write_bytes(
        b"\xef\xbb\xbf" + (d / store.RESULTS).read_bytes())),
    "no check column": ("table", lambda d: _write_rows(d, _rows(d), _header(d)[:-1])),
    "format 1 header in a format 2 store": ("table", lambda d: _write_rows(
        d, _rows(d), (*store.COLUMNS_1, "check"))),
    "a directory": ("table", lambda d: ((d / store.RESULTS).unlink(), (d / store.RESULTS).mkdir())),
    "a FIFO": ("table", lambda d: ((d / store.RESULTS).unlink(), os.mkfifo(d / store.RESULTS))),
    "a dangling link": ("table", lambda d: ((d / store.RESULTS).unlink(),
                                            (d / store.RESULTS).symlink_to(d / "gone.csv"))),
}


def _edit_cell(directory: Path, column: str, value: str) -> None:
    rows = _rows(directory)
    rows[0][column] = value
    _write_rows(directory, rows)


@pytest.mark.parametrize("damage", RESULTS_DAMAGE)
def test_a_damaged_table_is_refused_or_its_rows_rerun(tmp_path, damage):
    kind, apply = RESULTS_DAMAGE[damage]
    directory = fresh_copy(tmp_path)
    apply(directory)
    code, _, err = run(["report", str(directory)])
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert store.RESULTS in err
    code, _, err = run([*SWEEP, "--out", str(directory)])
    if kind == "row":
        assert code == cli.EXIT_OK and err.startswith("warning: 1 row(s)") and "line 2" in err
        assert without_timing((directory / store.RESULTS).read_text()) == reference_table()
    else:
        assert code == cli.EXIT_BAD_INPUT
        one_line_error(err)
        assert store.RESULTS in err


def test_a_store_killed_before_its_first_table_has_no_rows_and_resumes(tmp_path):
    # A new store writes its provenance, then its empty table: a SIGKILL between the two
    # leaves a store with no results.csv, which is a store with no rows yet.
    directory = fresh_copy(tmp_path)
    (directory / store.RESULTS).unlink()
    assert store.read_rows(directory) == []
    assert run([*SWEEP, "--out", str(directory)])[0] == cli.EXIT_OK
    assert without_timing((directory / store.RESULTS).read_text()) == reference_table()


def test_rows_of_another_sweep_are_not_trusted(tmp_path):
    # Same plan, other base value of A: every cell of the m_f and k_rt rows looks the same
    # (their value column does not involve A), only the check tells them apart.
    other = tmp_path / "other"
    assert cli.main([*SWEEP, "--set", "A=0.03", "--out", str(other)]) == cli.EXIT_OK
    directory = fresh_copy(tmp_path)
    shutil.copy(other / store.RESULTS, directory / store.RESULTS)
    with pytest.raises(store.StoreError, match="check does not match"):
        store.read_rows(directory)
    rows, rejected = store.load_rows(directory)
    assert rows == [] and len(rejected) == 4
    assert run([*SWEEP, "--out", str(directory)])[0] == cli.EXIT_OK  # all four rerun
    assert without_timing((directory / store.RESULTS).read_text()) == reference_table()


def test_a_table_without_checks_is_read_only_when_the_provenance_predates_them(tmp_path):
    directory = fresh_copy(tmp_path)
    edit_provenance(directory, _set(store.FORMAT_1, "format"))  # format 1, sessions of the
    _write_rows(directory, _rows(directory), store.COLUMNS_1)   # code that wrote checks
    with pytest.raises(store.StoreError, match="check column is missing"):
        store.read_rows(directory)
    edit_provenance(directory, _set([], "sessions"))  # as the code before checks left it
    assert len(store.read_rows(directory)) == 4


def test_the_error_estimate_is_stored_and_part_of_the_check(tmp_path, monkeypatch):
    real = trucks.simulate

    def with_estimate(model, params, settings):
        response = real(model, params, settings)
        response.error_estimate = 2.5e-7 if params["m_f"] == nominal()["m_f"] else 1e-5
        return response

    monkeypatch.setattr(trucks, "simulate", with_estimate)
    plan = Plan(params=("m_f",), levels=(99, 100), options=SHORT)
    rows = run_sweep(plan, tmp_path).rows
    assert [r["error_estimate"] for r in rows] == [1e-5, 2.5e-7]
    assert [r["error_estimate"] for r in store.read_rows(tmp_path)] == [1e-5, 2.5e-7]
    _edit_cell(tmp_path, "error_estimate", "2.5e-6")
    with pytest.raises(store.StoreError, match="line 2: not a valid row"):
        store.read_rows(tmp_path)


def test_an_unknown_error_estimate_is_an_empty_cell(tmp_path, monkeypatch):
    real = trucks.simulate

    def nan_estimate(model, params, settings):
        response = real(model, params, settings)
        response.error_estimate = float("nan")  # not a number: unknown, not a poisoned row
        return response

    monkeypatch.setattr(trucks, "simulate", nan_estimate)
    run_sweep(Plan(params=("m_f",), levels=(99, 100), options=SHORT), tmp_path)
    assert [r["error_estimate"] for r in _rows(tmp_path)] == ["", ""]
    assert len(store.read_rows(tmp_path)) == 2


# -- the property: whatever the damage, a clean answer -------------------------------------

JSON_VALUES = st.one_of(st.none(), st.booleans(), st.integers(-3, 300), st.floats(),
                        st.text(max_size=5), st.just([]), st.just({}), st.just([1.5, "x"]))


def _paths(data, prefix=()):
    """Every key path of a JSON value."""
    if isinstance(data, dict):
        for k, v in data.items():
            yield (*prefix, k)
            yield from _paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield (*prefix, i)
            yield from _paths(v, (*prefix, i))


@functools.lru_cache(maxsize=None)
def provenance_paths() -> list[tuple]:
    """The key paths of the reference provenance, those the tool reads first (not versions
    or platform, which nothing interprets)."""
    doc = json.loads((reference() / store.PROVENANCE).read_text())
    return [p for p in _paths(doc) if p[0] not in ("versions", "platform") and len(p) <= 4]


@st.composite
def damages(draw):
    """(file name, function bytes -> bytes, description): a damage to one store file."""
    name = draw(st.sampled_from([store.PROVENANCE, store.RESULTS]))
    structural = ["key", "type", "type", "key"] if name == store.PROVENANCE else ["cell", "line"]
    kind = draw(st.sampled_from(["byte", "insert", "delete", "truncate", "encoding",
                                 *structural, *structural]))
    at = draw(st.floats(0, 1))  # where in the file, as a fraction
    byte = draw(st.integers(0, 255))
    length = draw(st.integers(1, 20))
    encoding = draw(st.sampled_from(["utf-16", "utf-8-sig", "latin-1", "cp1252"]))
    value = draw(JSON_VALUES)
    path = draw(st.sampled_from(provenance_paths()))

    def apply(data: bytes) -> bytes:
        i = int(at * len(data))
        if kind == "byte" and data:
            i = min(i, len(data) - 1)
            return data[:i] + bytes([byte]) + data[i + 1:]
        if kind == "insert":
            return data[:i] + bytes([byte]) + data[i:]
        if kind == "delete":
            return data[:i] + data[i + length:]
        if kind == "truncate":
            return data[:i]
        if kind == "encoding":  # with a non-ASCII character, so that it differs from UTF-8
            return ("é" + data.decode()).encode(encoding, errors="replace")
        if kind in ("key", "type"):
            doc = json.loads(data)
            target = doc
            for key in path[:-1]:
                target = target[key]
            if kind == "key":
                del target[path[-1]]
            else:
                target[path[-1]] = copy.deepcopy(value)
            return json.dumps(doc).encode()
        lines = data.decode().split("\n")
        n = min(int(at * len(lines)), len(lines) - 1)
        if kind == "line":  # a line twice, or moved
            lines.insert(length % len(lines), lines[n])
            return "\n".join(lines).encode()
        cells = lines[n].split(",")  # a cell of results.csv
        cells[length % len(cells)] = json.dumps(value).replace(",", ";")
        lines[n] = ",".join(cells)
        return "\n".join(lines).encode()

    return name, apply, (f"{kind} of {name} at {at:.3f} (byte {byte}, length {length}, "
                         f"{encoding}, value {value!r}, path {path})")


def _reference_rows() -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in store.read_rows(reference())]


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(damages())
def test_any_damage_gives_the_right_table_or_one_line_never_a_traceback(damage):
    name, apply, what = damage
    reference_rows = _reference_rows()
    with tempfile.TemporaryDirectory() as tmp:
        directory = fresh_copy(Path(tmp))
        path = directory / name
        path.write_bytes(apply(path.read_bytes()))

        code, out, err = run(["report", str(directory), "--json"])  # an exception fails here
        assert code in (cli.EXIT_OK, cli.EXIT_BAD_INPUT, cli.EXIT_STORE_WRITE), (what, err)
        if code == cli.EXIT_OK:  # the rows it read are rows of the undamaged store
            rows = [{k: v for k, v in r.items() if k != "wall_s"}
                    for r in store.read_rows(directory)]
            assert all(r in reference_rows for r in rows), what
            assert json.loads(out)["missing_runs"] == 4 - len(rows)
        else:
            one_line_error(err)

        code, out, err = run([*SWEEP, "--out", str(directory)])
        assert code in (cli.EXIT_OK, cli.EXIT_BAD_INPUT, cli.EXIT_STORE_WRITE), (what, err)
        if code == cli.EXIT_OK:  # repaired: exactly the undamaged table
            assert without_timing((directory / store.RESULTS).read_text()) == \
                reference_table(), what
            assert "Traceback" not in err and err.count("\n") <= 1
        else:
            one_line_error(err)


def test_the_report_reads_exactly_what_the_sweep_wrote():
    # The property's truth, checked once: the undamaged store reports all its rows.
    rep = report.build(reference())
    assert rep["missing"] == 0 and len(rep["rows"]) == 4 and rep["in_progress"] is None
