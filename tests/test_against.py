"""`report DIR --against OTHER` (compare/reports/against.py): exit codes like verify's, the
runs missing or failed in either store, a store still being written, the settings and plans
that differ, and the parameter where the largest difference is.

Truths: the test models' closed forms (models_for_tests:linear is sum a_i x_i, and
linear_failing_above the same but failing where x1 > 1.5), and hand-made sweeps whose
differences are known.
"""

import json

import pytest

from compare import cli, store
from compare.analysis.agreement import agreement
from compare.analysis.sensitivity import analyze

SWEEP = ["sweep", "--params", "x1,x2", "--levels", "50:200:50", "--quiet"]


def sweep(model, directory):
    cli.main([*SWEEP, "--model", model, "--out", str(directory)])
    return directory


def against(a, b, capsys, *extra):
    code = cli.main(["report", str(a), "--against", str(b), "--json", *extra])
    return code, json.loads(capsys.readouterr().out or "null")


def test_exit_0_when_the_stores_agree_1_when_flagged_2_for_bad_usage(tmp_path, capsys):
    a = sweep("models_for_tests:linear", tmp_path / "a")
    b = sweep("models_for_tests:linear", tmp_path / "b")
    code, record = against(a, b, capsys)
    assert code == 0 and record["flagged"] is False
    c = tmp_path / "c"  # 1 % off: flagged
    cli.main(["sweep", "--params", "a,b", "--levels", "50:200:50", "--quiet", "--model",
              "hostile_models:scaled", "--out", str(c)])
    d = tmp_path / "d"
    cli.main(["sweep", "--params", "a,b", "--levels", "50:200:50", "--quiet", "--model",
              "hostile_models:reference", "--out", str(d)])
    code, record = against(d, c, capsys)
    assert code == 1 and record["flagged"] is True
    assert cli.main(["report", str(a), "--against", str(tmp_path / "none")]) == 2


def test_failed_and_missing_runs_of_either_store_are_named(tmp_path, capsys):
    a = sweep("models_for_tests:linear", tmp_path / "a")
    b = sweep("models_for_tests:linear_failing_above", tmp_path / "b")
    code, record = against(a, b, capsys)
    assert any("models_for_tests:linear_failing_above in" in r and "of 8 runs failed" in r
               for r in record["runs"]), record["runs"]
    cli.main(["report", str(a), "--against", str(b)])
    assert "runs failed" in capsys.readouterr().out


def test_a_store_still_being_written_is_warned_of(tmp_path, capsys):
    a = sweep("models_for_tests:linear", tmp_path / "a")
    b = sweep("models_for_tests:linear", tmp_path / "b")
    lock = store.acquire(b)
    try:
        code, record = against(a, b, capsys)
    finally:
        lock.release()
    assert any("is being written now" in w for w in record["warnings"])


def test_settings_that_differ_are_named(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    base = ["sweep", "--params", "m", "--levels", "90:110:10", "--quiet", "--model",
            "analytic"]
    cli.main([*base, "--out", str(a)])
    cli.main([*base, "--gravity", "--out", str(b)])
    code, record = against(a, b, capsys)
    assert "gravity: False (analytic) against True (analytic)" in record["settings_differ"]


def test_the_largest_difference_is_named_where_it_is():
    """p moves a set (membership difference 0.5) with a small output difference (1/102); q
    moves none with a larger one (0.02): the largest difference is at q."""
    a = {"p": analyze([1, 2, 3], [100, 102, 100]), "q": analyze([1, 2, 3], [1000, 1000, 1000])}
    b = {"p": analyze([1, 2, 3], [100, 101, 100]), "q": analyze([1, 2, 3], [1020, 1020, 1020])}
    agr = agreement(a, b, ("a", "b"))
    assert agr["max_rms_rel_diff"] == pytest.approx(0.02)
    assert agr["worst_output_param"] == "q" and agr["worst_param"] == "p"
