"""The report: CLI end to end on both models, and its JSON against the CSV it came from."""

import csv
import json
import math
import subprocess
import sys

import pytest

from compare.reports import oat as report

from compare import store
from compare.engine.plan import Plan

from firetruck_core.metrics import METRICS

# a truck row's outputs beside its RMS (format 4: every metric)
TRUCK_METRICS = tuple(m for m in METRICS if m != "rms")


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "compare", *args], capture_output=True,
                          text=True, timeout=600)


def si_from_csv(path):
    """SI per step and memberships recomputed here, independently of compare.analysis.sensitivity."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    series = {}
    for r in rows:
        rms = float(r["rms"]) if r["status"] == "ok" else None
        series.setdefault((r["model"], r["param"]), []).append((int(r["level_pct"]), rms))
    out = {}
    for key, points in series.items():
        points.sort()
        counts, failed, worst = [0, 0, 0, 0], 0, 0.0
        for (l1, r1), (l2, r2) in zip(points, points[1:]):
            if r1 is None or r2 is None:
                failed += 1
                continue
            si = 100 * abs(r2 - r1) / r1 / (l2 - l1)
            worst = max(worst, si)
            counts[0 if si <= 0.1 else 1 if si <= 0.6 else 2 if si < 2 else 3] += 1
        n = sum(counts)
        out[key] = {"si_worst": worst, "membership": [c / n for c in counts], "failed": failed,
                    "sets": counts}
    return rows, out


def test_cli_end_to_end_both_models(tmp_path):
    import mbs_model  # noqa: F401  the MBS is part of the tool: if it cannot load, this fails
    out = tmp_path / "study"
    done = run_cli("sweep", "--model", "both", "--params", "m,k_rs", "--levels", "96:104:2",
                   "--quiet", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert done.stdout == ""  # --quiet

    rep = run_cli("report", str(out), "--json")
    assert rep.returncode == 0, rep.stderr
    got = json.loads(rep.stdout)
    rows, expected = si_from_csv(out / "results.csv")
    assert len(rows) == 2 * 2 * 5
    assert [(r["model"], r["param"], int(r["level_pct"])) for r in rows] == \
        [(m, p, lv) for m in ("analytic", "mbs") for p in ("m", "k_rs") for lv in (96, 98, 100, 102, 104)]
    assert set(got["models"]) == {"analytic", "mbs"}
    for (model, param), exp in expected.items():
        mine = got["models"][model][param]
        assert mine["failed"] == exp["failed"] == 0
        assert mine["si_worst"] == pytest.approx(exp["si_worst"], rel=1e-12)
        assert mine["membership"] == pytest.approx(exp["membership"], abs=1e-12)

    # agreement: the share of steps in the same set, recomputed from the CSV
    agr = got["agreement"]
    assert agr["models"] == ["analytic", "mbs"]
    for param in ("m", "k_rs"):
        r = agr["params"][param]
        assert len(r["same_set"]) == 4 and len(r["rms_rel_diff"]) == 5
        rms = {m: [float(x["rms"]) for x in rows if x["model"] == m and x["param"] == param]
               for m in ("analytic", "mbs")}
        rel = [abs(b - a) / a for a, b in zip(rms["analytic"], rms["mbs"])]
        assert r["rms_rel_diff"] == pytest.approx(rel, rel=1e-9)
        assert max(rel) < 1e-2  # the two models describe the same truck
    same = [s for p in agr["params"].values() for s in p["same_set"]]
    assert agr["same_set_fraction"] == pytest.approx(sum(same) / len(same))

    for name in ("report.md", "report.json", "rms.png", "si.png"):
        assert (out / name).stat().st_size > 0
    assert (out / "rms.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (out / "report.md").read_text()
    assert "## analytic" in text and "## mbs" in text and "## Agreement" in text
    assert "paper SI worst" in text
    prov = json.loads((out / "provenance.json").read_text())
    assert set(prov["settings"]) == {"analytic", "mbs"}
    assert prov["parameter_set"]["name"] == "hajdu2019" and prov["versions"]["exudyn"]


def test_report_of_a_store_with_failures_and_zero_rms(tmp_path):
    # A hand-made store (no simulation): RMS 0 at a level, a failed run.
    plan = Plan(params=("A", "v"), levels=(1, 2, 3))
    record = plan.record()
    store.open_store(tmp_path, record)
    rms = {("A", 1): 0.0, ("A", 2): 0.5, ("A", 3): 0.5, ("v", 1): 100.0, ("v", 2): None,
           ("v", 3): 100.1}
    rows = [{"model": "analytic", "kinematics": "small-angle", "param": p, "level_pct": lv,
             "value": plan.value(p, lv), "rms": r, "status": "ok" if r is not None else "failed",
             "reason": "" if r is not None else "step budget exceeded", "wall_s": 0.0,
             "steps": 1, "function_evaluations": 1, **dict.fromkeys(TRUCK_METRICS, r)}
            for (p, lv), r in rms.items()]
    store.write_rows(tmp_path, rows, record)

    rep, text = report.write(tmp_path)
    got = json.loads((tmp_path / "report.json").read_text())  # strict JSON: no Infinity
    assert got["models"]["analytic"]["A"] == {"si_worst": "inf",
                                              "membership": [0.5, 0.0, 0.0, 0.5], "failed": 0}
    assert got["models"]["analytic"]["v"] == {"si_worst": None, "membership": None, "failed": 2}
    assert got["agreement"] is None and got["most_sensitive"]["analytic"] == "A"
    assert got["paper"]["s_rs"]["membership"] == [0, 0, 0.3, 0.7]
    assert "| `v` | – |" in text and "2/2" in text
    assert math.isinf(rep["results"]["analytic"]["A"]["si_worst"])
    assert (tmp_path / "si.png").exists() and (tmp_path / "rms.png").exists()


def test_report_of_a_directory_that_is_no_store(tmp_path):
    done = run_cli("report", str(tmp_path))
    assert done.returncode == 2
    assert "is not a sweep store" in done.stderr and done.stderr.count("\n") == 1


def test_each_output_has_its_own_report_files():
    """(issue 29) The store's default output keeps report.md, report.json, si.png and its
    figure named by it (the trucks' rms.png); another output's go to NAME-suffixed files; a
    name that would be an SI figure's, or that holds a slash, cannot overwrite another
    file."""
    from compare.reports import oat
    from compare.reports.outputs import value_figure

    trucks = ("rms", "rms_wk")
    assert oat.report_files({"output": "rms", "outputs": trucks}) == \
        ["report.md", "report.json", "rms.png", "si.png"]
    assert oat.report_files({"output": "rms_wk", "outputs": trucks}) == \
        ["report-rms_wk.md", "report-rms_wk.json", "rms_wk.png", "si-rms_wk.png"]
    mine = ("si", "a/b")
    assert oat.report_files({"output": "si", "outputs": mine})[2:] == ["output-si.png", "si.png"]
    assert oat.report_files({"output": "a/b", "outputs": mine}) == \
        ["report-a_b.md", "report-a_b.json", "a_b.png", "si-a_b.png"]
    assert value_figure({"output": "si-x", "outputs": mine}) == "output-si-x.png"
