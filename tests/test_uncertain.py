"""A result whose accuracy check did not reach the accuracy asked for is "uncertain", not
"ok": in the Response, in the sweep's rows, in the store's row rules and in the reports;
the SI and the agreement still use its value, with its error estimate as the error bar.

Truth: the models' own records of their checks (`Response.accuracy`, an `AccuracyCheck`
each model fills in: the MBS's `solver["accuracy"]["passed"]`, the analytic stiff path's
estimate against the accuracy asked for), and stores written before the status existed,
which must read as they did (their checks unchanged).
"""

import dataclasses
import json
from pathlib import Path

import pytest

import compare
from compare import cli, store
from compare.engine import models
from compare.engine import trucks  # the seam where a Truck runs its package
from compare.engine.plan import Plan
from compare.reports import oat as report
from firetruck_core import OutputGrid, nominal
from firetruck_core.response import AccuracyCheck, Response

from firetruck_core.metrics import METRICS

# a truck row's outputs beside its RMS (format 4: every metric)
TRUCK_METRICS = tuple(m for m in METRICS if m != "rms")

DOCS_STUDY = Path(__file__).resolve().parent.parent / "docs" / "reproduction" / "study"
# A store of format 3 as the committed study was before its regeneration (a part of its rows)
FORMAT_3_STUDY = Path(__file__).resolve().parent / "data" / "format3-oat"


def response(check, error_estimate=None, status="ok"):
    return Response("mbs", "exact", nominal(), {}, status, rms=1.0,
                    error_estimate=error_estimate, accuracy=check)


def test_a_failed_accuracy_check_makes_the_response_uncertain():
    """(issue 29: the status follows from the model's own record, `AccuracyCheck`, not from
    its solver dictionary)"""
    r = response(AccuracyCheck(1e-6, False, 0.18), 0.18)
    assert r.status == "uncertain" and r.ok and r.uncertain and r.accuracy_reached is False
    assert r.summary()["status"] == "uncertain" and r.summary()["error_estimate"] == 0.18
    assert r.summary()["accuracy"] == {"asked": 1e-6, "reached": False, "estimate": 0.18}
    assert response(AccuracyCheck(1e-6, True, 1e-7), 1e-7).status == "ok"
    # no check (the analytic explicit path: its estimate is a measured worst case)
    assert response(AccuracyCheck(1e-5), 1.2e-5).status == "ok"
    assert response(AccuracyCheck(), None).status == "ok"
    assert response(AccuracyCheck(1e-6, False), 0.2, status="failed").status == "failed"
    with pytest.raises(ValueError, match="status 'uncertain' needs an accuracy check"):
        response(AccuracyCheck(1e-6, True, 1e-7), 1e-7, status="uncertain")


def test_a_model_that_completes_its_record_later_is_judged_then():
    """The analytic stiff path makes each rung's response first and its check after: a new
    response with the record (`dataclasses.replace`) is judged again."""
    r = response(AccuracyCheck(1e-5), None)
    assert r.status == "ok"
    judged = dataclasses.replace(r, error_estimate=1e-3,
                                 accuracy=AccuracyCheck(1e-5, False, 1e-3))
    assert judged.status == "uncertain" and r.status == "ok"


def test_the_analytic_stiff_path_short_of_its_accuracy_is_uncertain():
    """A point of the committed study (s_ft = 21 %): the continuation stopped at an
    estimate of 8.7e-5, above the study's accuracy 1e-5."""
    r = compare.simulate("analytic", {"s_ft": 0.21 * 1.1}, accuracy=1e-5)
    assert r.solver["path"] == "stiff" and r.error_estimate > 1e-5
    assert r.status == "uncertain" and r.rms > 0 and r.to_pandas().shape[0] == 5001


@pytest.mark.slow
def test_the_mbs_run_of_the_issue_is_uncertain(capsys):
    """`simulate --model mbs --set s_rt=0.11`: its own check did not pass (estimate 0.18)."""
    assert cli.main(["simulate", "--model", "mbs", "--set", "s_rt=0.11", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["solver"]["accuracy"]["passed"] is False
    assert out["status"] == "uncertain" and out["error_estimate"] > 0.1
    assert out["accuracy_reached"] is False


@pytest.fixture(scope="module")
def uncertain_store(tmp_path_factory):
    """A sweep of the analytic model at s_ft 20 and 21 % (both stiff, both short of the
    study's accuracy: the committed study's estimates are 3.1e-5 and 8.7e-5)."""
    directory = tmp_path_factory.mktemp("uncertain") / "store"
    compare.OAT(params=["s_ft"], levels=[20, 21]).run(directory)
    return directory


def test_uncertain_runs_are_rows_the_store_reads_back(uncertain_store):
    sweep = compare.OAT(params=["s_ft"], levels=[20, 21]).run(uncertain_store).sweep
    assert sweep.new == 0 and sweep.counts == {"ok": 0, "uncertain": 2, "failed": 0}
    assert sweep.results == 2
    rows = store.read_rows(uncertain_store)
    assert [r["status"] for r in rows] == ["uncertain", "uncertain"]
    for r in rows:
        assert r["rms"] > 0 and r["error_estimate"] > 1e-5 and r["rms_wk"] > 0
        assert "error estimate" in r["reason"] and "accuracy asked for 1e-05" in r["reason"]
    result = compare.StudyResult(uncertain_store)
    assert result.indices().loc[("analytic", "s_ft"), "failed_steps"] == 0  # the SI is kept
    assert set(result.table["status"]) == {"uncertain"}


def test_the_reports_count_uncertain_runs(uncertain_store, capsys):
    assert cli.main(["report", str(uncertain_store), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    runs = out["runs"]["analytic"]
    assert (runs["ok"], runs["uncertain"], runs["failed"], runs["missing"]) == (0, 2, 0, 0)
    assert runs["largest_uncertain_estimate"] > 1e-5
    assert out["models"]["analytic"]["s_ft"]["si_worst"] is not None
    md = (uncertain_store / report.REPORT_MD).read_text()
    assert "2 on disk (0 ok, 2 uncertain, 0 failed)" in md
    assert "2 uncertain runs: the accuracy check did not reach the accuracy asked for" in md
    assert "2 uncertain runs (analytic 2)" in compare.StudyResult(uncertain_store).summary()


def test_an_uncertain_row_needs_its_error_estimate(tmp_path):
    table = store.table_of(Plan(models=("analytic",), params=("m",), levels=(50, 100)).record())
    cells = {"model": "analytic", "kinematics": "small-angle", "param": "m", "level_pct": "50",
             "value": "3600.0", "rms": "0.5", "status": "uncertain", "reason": "",
             "wall_s": "1.0", "steps": "10", "function_evaluations": "20",
             "error_estimate": "0.001", **{c: "0.1" for c in TRUCK_METRICS}}
    assert table.parse(cells)["status"] == "uncertain"
    for change, message in ((dict(error_estimate=""), "uncertain without an error_estimate"),
                            (dict(rms=""), "status uncertain without a finite rms"),
                            (dict(peak=""), "status uncertain without a finite peak"),
                            (dict(status="unsure"), "status 'unsure' is not one of")):
        with pytest.raises(ValueError, match=message):
            table.parse({**cells, **change})


def test_a_user_model_may_say_uncertain_with_an_estimate(tmp_path):
    class Rough:
        name, parameters = "rough", {"x": 1.0}

        def __call__(self, point):
            return point["x"]

        def evaluate(self, point):
            if point["x"] < 1:
                return models.Outcome(point["x"], "uncertain", error_estimate=0.1)
            return models.Outcome(point["x"], "uncertain")  # without its estimate

    rows = compare.OAT(models=Rough(), levels=[50, 100]).run(tmp_path / "s").table
    assert list(rows["status"]) == ["uncertain", "failed"]
    assert "uncertain without an error estimate" in rows["reason"][1]


def test_stores_written_before_the_status_read_as_before():
    """A store written before the status "uncertain" existed (tests/data/format3-oat: the
    provenance of the committed MBS study as it was on 2026-12-20, with its 75 MBS rows whose
    estimates exceed 1e-2 and 25 analytic rows, cells as written): those rows stay ok
    (their checks are over the status cell as written), and the study's plan today is the
    same study (a resume is taken, not refused)."""
    provenance = store.read_provenance(FORMAT_3_STUDY)
    rows, rejected = store.load_rows(FORMAT_3_STUDY, provenance)
    assert not rejected and len(rows) == 100
    assert {r["status"] for r in rows} == {"ok"}
    assert sum(r["model"] == "mbs" and r["error_estimate"] > 1e-2 for r in rows) == 75
    plan = compare.OAT(models="both").plan()
    assert store.difference(provenance, plan.record()) is None


def test_a_truck_result_with_a_non_finite_metric_is_a_failed_run():
    """(issue 29: `checked` takes the model's declared outputs and those never negative,
    not `truck=True`; the outcome's `values` hold every output)"""
    truck = models.Truck("analytic")
    outputs, nonnegative = tuple(truck.outputs), truck.nonnegative
    values = {c: 0.1 for c in outputs}
    good = models.checked(models.Outcome(0.1, "uncertain", error_estimate=0.01,
                                         values=values), outputs, nonnegative)
    assert good.status == "uncertain" and good.values == values
    bad = models.checked(models.Outcome(0.1, values={**values, "peak": float("nan")}),
                         outputs, nonnegative)
    assert bad.status == "failed" and bad.reason == "the model returned status ok with the " \
                                                    "output peak nan, not a finite number"
    negative = models.checked(models.Outcome(-1.0, values={**values, "rms": -1.0}), outputs,
                              nonnegative)
    assert negative.status == "failed" and "negative rms" in negative.reason


def test_an_uncertain_truck_run_is_still_a_number_to_call(monkeypatch):
    """Called as a bare model (SALib-style), an uncertain run gives its value; a failed one
    raises."""
    real = trucks.simulate

    def short(model, params, settings):
        r = real(model, params, settings)
        return dataclasses.replace(r, accuracy=AccuracyCheck(1e-7, False, r.error_estimate))

    monkeypatch.setattr(trucks, "simulate", short)
    truck = models.Truck("analytic", options={"grid": OutputGrid(t_end=2.0)})
    outcome = truck.evaluate({})
    assert outcome.status == "uncertain" and "accuracy check not passed" in outcome.reason
    assert truck({}) == outcome.values and truck({})["rms"] == outcome.output
