"""`--output NAME` (sweep, gsa, report; `output=` in the API): a study of a comfort metric.

Every truck run records every metric of firetruck_core.metrics.METRICS in the store; the
output only chooses what is analysed. Truths: the metrics recomputed with `metrics_of` and
`suspension_metrics` (`response_metrics`) from the responses of the same runs (simulated again here), the SI of the spec's section 7
computed by hand from them, and SALib's estimator applied to the stored column. A store
of the format before the metric columns (format 2) is read as rms-only.
"""

import csv
import io
import json
import math

import pytest

import compare
from compare import cli
from compare.analysis import designs
from compare.analysis import methods
from compare import store
from compare.analysis.sensitivity import THRESHOLDS
from firetruck_core.metrics import METRICS, metrics_of, response_metrics
from firetruck_core.response import OutputGrid
from helpers import one_line_error, results

SHORT = {"grid": OutputGrid(t_end=2.0)}
PARAMS, LEVELS = ("m_f", "k_rt"), (90, 95, 100)
SWEEP = ["sweep", "--params", ",".join(PARAMS), "--levels", "90:100:5", "--quiet"]


def run(argv, capsys) -> tuple[int, str, str]:
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """An OAT sweep on a 2 s record, analysed by rms_wk (made once)."""
    out = tmp_path_factory.mktemp("oat") / "store"
    study = compare.OAT(params=PARAMS, levels=LEVELS, options=SHORT, output="rms_wk")
    return study, study.run(out)


def test_every_metric_is_stored_as_metrics_of_the_response_gives(swept):
    study, result = swept
    plan = study.plan()
    truck = plan.model("analytic")
    for row in result.report["rows"]:
        response = truck.simulate({row["param"]: row["value"]})
        truth = response_metrics(response)
        for name in METRICS:
            assert row[name] == pytest.approx(truth[name], rel=1e-12), (name, row)


def test_the_indices_of_rms_wk_are_those_of_its_values_by_hand(swept):
    study, result = swept
    truck = study.plan().model("analytic")
    indices = result.indices()
    assert result.output == "rms_wk" and result.outputs == METRICS
    for p in PARAMS:
        y = []
        for level in LEVELS:
            r = truck.simulate({p: designs.level_value(truck.parameters[p], level)})
            y.append(metrics_of(r.time, r.body_acceleration)["rms_wk"])
        si = [100 * abs(b - a) / a / 5 for a, b in zip(y, y[1:])]  # levels 5 % apart
        sets = [1 + sum(x > t for t in THRESHOLDS[:2]) + (x >= THRESHOLDS[2]) for x in si]
        got = indices.loc[("analytic", p)]
        assert got["si_worst"] == pytest.approx(max(si), rel=1e-9)
        assert [got[name] for name in ("not sensitive", "moderately sensitive", "sensitive",
                                       "extremely sensitive")] == \
            [sets.count(k) / len(si) for k in (1, 2, 3, 4)]
    # The default analyses the RMS of the same store: other numbers.
    rms = compare.StudyResult(result.directory).indices()
    assert rms.loc[("analytic", "k_rt"), "si_worst"] != indices.loc[("analytic", "k_rt"),
                                                                     "si_worst"]


def test_report_says_which_output_it_analysed(swept, capsys):
    _, result = swept
    code, out, _ = run(["report", str(result.directory), "--json", "--output", "peak"], capsys)
    assert code == cli.EXIT_OK
    got = json.loads(out)
    assert got["output"] == "peak" and got["uncertain_steps"] is None  # estimates: the RMS's
    # (issue 29: a report of each output) another output than the store's first has its
    # own files; the default output's keep their names
    md = (result.directory / "report-peak.md").read_text()
    assert "Output analysed: `peak`" in md and "paper SI worst" not in md
    assert "](peak.png)" in md and "](si-peak.png)" in md
    assert json.loads((result.directory / "report-peak.json").read_text())["output"] == "peak"
    for name in ("peak.png", "si-peak.png"):
        assert (result.directory / name).read_bytes()[:4] == b"\x89PNG"
    code, out, _ = run(["report", str(result.directory)], capsys)
    assert code == cli.EXIT_OK and "Output analysed: `rms`" in out and "paper SI worst" in out
    assert json.loads((result.directory / "report.json").read_text())["output"] == "rms"
    assert "](rms.png)" in (result.directory / "report.md").read_text()
    assert "Output analysed: `peak`" in (result.directory / "report-peak.md").read_text()


def test_an_unknown_output_is_refused_naming_the_allowed_ones(swept, capsys, tmp_path):
    _, result = swept
    code, _, err = run(["report", str(result.directory), "--output", "rms_w"], capsys)
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert "'rms_w'" in err and ", ".join(METRICS) in err
    # A sweep refuses it before any run.
    code, _, err = run([*SWEEP, "--output", "comfort", "--out", str(tmp_path / "s")], capsys)
    assert code == cli.EXIT_BAD_INPUT and ", ".join(METRICS) in err
    assert not (tmp_path / "s" / store.RESULTS).exists()
    with pytest.raises(ValueError, match="unknown output 'x'"):
        compare.StudyResult(result.directory, output="x")


def test_a_user_model_has_one_output(tmp_path, capsys):
    """A model of yours that declares no outputs has one, `output` (issue 29: not `rms`),
    and its store no truck column."""
    argv = ["sweep", "--model", "models_for_tests:linear", "--params", "x1", "--levels",
            "50:100:50", "--quiet", "--out", str(tmp_path / "s")]
    code, _, err = run([*argv, "--output", "rms_wk"], capsys)
    assert code == cli.EXIT_BAD_INPUT and "this store holds output" in err
    assert not (tmp_path / "s" / store.RESULTS).exists()
    assert run(argv, capsys)[0] == cli.EXIT_OK
    rows = list(csv.DictReader(io.StringIO(results(tmp_path / "s"))))
    assert not set(rows[0]) & {"kinematics", "rms", *store.METRIC_COLUMNS}
    code, out, _ = run(["report", str(tmp_path / "s"), "--json"], capsys)
    assert code == cli.EXIT_OK and json.loads(out)["output"] == "output"


def as_format_2(directory) -> None:
    """Turn a store into one as the format 2 code wrote it: no metric columns."""
    prov = json.loads((directory / store.PROVENANCE).read_text())
    prov["format"] = store.FORMAT_2
    (directory / store.PROVENANCE).write_text(json.dumps(prov))
    sweep = store.digest(prov)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(store.COLUMNS_2)
    for r in csv.DictReader(io.StringIO(results(directory))):
        r = {"kinematics": prov["plan"]["kinematics"][r["model"]], **r}  # format 2 had it
        cells = {c: r[c] for c in store.DATA_COLUMNS_2}
        w.writerow([*cells.values(), store.check(cells, sweep, store.DATA_COLUMNS_2)])
    (directory / store.RESULTS).write_text(out.getvalue())


def test_a_format_2_store_is_rms_only(tmp_path, capsys):
    directory = tmp_path / "store"
    assert run([*SWEEP, "--out", str(directory)], capsys)[0] == cli.EXIT_OK
    whole = results(directory)
    as_format_2(directory)
    code, out, _ = run(["report", str(directory), "--json"], capsys)
    assert code == cli.EXIT_OK and json.loads(out)["output"] == "rms"
    assert "the store also holds" not in (directory / "report.md").read_text()
    code, _, err = run(["report", str(directory), "--output", "rms_wk"], capsys)
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert "format 'firetruck-oat sweep store 2'" in err and "rms only" in err
    with pytest.raises(ValueError, match="rms only"):
        compare.StudyResult(directory, output="vdv_wk")
    # A resume keeps its layout: refused for a metric before any run, fine for the RMS.
    (directory / store.RESULTS).write_text("\n".join(results(directory).splitlines()[:-1])
                                           + "\n")  # one run lost
    code, _, err = run([*SWEEP, "--output", "rms_wk", "--out",
                        str(directory)], capsys)
    assert code == cli.EXIT_BAD_INPUT and "rms only" in err
    assert run([*SWEEP, "--out", str(directory)], capsys)[0] == cli.EXIT_OK
    assert results(directory).splitlines()[0] == ",".join(store.COLUMNS_2)
    assert store.read_provenance(directory)["format"] == store.FORMAT_2
    assert [r["rms"] for r in store.read_rows(directory)] == \
        [float(r["rms"]) for r in csv.DictReader(io.StringIO(whole))]


def test_the_sweep_summary_and_session_name_the_output(tmp_path, capsys):
    directory = tmp_path / "store"
    argv = [a for a in SWEEP if a != "--quiet"]
    code, out, _ = run([*argv, "--output", "crest_wk", "--out", str(directory)], capsys)
    assert code == cli.EXIT_OK
    assert "most sensitive by crest_wk: analytic " in out and "--output crest_wk" in out
    assert store.read_provenance(directory)["sessions"][-1]["output"] == "crest_wk"


def test_a_global_study_of_a_metric(tmp_path, capsys):
    directory = tmp_path / "morris"
    argv = ["gsa", "--method", "morris", "--params", "m_f,k_rt", "--trajectories", "2",
            "--out", str(directory)]
    code, out, _ = run([*argv, "--output", "vdv_wk"], capsys)
    assert code == cli.EXIT_OK and "most influential by mu_star of vdv_wk" in out
    result = compare.GlobalResult(directory, output="vdv_wk")
    prov = store.read_provenance(directory)
    assert prov["format"] == store.GLOBAL_FORMAT
    design = methods.from_record(prov["design"])
    y = [math.nan] * design.size()
    for r in result.report["rows"]:
        y[int(r["sample"])] = r["vdv_wk"]
    truth = design.analyze(y)["indices"]  # SALib on the stored column
    got = result.indices()
    for p in ("m_f", "k_rt"):
        assert got.loc[("analytic", p), "mu_star"] == truth[p]["mu_star"]
    # One stored vdv_wk against metrics_of of the same run simulated again.
    row = result.report["rows"][0]
    truck = compare.Morris(params=["m_f", "k_rt"], trajectories=2).plan().model("analytic")
    r = truck.simulate({p: row[p] for p in ("m_f", "k_rt")})
    assert row["vdv_wk"] == pytest.approx(metrics_of(r.time, r.body_acceleration)["vdv_wk"],
                                          rel=1e-12)
    code, out, _ = run(["report", str(directory), "--json", "--output", "vdv_wk"], capsys)
    assert code == cli.EXIT_OK and json.loads(out)["output"] == "vdv_wk"
    assert json.loads(out)["models"]["analytic"]["m_f"]["mu_star"] == truth["m_f"]["mu_star"]


def test_an_oat_store_beside_a_global_one_is_read_for_the_same_output(tmp_path, capsys):
    oat, directory = tmp_path / "oat", tmp_path / "morris"
    assert run([*SWEEP, "--out", str(oat)], capsys)[0] == cli.EXIT_OK
    assert run(["gsa", "--method", "morris", "--params", "m_f,k_rt", "--trajectories", "2",
                "--quiet", "--out", str(directory)], capsys)[0] == cli.EXIT_OK
    code, out, _ = run(["report", str(directory), "--oat", str(oat), "--json", "--output",
                        "rms_wk"], capsys)
    assert code == cli.EXIT_OK and json.loads(out)["oat"]["directory"] == str(oat)
    as_format_2(oat)
    code, _, err = run(["report", str(directory), "--oat", str(oat), "--output", "rms_wk"],
                       capsys)
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert f"the OAT store {oat}" in err and "rms only" in err
