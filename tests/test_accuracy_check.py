"""The accuracy check is a record each model fills in (`firetruck_core.AccuracyCheck`: asked,
reached, estimate), a field of the Response; `Response.status`, `.uncertain` and
`.accuracy_reached` are read from it, and firetruck_core reads no model's solver dictionary
for them (issue 29).

Truth: each model's own record of its check in its solver dictionary (the MBS's
``solver["accuracy"]["passed"]`` and ``rms_estimate_rel``, the stiff paths' ``error_estimate``,
the accuracy asked for in the Settings), which the record must repeat; and the source of
firetruck_core, which must not read those keys.
"""

import ast
import dataclasses
from pathlib import Path

import pytest

import analytic_model
import mbs_model
from firetruck_core import AccuracyCheck, OutputGrid, Response, nominal

CORE = Path(__file__).resolve().parent.parent / "firetruck_core"
SHORT = OutputGrid(t_end=5.0)  # the check runs as on 50 s, in a tenth of the time


def analytic(changes=(), **options):
    return analytic_model.simulate(nominal().replace(dict(changes)),
                                   analytic_model.Settings(grid=SHORT, **options))


def mbs(changes=(), **options):
    return mbs_model.simulate(nominal().replace(dict(changes)),
                              mbs_model.Settings(grid=SHORT, **options))


def test_the_analytic_explicit_path_records_no_verdict():
    """Its estimate is a worst case measured at its tolerance, not a check: not judged."""
    r = analytic(accuracy=1e-5)
    assert r.solver["path"] == "explicit" and r.error_estimate > 0
    assert r.accuracy == AccuracyCheck(asked=1e-5, reached=None, estimate=None)
    assert r.status == "ok" and r.accuracy_reached is None


@pytest.mark.parametrize("accuracy", [1e-3, 1e-7])
def test_the_analytic_stiff_path_records_its_continuation(accuracy):
    """reached: the continuation's estimate (the solver record's) within the accuracy asked."""
    r = analytic({"s_fs": 0.3}, path="stiff", accuracy=accuracy)
    estimate = r.solver["error_estimate"]
    assert r.accuracy == AccuracyCheck(accuracy, estimate <= accuracy, estimate)
    assert r.error_estimate == estimate
    assert r.status == ("ok" if estimate <= accuracy else "uncertain")
    assert r.accuracy_reached is (estimate <= accuracy)


def test_a_failed_analytic_stiff_run_records_no_verdict():
    r = analytic({"s_fs": 0.3}, path="stiff", max_steps=200)
    assert r.status == "failed" and r.accuracy == AccuracyCheck(asked=1e-7)


def test_the_mbs_explicit_check_is_its_record():
    r = mbs()
    check = r.solver["accuracy"]
    assert r.accuracy == AccuracyCheck(1e-6, check["passed"], check["rms_estimate_rel"])
    assert r.status == "ok" and r.accuracy_reached is True
    refused = mbs(path="explicit", max_refinements=0, accuracy=1e-9)
    assert refused.status == "failed" and refused.solver["accuracy"]["passed"] is False
    assert refused.accuracy == AccuracyCheck(1e-9, False,
                                             refused.solver["accuracy"]["rms_estimate_rel"])
    unchecked = mbs(accuracy_check=False)
    assert unchecked.status == "ok" and unchecked.accuracy == AccuracyCheck(asked=1e-6)


def test_the_mbs_stiff_path_records_its_error_bar():
    """A result also when the bounded error exceeds the accuracy (then uncertain)."""
    r = mbs({"s_rs": 0.5}, path="stiff")
    check = r.solver["accuracy"]
    assert r.accuracy == AccuracyCheck(1e-6, check["passed"], check["error_estimate"])
    assert r.error_estimate == r.solver["error_estimate"] == r.accuracy.estimate
    assert r.status == ("ok" if check["passed"] else "uncertain")


def test_the_status_is_read_from_the_record_not_from_the_solver_dictionary():
    """Solver dictionaries as the models write them, saying the check failed: without the
    record the response is ok; with a record that did not reach, uncertain whatever the
    dictionary says."""
    told = ({"accuracy": {"passed": False, "error_estimate": 0.18}},  # the MBS's
            {"path": "stiff", "accuracy": 1e-5})                     # the analytic stiff's
    for solver in told:
        r = Response("mbs", "exact", nominal(), solver, "ok", rms=1.0, error_estimate=1e-3)
        assert r.status == "ok" and r.accuracy_reached is None and not r.uncertain
        r = Response("mbs", "exact", nominal(), {"accuracy": {"passed": True}}, "ok", rms=1.0,
                     error_estimate=1e-3, accuracy=AccuracyCheck(1e-5, False, 1e-3))
        assert r.status == "uncertain" and r.uncertain and r.accuracy_reached is False
    with pytest.raises(TypeError, match="accuracy must be an AccuracyCheck"):
        Response("mbs", "exact", nominal(), {}, "ok", accuracy={"passed": False})
    with pytest.raises(dataclasses.FrozenInstanceError):
        AccuracyCheck(1e-5, True, 0.0).reached = False


def _solver_reads(tree: ast.AST) -> list[str]:
    """Every `X.solver[...]`, `solver[...]`, `X.solver.get(...)` with a constant key."""
    def is_solver(node):
        return (isinstance(node, ast.Name) and node.id == "solver") or \
            (isinstance(node, ast.Attribute) and node.attr == "solver")

    keys = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Subscript) and is_solver(node.value) \
                and isinstance(node.slice, ast.Constant):
            keys.append(node.slice.value)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                and node.func.attr == "get" and is_solver(node.func.value) and node.args \
                and isinstance(node.args[0], ast.Constant):
            keys.append(node.args[0].value)
    return keys


def test_firetruck_core_reads_no_model_solver_record_for_the_status():
    """firetruck_core reads of a run's solver record only what the physics needs (road,
    gravity, rear road, linear core): never its check (accuracy, passed, path, estimate);
    `status` is a dataclass field, not a property patched on after the class."""
    check_keys = {"accuracy", "passed", "path", "error_estimate", "verdict"}
    for path in sorted(CORE.rglob("*.py")):
        source = path.read_text()
        tree = ast.parse(source)
        read = set(_solver_reads(tree))
        assert not read & check_keys, f"{path.name} reads solver {sorted(read & check_keys)}"
        assert '"passed"' not in source and "'passed'" not in source, path.name
        for node in ast.walk(tree):  # no `Response.x = ...` after the class
            if isinstance(node, ast.Assign):
                for target in node.targets:
                    assert not (isinstance(target, ast.Attribute)
                                and isinstance(target.value, ast.Name)
                                and target.value.id == "Response"), path.name
    assert "status" in {f.name for f in dataclasses.fields(Response)}
    assert "accuracy" in {f.name for f in dataclasses.fields(Response)}
    assert not isinstance(vars(Response).get("status"), property)
    # the source check sees reads of the physics options, so it would see these
    physics = set(_solver_reads(ast.parse((CORE / "response.py").read_text())))
    assert {"road", "gravity", "linear_core", "rear_road"} <= physics
