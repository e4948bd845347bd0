"""Global sensitivity as practitioners run it: convergence from the runs already made,
warnings, growing a study, groups, eFAST, delta and PAWN, SALib's ProblemSpec, figures on
the caller's Axes.

Truths: the Ishigami function (a = 7, b = 0.1) for eFAST, Sobol's G function
(a = 0, 1, 9) for Sobol', a linear model in groups (a group's share of the variance is
the sum of its members' a_i^2 Var x_i), x1 + x2 on [0, 1] for delta (1/3, 1/3, 0 in
closed form; S1 1/2, 1/2, 0), x1 alone for PAWN (the KS distance of slice [a, a + 0.1]
is max(a, 0.9 - a): median and mean 0.7, minimum 0.5, maximum 0.9). The models live
in tests/models_for_tests.py.
"""

import csv
import io
import json
import math

import numpy as np
import pytest

from compare.cli.options import flag_message

import compare
import models_for_tests
from compare import cli, store
from compare.analysis import gsa
from compare.reports import gsa as gsa_report
from helpers import one_line_error, results, without_timing

PI = (-math.pi, math.pi)
ISHIGAMI_BOUNDS = {f"x{i}": PI for i in (1, 2, 3)}
LINEAR = "models_for_tests:linear"


def run(argv, capsys):
    code = cli.main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def report_json(directory, capsys) -> dict:
    code, out, _ = run(["report", str(directory), "--json"], capsys)
    assert code == cli.EXIT_OK
    return json.loads(out)


def ishigami_truth(a=7.0, b=0.1):
    pi = math.pi
    v1, v2, v13 = 0.5 * (1 + b * pi**4 / 5) ** 2, a**2 / 8, 8 * b**2 * pi**8 / 225
    v = v1 + v2 + v13
    return {"x1": (v1 / v, (v1 + v13) / v), "x2": (v2 / v, v2 / v), "x3": (0.0, v13 / v)}


def sobol_g_truth():
    """S1 and ST of prod (|4 x_i - 2| + a_i) / (1 + a_i): V_i = 1 / (3 (1 + a_i)^2)."""
    v = {p: 1 / (3 * (1 + a) ** 2) for p, a in models_for_tests.SOBOL_G_A.items()}
    total = math.prod(1 + x for x in v.values()) - 1
    return {p: (v[p] / total,
                v[p] * math.prod(1 + v[q] for q in v if q != p) / total) for p in v}


# --- each method against a truth ------------------------------------------------------

def test_sobol_on_the_g_function_within_its_intervals(tmp_path):
    result = compare.Sobol(models="models_for_tests:sobol_g", range=(0, 200),
                           samples=256).run(tmp_path)
    indices = result.report["results"]["models_for_tests:sobol_g"]["indices"]
    for p, (s1, st) in sobol_g_truth().items():
        assert abs(indices[p]["S1"] - s1) <= indices[p]["S1_conf"], (p, indices[p], s1)
        assert abs(indices[p]["ST"] - st) <= indices[p]["ST_conf"], (p, indices[p], st)


def test_fast_on_ishigami_gives_the_closed_form(tmp_path):
    study = compare.FAST(models=models_for_tests.ishigami, samples=257,
                         bounds=ISHIGAMI_BOUNDS)
    assert study.n_runs() == 257 * 3
    assert "N D = 257 x 3 = 771 runs per model" in study.cost()
    result = study.run(tmp_path)
    df = result.indices().loc["models_for_tests:ishigami"]
    assert list(df.columns[:4]) == ["S1", "S1_conf", "ST", "ST_conf"]
    for p, (s1, st) in ishigami_truth().items():
        # Within the interval, or 0.03 where SALib's interval is narrower: eFAST's ST of x1
        # is 0.537 against 0.558 with an interval of 0.006 (SALib calls them indicative)
        for k, truth in (("S1", s1), ("ST", st)):
            assert abs(df.loc[p, k] - truth) <= max(df.loc[p, f"{k}_conf"], 0.03), (p, k)
    assert result.report["results"]["models_for_tests:ishigami"]["convergence"] is None
    assert "not available for eFAST" in (result.write_report()).read_text()


def test_delta_of_a_sum_and_its_s1(tmp_path):
    result = compare.Delta(models="models_for_tests:sum2", range=(0, 200),
                           samples=512).run(tmp_path)
    ind = result.report["results"]["models_for_tests:sum2"]["indices"]
    assert list(ind["x1"]) == ["delta", "delta_conf", "S1", "S1_conf"]
    for p in ("x1", "x2"):
        assert abs(ind[p]["S1"] - 0.5) <= ind[p]["S1_conf"], (p, ind[p])
    assert ind["x3"]["S1"] < 0.05  # 0 in closed form; the binned estimator's floor 0.02
    # delta is 1/3, 1/3, 0 in closed form; SALib's kernel estimator is biased at this N
    # (measured 0.26, 0.28 and a floor of 0.10 for x3, which does nothing)
    for p in ("x1", "x2"):
        assert ind[p]["delta"] == pytest.approx(1 / 3, abs=0.1)
        assert ind[p]["delta"] > ind["x3"]["delta"] + 0.1
    assert ind["x3"]["delta"] < 0.15
    assert result.report["results"]["models_for_tests:sum2"]["convergence"]["sizes"] == [
        128, 256, 512]


def test_pawn_of_one_parameter_is_the_closed_form(tmp_path):
    result = compare.PAWN(models="models_for_tests:only_x1", range=(0, 200),
                          samples=300).run(tmp_path)
    ind = result.report["results"]["models_for_tests:only_x1"]["indices"]
    x1 = ind["x1"]
    assert x1["median"] == pytest.approx(0.7, abs=max(x1["median_conf"], 0.01))
    assert x1["mean"] == pytest.approx(0.7, abs=0.01)
    assert x1["minimum"] == pytest.approx(0.5, abs=0.01)
    assert x1["maximum"] == pytest.approx(0.9, abs=0.01)
    noise = 1.36 / math.sqrt(300 / 10)  # KS at 95 % of a slice of 30 against the whole
    assert ind["x2"]["median"] < noise and ind["x3"]["median"] < noise
    assert gsa.ranking(ind, "pawn")[0] == "x1"


# --- groups ---------------------------------------------------------------------------

def linear_group_truth() -> dict:
    """x_i ~ U(0, 2): Var(a_i x_i) = a_i^2 / 3; a group's S1 = ST = its members' share."""
    a = models_for_tests.LINEAR_A
    total = sum(v * v for v in a.values())
    return {"front": (a["x1"] ** 2 + a["x2"] ** 2) / total, "x3": a["x3"] ** 2 / total}


def test_groups_from_the_cli_and_from_toml_give_the_closed_form(tmp_path, capsys):
    argv = ["gsa", "--method", "sobol", "--model", LINEAR, "--range", "0:200",
            "--samples", "128", "--quiet"]
    assert run([*argv, "--groups", "front=x1,x2", "--out", str(tmp_path / "text")],
               capsys)[0] == cli.EXIT_OK
    toml = tmp_path / "groups.toml"
    toml.write_text('[groups]\nfront = ["x1", "x2"]\n')
    code, out, _ = run([a for a in argv if a != "--quiet"]
                       + ["--groups", str(toml), "--out", str(tmp_path / "toml")], capsys)
    assert code == cli.EXIT_OK
    assert "N (2G + 2) = 128 x 6 = 768 runs per model (G = 2 groups)" in out
    assert without_timing(results(tmp_path / "text")) == without_timing(
        results(tmp_path / "toml"))
    rep = report_json(tmp_path / "toml", capsys)
    assert rep["groups"] == {"front": ["x1", "x2"], "x3": ["x3"]}
    assert rep["design"]["groups"] == ["front", "front", "x3"]
    indices = rep["models"][LINEAR]
    assert list(indices) == ["front", "x3"] and rep["ranking"][LINEAR] == ["x3", "front"]
    for g, share in linear_group_truth().items():
        for k in ("S1", "ST"):
            assert abs(indices[g][k] - share) <= indices[g][f"{k}_conf"], (g, k, indices[g])
    assert set(rep["S2"][LINEAR]) == {"front,x3"}
    assert "| rank | group | parameters |" in (tmp_path / "toml" / "report.md").read_text()


def test_morris_groups_move_their_members_together(tmp_path):
    result = compare.Morris(models=LINEAR, range=(0, 200), trajectories=8,
                            groups={"front": ["x1", "x2"]}).run(tmp_path)
    ind = result.report["results"][LINEAR]["indices"]
    assert list(ind) == ["front", "x3"]
    assert ind["x3"]["mu_star"] == pytest.approx(8, rel=1e-12)  # 4 x (2 - 0), alone
    # the group steps x1 and x2 by 2/3 of their range each, each up or down: an effect of
    # |+-1 +-2| x 2, so 2 or 6 per step; mu* lies between
    assert 2 - 1e-9 <= ind["front"]["mu_star"] <= 6 + 1e-9
    assert len(result.table) == 8 * 3  # r (G + 1)


@pytest.mark.parametrize("groups, message", [
    ("front=x1,nope", "'nope' of group 'front' is not one of the parameters varied"),
    ("a=x1,x2;b=x2", "parameter 'x2' is in group 'a' and in group 'b'"),
    ("a=x1,x2,x3", "one group of every parameter varied is no grouping"),
    ("front", "--groups 'front': expected NAME=PARAM,PARAM;NAME=PARAM"),
    ("truck", "--groups truck: the trucks' groups"),
])
def test_bad_groups_exit_2_with_one_line(tmp_path, capsys, groups, message):
    code, _, err = run(["gsa", "--method", "sobol", "--model", LINEAR, "--groups", groups,
                        "--quiet", "--out", str(tmp_path / "x")], capsys)
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert message in err
    assert not (tmp_path / "x").exists()


def test_only_morris_and_sobol_take_groups(tmp_path, capsys):
    code, _, err = run(["gsa", "--method", "fast", "--model", LINEAR, "--groups", "a=x1,x2",
                        "--quiet", "--out", str(tmp_path / "x")], capsys)
    assert code == cli.EXIT_BAD_INPUT and "--groups: SALib's eFAST takes no groups" in err
    with pytest.raises(ValueError, match=r"^groups: SALib's delta takes no groups"):
        compare.Delta(models=LINEAR, groups={"a": ["x1", "x2"]}).plan()


def test_bad_groups_toml_names_the_file(tmp_path, capsys):
    toml = tmp_path / "g.toml"
    toml.write_text("[groups]\nfront = 'x1'\n")
    code, _, err = run(["gsa", "--method", "sobol", "--model", LINEAR, "--groups", str(toml),
                        "--quiet", "--out", str(tmp_path / "x")], capsys)
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert f"{toml}: groups.front must be a list of parameter names" in err


def test_the_trucks_natural_groups_cover_every_parameter_once():
    from firetruck_core.parameters import GROUPS, NAMES

    listed = [p for members in GROUPS.values() for p in members]
    assert sorted(listed) == sorted(NAMES) and len(listed) == len(set(listed)) == 23
    assert list(GROUPS) == ["front_suspension", "rear_suspension", "tires", "masses",
                            "geometry", "exponents", "road"]
    plan = compare.Sobol(groups="truck", samples=8).plan()
    assert plan.design.problem.members["road"] == ("lambda", "v", "A")
    assert plan.n_runs() == 8 * (2 * 7 + 2)


def test_truck_smoke_grouped_morris_from_the_cli(tmp_path, capsys):
    code, out, _ = run(["gsa", "--method", "morris", "--groups", "truck", "--trajectories",
                        "2", "--out", str(tmp_path)], capsys)
    assert code == cli.EXIT_OK
    assert "r (G + 1) = 2 x 8 = 16 runs per model (G = 7 groups)" in out
    assert "most influential by mu_star of rms: analytic " in out
    rep = report_json(tmp_path, capsys)
    assert list(rep["models"]["analytic"]) == ["masses", "front_suspension",
                                               "rear_suspension", "tires", "geometry",
                                               "exponents", "road"]
    assert rep["runs"]["analytic"]["complete"] == 2
    ax = compare.GlobalResult(tmp_path).plot_indices()
    # groups of several parameters have no sigma (SALib's): mu* as bars, in the unit
    assert "[m/s²]" in ax.get_ylabel()
    assert [t.get_text() for t in ax.get_xticklabels()][-1] == "road"


# --- convergence and warnings ---------------------------------------------------------

def test_convergence_json_of_sobol_and_morris(tmp_path, capsys):
    assert run(["gsa", "--method", "sobol", "--model", LINEAR, "--range", "0:200",
                "--samples", "64", "--quiet", "--out", str(tmp_path / "sobol")],
               capsys)[0] == cli.EXIT_OK
    rep = report_json(tmp_path / "sobol", capsys)
    entry = rep["models"][LINEAR]["x3"]
    conv = entry["convergence"]
    assert list(conv) == ["sizes", "S1", "S1_conf", "ST", "ST_conf", "settled"]
    assert conv["sizes"] == [8, 16, 32, 64]
    assert all(len(conv[k]) == 4 for k in ("S1", "S1_conf", "ST", "ST_conf"))
    assert conv["S1"][-1] == entry["S1"] and conv["ST_conf"][-1] == entry["ST_conf"]
    assert conv["settled"] == {"S1": True, "ST": True}
    assert rep["convergence"][LINEAR] == {"sizes": [8, 16, 32, 64], "unit": "base samples",
                                          "not_settled": {"S1": [], "ST": []},
                                          "settled": True}
    assert (tmp_path / "sobol" / "convergence.png").stat().st_size > 0
    assert (tmp_path / "sobol" / "s2.png").stat().st_size > 0

    result = compare.Morris(models=LINEAR, range=(0, 200), trajectories=8).run(
        tmp_path / "morris")
    conv = result.report["results"][LINEAR]["convergence"]
    assert conv["sizes"] == [2, 4, 6, 8] and conv["unit"] == "trajectories"
    assert conv["indices"]["x2"]["mu_star"] == pytest.approx([4.0] * 4, rel=1e-12)  # exact
    assert result.warnings == []  # exact effects, all settled: nothing to say
    df = result.convergence()
    assert df.loc[(LINEAR, "x3", 8), "mu_star"] == pytest.approx(8)
    assert bool(df.loc[(LINEAR, "x3", 2), "settled_mu_star"])


def _result(indices, convergence=None):
    return {"m": {"indices": indices, "convergence": convergence}}


def test_each_warning_case():
    ok = {"S1": 0.5, "S1_conf": 0.05, "ST": 0.6, "ST_conf": 0.05}
    assert gsa.warnings("sobol", _result({"a": ok})) == []
    negative = gsa.warnings("sobol", _result({"a": ok, "lambda": {
        "S1": -0.92, "S1_conf": 0.5, "ST": 1.61, "ST_conf": 0.4}}))
    assert any(w.startswith("m: S1 negative beyond its interval for lambda (-0.92 ± 0.5)")
               for w in negative)
    assert any(w.startswith("m: ST above 1 beyond its interval for lambda") for w in negative)
    below = gsa.warnings("sobol", _result({"a": {"S1": 0.6, "S1_conf": 0.05, "ST": 0.3,
                                                 "ST_conf": 0.05}}))
    assert below == ["m: ST below S1 beyond the intervals for a (ST 0.3 ± 0.05, S1 0.6 ± "
                     "0.05): impossible for the true indices, so too few samples"]
    wide = gsa.warnings("morris", _result({"a": {"mu_star": 0.1, "mu_star_conf": 0.2,
                                                 "sigma": 0.1, "mu": 0.1}}))
    assert wide == ["m: the interval of mu_star is wider than the index for a (0.1 ± 0.2): "
                    "not distinguishable from 0 at this size"]
    loose = gsa.warnings("morris", _result(
        {"a": {"mu_star": 1.0, "mu_star_conf": 0.1, "sigma": 0.1, "mu": 1.0}},
        {"unit": "trajectories", "settled": {"a": {"mu_star": False}}}))
    assert loose == ["m: mu_star has not settled for a (from half the trajectories on, an "
                     "estimate lies outside the final interval or changes by more than the "
                     "intervals): add samples"]


def test_a_small_sobol_study_warns_in_the_summary_report_and_json(tmp_path, capsys):
    argv = ["gsa", "--method", "sobol", "--model", "models_for_tests:ishigami",
            *[f"--bounds=x{i}={PI[0]}:{PI[1]}" for i in (1, 2, 3)], "--samples", "8",
            "--out", str(tmp_path)]
    code, out, _ = run(argv, capsys)
    assert code == cli.EXIT_OK
    summary = out.strip().splitlines()[-1]
    rep = report_json(tmp_path, capsys)
    assert rep["warnings"] and all("\n" not in w for w in rep["warnings"])
    assert f"{len(rep['warnings'])} warning" in summary and rep["warnings"][0] in summary
    text = (tmp_path / "report.md").read_text()
    assert "## Warnings" in text and f"- {rep['warnings'][0]}" in text


# --- growing a study ------------------------------------------------------------------

def sessions(directory) -> list[dict]:
    return store.read_provenance(directory)["sessions"]


def test_raising_samples_grows_the_store_reusing_every_run(tmp_path, capsys):
    argv = ["gsa", "--method", "sobol", "--model", LINEAR, "--range", "0:200", "--quiet",
            "--out", str(tmp_path)]
    assert run([*argv, "--samples", "16"], capsys)[0] == cli.EXIT_OK
    before = results(tmp_path).splitlines()
    assert len(before) == 1 + 16 * 8
    assert run([*argv, "--samples", "64"], capsys)[0] == cli.EXIT_OK
    assert sessions(tmp_path)[-1]["new_runs"] == (64 - 16) * 8  # only the new samples ran
    after = results(tmp_path).splitlines()
    assert after[:len(before)] == before  # every earlier row, byte for byte (checks too)
    prov = store.read_provenance(tmp_path)
    assert prov["format"] == store.GLOBAL_FORMAT and prov["design"]["samples"] == 64
    assert [(g["key"], g["from"], g["to"]) for g in prov["grown"]] == [("samples", 16, 64)]
    rows = store.read_rows(tmp_path)  # every row verifies
    assert len(rows) == 64 * 8
    fresh = compare.Sobol(models=LINEAR, range=(0, 200), samples=64).run(tmp_path / "fresh")
    assert [r["output"] for r in rows] == list(fresh.table["output"])  # = a study of N = 64
    rep = report_json(tmp_path, capsys)
    assert rep["runs"][LINEAR]["complete"] == 64
    # the same size again runs nothing; a smaller one is refused
    assert run([*argv, "--samples", "64"], capsys)[0] == cli.EXIT_OK
    assert len(sessions(tmp_path)) == 2
    code, _, err = run([*argv, "--samples", "32"], capsys)
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert "the store holds 64 base samples, and 32 would leave runs out; give 64 or more" in err


def test_raising_trajectories_grows_a_morris_store(tmp_path):
    first = compare.Morris(models=LINEAR, range=(0, 200), trajectories=4).run(tmp_path)
    assert first.sweep.new == 4 * 4
    second = compare.Morris(models=LINEAR, range=(0, 200), trajectories=10).run(tmp_path)
    assert second.sweep.new == 6 * 4
    assert second.report["results"][LINEAR]["complete"] == 10


def test_a_design_that_does_not_extend_is_not_grown(tmp_path, capsys):
    argv = ["gsa", "--method", "delta", "--model", LINEAR, "--range", "0:200", "--quiet",
            "--out", str(tmp_path)]
    assert run([*argv, "--samples", "100"], capsys)[0] == cli.EXIT_OK
    code, _, err = run([*argv, "--samples", "200"], capsys)
    assert code == cli.EXIT_BAD_INPUT
    assert "a delta design of another size is another design (it does not extend)" in err


def as_global_format_2(directory) -> None:
    """Turn a store into one as the format 2 code wrote it: the design's size in the rows'
    checks."""
    prov = json.loads((directory / store.PROVENANCE).read_text())
    prov["format"] = store.GLOBAL_FORMAT_2
    (directory / store.PROVENANCE).write_text(json.dumps(prov))
    columns = store.table_of(prov).columns
    sweep = store.digest(prov)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow((*columns, "check"))
    for r in csv.DictReader(io.StringIO(results(directory))):
        cells = {c: r.get(c, "") for c in columns}  # (format 2: a user model's empty metrics)
        w.writerow([*cells.values(), store.check(cells, sweep, columns)])
    (directory / store.RESULTS).write_text(out.getvalue())


def test_a_format_2_store_grows_as_it_is(tmp_path):
    compare.Sobol(models=LINEAR, range=(0, 200), samples=8).run(tmp_path)
    as_global_format_2(tmp_path)
    old_table = results(tmp_path)
    assert len(store.read_rows(tmp_path)) == 64
    grown = compare.Sobol(models=LINEAR, range=(0, 200), samples=16).run(tmp_path)
    assert grown.sweep.new == 64 and not grown.sweep.rejected
    assert store.read_provenance(tmp_path)["format"] == store.GLOBAL_FORMAT_2
    assert len(store.read_rows(tmp_path)) == 128
    # A crash after the provenance grew and before the table was rewritten: the rows
    # signed at the old size still verify.
    (tmp_path / store.RESULTS).write_text(old_table)
    rows, rejected = store.load_rows(tmp_path)
    assert len(rows) == 64 and rejected == []


def test_the_committed_stores_still_report(tmp_path, capsys):
    import shutil
    from pathlib import Path

    docs = Path(__file__).parent.parent / "docs" / "global-sensitivity"
    for name in ("morris-analytic", "sobol-analytic-top6"):
        shutil.copytree(docs / name, tmp_path / name)
        rep = report_json(tmp_path / name, capsys)
        committed = json.loads((docs / name / "report.json").read_text())
        for m, by_param in committed["models"].items():
            for p, x in by_param.items():
                assert {k: v for k, v in rep["models"][m][p].items()
                        if k in x and k != "convergence"} == \
                    {k: v for k, v in x.items() if k != "convergence"}
        assert rep["convergence"]["analytic"]["sizes"][-1] in (20, 128)


# --- Python: SALib's ProblemSpec, errors in Python's words, figures on your Axes ------

def test_problemspec_round_trip_and_the_design_in_salib():
    from SALib import ProblemSpec

    study = compare.Sobol(models="models_for_tests:ishigami", samples=16,
                          bounds=ISHIGAMI_BOUNDS, params=["x1", "x2", "x3"])
    spec = study.problem()
    assert isinstance(spec, ProblemSpec)
    assert spec["names"] == ["x1", "x2", "x3"] and spec["bounds"] == [list(PI)] * 3
    again = compare.Sobol(models="models_for_tests:ishigami", samples=16, problem=spec)
    assert again.plan().record() == study.plan().record()
    salib = ProblemSpec(dict(spec)).sample_sobol(16, calc_second_order=True, scramble=True,
                                                 seed=0).samples
    assert np.array_equal(salib, study.matrix())  # the design is SALib's, bit for bit
    grouped = compare.Morris(models=LINEAR, trajectories=4,
                             problem={"names": ["x1", "x2", "x3"], "bounds": [[0, 2]] * 3,
                                      "groups": ["g", "g", "x3"]})
    spec = grouped.problem()
    assert spec["groups"] == ["g", "g", "x3"]
    assert np.array_equal(ProblemSpec(dict(spec)).sample_morris(4, num_levels=4,
                                                                seed=0).samples,
                          grouped.matrix())
    assert compare.Morris(models=LINEAR, trajectories=4, problem=spec).plan().record() == \
        grouped.plan().record()


@pytest.mark.parametrize("kwargs, message", [
    ({"problem": {"names": ["x1"], "bounds": [[0, 1]]}, "params": ["x1"]},
     "give problem, or params, bounds and groups, not both"),
    ({"problem": {"names": ["x1"], "bounds": [[0, 1]], "dists": ["norm"]}},
     "only|uniformly"),
    ({"problem": {"names": ["x1", "x2"], "bounds": [[0, 1]]}}, "2 names and 1 bounds"),
])
def test_bad_problems_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        compare.Sobol(models=LINEAR, **kwargs).plan()


@pytest.mark.parametrize("study, python, cli_text", [
    (lambda: compare.FAST(models=LINEAR, samples=64),
     "samples=64: eFAST needs N > 4 M^2 = 64", "--samples 64: eFAST needs"),
    (lambda: compare.Sobol(models=LINEAR, groups={"a": ["x1", "nope"]}),
     "groups: 'nope' of group 'a' is not one of the parameters varied",
     "--groups: 'nope' of group 'a'"),
    (lambda: compare.Delta(models=LINEAR, groups={"a": ["x1", "x2"]}),
     "groups: SALib's delta takes no groups", "--groups: SALib's delta"),
    (lambda: compare.Sobol(models=LINEAR, groups="front=x1"),
     "groups='front=x1': give \"truck\"", "--groups front=x1: give"),
    (lambda: compare.Sobol(models="models_for_tests:ishigami", groups="truck"),
     "groups='truck': the trucks' groups", "--groups truck: the trucks' groups"),
])
def test_python_errors_name_python_arguments(study, python, cli_text):
    with pytest.raises(compare.api.ArgumentError) as info:
        study().plan()
    assert python in str(info.value) and "--" not in str(info.value)
    assert flag_message(info.value).startswith(cli_text)


def test_every_figure_draws_on_the_callers_axes(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    sobol = compare.Sobol(models=LINEAR, range=(0, 200), samples=16).run(tmp_path / "s")
    morris = compare.Morris(models=LINEAR, range=(0, 200), trajectories=4).run(tmp_path / "m")
    pawn = compare.PAWN(models=LINEAR, range=(0, 200), samples=60).run(tmp_path / "p")
    fig = Figure()
    axes = fig.subplots(2, 3).ravel()
    assert sobol.plot_indices(ax=axes[0]) is axes[0]
    assert sobol.plot_convergence(ax=axes[1], index="S1") is axes[1]
    assert sobol.plot_s2(ax=axes[2]) is axes[2]
    assert morris.plot_indices(ax=axes[3]) is axes[3]
    assert morris.plot_convergence(ax=axes[4]) is axes[4]
    assert pawn.plot_indices(ax=axes[5]) is axes[5]
    assert [t.get_text() for t in axes[3].texts if t.get_text() in ("x1", "x2", "x3")] \
        and "μ*" in axes[3].get_xlabel() and "σ" in axes[3].get_ylabel()
    assert len(axes[2].images) == 1  # the S2 heatmap
    assert len(axes[2].texts) == 3 * 2  # each pair's S2, both sides of the diagonal
    with pytest.raises(ValueError, match="second-order indices are Sobol's"):
        morris.plot_s2()
    for name in ("report.md", "report.json", "sobol.png", "convergence.png", "s2.png"):
        assert name in compare.api.write_report(tmp_path / "s")["files"]
    assert gsa_report.figure(sobol.report) is not None
