"""Global sensitivity (Morris, Sobol') on the engine, with user models and the trucks.

Truths: closed-form Sobol' indices of the Ishigami function (a = 7, b = 0.1), of a
linear model (S1 = ST = a_i^2 Var x_i / sum) and of x1 x2 + x3 (an interaction
with known S1, ST, S2); exact Morris elementary effects of a linear model (every
effect a_i (hi - lo), sigma 0); on the truck, the OAT study of the same
parameters (insensitive c_ft, m_f; sensitive m, A). Engine: a killed study
resumes to the outputs the model gives; serial = pool = Dask.

The user models live in tests/models_for_tests.py so that workers import them by
name, as they would a user's.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import compare
import models_for_tests
from compare import cli
from compare.analysis import gsa
from compare import store
from compare.analysis.designs import Morris, Sobol
from compare.analysis.problem import Problem
from compare.engine.plan import GlobalPlan
from helpers import one_line_error, results, wait_for_first_flush, without_timing

TESTS = Path(__file__).parent
PI = ("-3.141592653589793:3.141592653589793",)


def ishigami_truth(a=7.0, b=0.1):
    """Closed-form first and total indices of the Ishigami function on [-pi, pi]^3."""
    pi = math.pi
    v1 = 0.5 * (1 + b * pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = 8 * b**2 * pi**8 / 225
    v = v1 + v2 + v13
    return {"x1": (v1 / v, (v1 + v13) / v), "x2": (v2 / v, v2 / v), "x3": (0.0, v13 / v)}


def assert_within_intervals(indices: dict, truth: dict) -> None:
    for p, (s1, st) in truth.items():
        r = indices[p]
        assert abs(r["S1"] - s1) <= r["S1_conf"], (p, "S1", r["S1"], s1, r["S1_conf"])
        assert abs(r["ST"] - st) <= r["ST_conf"], (p, "ST", r["ST"], st, r["ST_conf"])


def test_ishigami_through_the_cli_sobol_indices_within_their_intervals(tmp_path, capsys):
    bounds = [f"--bounds=x{i}={PI[0]}" for i in (1, 2, 3)]
    argv = ["gsa", "--method", "sobol", "--model", "models_for_tests:ishigami", *bounds,
            "--samples", "1024", "--seed", "0", "--out", str(tmp_path)]
    assert cli.main(argv) == cli.EXIT_OK
    out = capsys.readouterr().out
    assert out.startswith("sobol on models_for_tests:ishigami: N (2D + 2) = 1024 x 8 = 8192 "
                          "runs per model")
    assert cli.main(["report", str(tmp_path), "--json"]) == cli.EXIT_OK
    rep = json.loads(capsys.readouterr().out)
    assert rep["method"] == "sobol" and set(rep["models"]) == {"models_for_tests:ishigami"}
    indices = rep["models"]["models_for_tests:ishigami"]
    assert set(indices["x1"]) >= {"S1", "S1_conf", "ST", "ST_conf"}
    assert_within_intervals(indices, ishigami_truth())
    assert rep["runs"]["models_for_tests:ishigami"]["complete"] == 1024
    assert (tmp_path / "sobol.png").stat().st_size > 0 and (tmp_path / "report.md").exists()


def test_ishigami_through_the_api_the_model_object_itself(tmp_path):
    study = compare.Sobol(models=models_for_tests.ishigami, samples=1024, seed=1,
                          bounds={f"x{i}": (-math.pi, math.pi) for i in (1, 2, 3)})
    assert study.n_runs() == 8192
    result = study.run(tmp_path)
    df = result.indices()
    assert list(df.columns[:4]) == ["S1", "S1_conf", "ST", "ST_conf"]
    by_param = df.loc["models_for_tests:ishigami"].to_dict("index")
    assert_within_intervals(by_param, ishigami_truth())
    assert len(result.table) == 8192 and result.agreement() is None
    (fig,) = result.figures()
    assert len(fig.axes) == 1


def test_linear_model_has_S1_equal_ST_in_closed_form(tmp_path):
    # x_i ~ U(0, 2) (0..200 % of 1): Var(a_i x_i) = a_i^2 / 3, S1 = ST = a_i^2 / sum a^2.
    result = compare.Sobol(models="models_for_tests:linear", range=(0, 200),
                           samples=512).run(tmp_path)
    total = sum(a * a for a in models_for_tests.LINEAR_A.values())
    truth = {p: (a * a / total,) * 2 for p, a in models_for_tests.LINEAR_A.items()}
    assert_within_intervals(result.report["results"]["models_for_tests:linear"]["indices"],
                            truth)


def test_a_product_term_gives_the_closed_form_interaction(tmp_path):
    # x1 x2 + x3 on [0, 1]^3: V1 = V2 = 1/48, V3 = 1/12, V12 = 1/144, V = 19/144.
    result = compare.Sobol(models="models_for_tests:product", range=(0, 200),
                           samples=1024).run(tmp_path)
    r = result.report["results"]["models_for_tests:product"]
    assert_within_intervals(r["indices"], {"x1": (3 / 19, 4 / 19), "x2": (3 / 19, 4 / 19),
                                           "x3": (12 / 19, 12 / 19)})
    s2 = r["S2"]["x1,x2"]
    assert abs(s2["S2"] - 1 / 19) <= s2["S2_conf"]
    assert abs(r["S2"]["x1,x3"]["S2"]) <= r["S2"]["x1,x3"]["S2_conf"]


def test_morris_elementary_effects_of_a_linear_model_are_exact(tmp_path):
    result = compare.Morris(models="models_for_tests:linear", range=(0, 200),
                            trajectories=6).run(tmp_path)
    for p, a in models_for_tests.LINEAR_A.items():
        r = result.report["results"]["models_for_tests:linear"]["indices"][p]
        assert r["mu"] == pytest.approx(a * 2, rel=1e-12)  # a_i (hi - lo), hi - lo = 2
        assert r["mu_star"] == pytest.approx(abs(a) * 2, rel=1e-12)
        assert r["sigma"] == pytest.approx(0, abs=1e-12)
    product = compare.Morris(models="models_for_tests:product", range=(0, 200),
                             trajectories=6).run(tmp_path / "product")
    ind = product.report["results"]["models_for_tests:product"]["indices"]
    assert ind["x3"]["mu_star"] == pytest.approx(1, rel=1e-12) and ind["x3"]["sigma"] < 1e-12
    assert ind["x1"]["sigma"] > 0.1 and ind["x2"]["sigma"] > 0.1  # the effect of x1 is x2


def test_failed_runs_are_rows_and_leave_out_their_trajectories(tmp_path):
    done = compare.Morris(models="models_for_tests:linear_failing_above", range=(0, 200),
                          trajectories=8).run(tmp_path)
    failed = [r for r in done.report["rows"] if r["status"] == "failed"]
    assert failed and all(r["reason"].startswith("RuntimeError: no convergence at x1 =")
                          and r["output"] is None for r in failed)
    r = done.report["results"]["models_for_tests:linear_failing_above"]
    bad = {int(f["sample"]) // 4 for f in failed}  # trajectories of D + 1 = 4 runs
    assert r["failed"] == len(failed) and r["complete"] == 8 - len(bad) >= 2
    for p, a in models_for_tests.LINEAR_A.items():  # the complete ones are still exact
        assert r["indices"][p]["mu"] == pytest.approx(2 * a, rel=1e-12)


def test_morris_on_the_truck_agrees_with_oat_on_insensitive_and_sensitive(tmp_path):
    params = ["c_ft", "m_f", "m", "A"]
    oat = compare.OAT(params=params, levels=range(50, 151, 25)).run(tmp_path / "oat")
    memberships = oat.indices()["not sensitive"].loc["analytic"]
    assert memberships["c_ft"] == memberships["m_f"] == 1  # OAT: every step in set 1
    assert memberships["m"] < 1 and memberships["A"] < 1

    result = compare.Morris(params=params, trajectories=4).run(tmp_path / "morris",
                                                              oat=tmp_path / "oat")
    mu_star = result.indices()["mu_star"].loc["analytic"]
    for quiet in ("c_ft", "m_f"):
        for loud in ("m", "A"):
            assert mu_star[quiet] < 0.02 * mu_star[loud]
    versus = result.report["oat"]["models"]["analytic"]["within"]  # the OAT levels: 50..150 %
    assert set(versus["global"][:2]) == set(versus["oat"][:2]) == {"m", "A"}
    assert versus["disagree"] == []
    assert result.versus_oat().loc[("analytic", "A"), "oat_rank_within"] in (1, 2)


def test_a_killed_global_study_resumes_to_the_models_outputs(tmp_path):
    args = ["gsa", "--method", "morris", "--model", "models_for_tests:slow_ishigami",
            *[f"--bounds=x{i}={PI[0]}" for i in (1, 2, 3)], "--trajectories", "60",
            "--quiet", "--out", str(tmp_path)]
    env = {**os.environ, "PYTHONPATH": f"{TESTS}:{os.environ.get('PYTHONPATH', '')}"}
    proc = subprocess.Popen([sys.executable, "-m", "compare", *args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_first_flush(proc, tmp_path)
    proc.kill()  # SIGKILL: no cleanup at all
    proc.wait()
    saved = store.read_rows(tmp_path)
    assert 0 < len(saved) < 240  # killed in the middle
    assert cli.main(args) == cli.EXIT_OK
    rows = store.read_rows(tmp_path)
    plan = GlobalPlan("morris", models=("models_for_tests:slow_ishigami",),
                      bounds={f"x{i}": (-math.pi, math.pi) for i in (1, 2, 3)},
                      trajectories=60)
    by_id = {r["sample"]: r for r in rows}
    assert len(rows) == 240 and all(r["status"] == "ok" for r in rows)
    for s in plan.samples():  # each output is the model's at the sample's point
        assert by_id[s.id]["output"] == models_for_tests.ishigami(s.point)
    y = [models_for_tests.ishigami(s.point) for s in plan.samples()]
    direct = plan.design.analyze(y)["indices"]
    assert compare.GlobalResult(tmp_path).report["results"][
        "models_for_tests:slow_ishigami"]["indices"] == direct


@pytest.mark.parametrize("how", [["--jobs", "2"], ["--executor", "dask-local:2"]])
def test_serial_pool_and_dask_give_the_same_table(tmp_path, how):
    args = ["gsa", "--method", "morris", "--model", "models_for_tests:ishigami",
            *[f"--bounds=x{i}={PI[0]}" for i in (1, 2, 3)], "--trajectories", "10", "--quiet"]
    assert cli.main([*args, "--out", str(tmp_path / "serial")]) == cli.EXIT_OK
    assert cli.main([*args, *how, "--out", str(tmp_path / "other")]) == cli.EXIT_OK
    assert without_timing(results(tmp_path / "other")) == without_timing(
        results(tmp_path / "serial"))


def test_the_global_table_holds_the_samples_varied_values(tmp_path):
    compare.Morris(models="models_for_tests:ishigami", trajectories=2, params=["x1", "x3"],
                   bounds={"x1": (-1, 1), "x3": (0, 2)}).run(tmp_path)
    header = results(tmp_path).splitlines()[0].split(",")
    assert header == ["model", "sample", "x1", "x3", "output", "status", "reason", "wall_s",
                      "steps", "function_evaluations", "error_estimate",
                      "check"]  # (format 4: the model's declared outputs only, no truck column)
    rows = store.read_rows(tmp_path)
    assert [r["sample"] for r in rows] == [str(i) for i in range(6)]
    grid = (-1, -1 / 3, 1 / 3, 1)  # Morris' 4-level grid on [-1, 1]
    assert all(any(r["x1"] == pytest.approx(g, abs=1e-12) for g in grid) for r in rows)


def test_a_user_model_runs_through_the_oat_sweep(tmp_path, capsys):
    argv = ["sweep", "--model", "models_for_tests:linear", "--params", "x1,x3",
            "--levels", "50:150:50", "--quiet", "--out", str(tmp_path)]
    assert cli.main(argv) == cli.EXIT_OK
    rows = store.read_rows(tmp_path)
    assert [(r["param"], r["level_pct"]) for r in rows] == [
        ("x1", 50), ("x1", 100), ("x1", 150), ("x3", 50), ("x3", 100), ("x3", 150)]
    for r in rows:
        point = {**models_for_tests.linear.parameters, r["param"]: r["value"]}
        assert r["output"] == models_for_tests.linear(point) and "kinematics" not in r
    assert cli.main(["report", str(tmp_path), "--json"]) == cli.EXIT_OK
    assert json.loads(capsys.readouterr().out)["models"]["models_for_tests:linear"]["x3"][
        "si_worst"] == pytest.approx(100 * (3 - 1) / 1 / 50)  # x3 0.5 -> 1: output 1 -> 3


@pytest.mark.parametrize("argv, message", [
    (["--method", "sobol", "--samples", "100"], "power of 2"),
    (["--method", "morris", "--bounds", "k_rs=-1:5e5"], "'k_rs' = -1.0 is out of range"),
    (["--method", "morris", "--range", "150:50"], "--range '150:50'"),
    (["--method", "morris", "--range", "0:100"], "'m' = 0.0 is out of range"),
    (["--method", "morris", "--params", "m,nope"], "unknown parameter 'nope'"),
    (["--method", "morris", "--params", "m", "--bounds", "k_rs=1:2"],
     "not one of the parameters varied"),
    (["--method", "sobol", "--trajectories", "5"], "Sobol' takes samples"),
    (["--method", "morris", "--trajectories", "1"], "--trajectories 1"),
    (["--method", "morris", "--model", "no_such_module:f"], "cannot import module"),
    (["--method", "morris", "--model", "models_for_tests:ishigami"],
     "parameter 'x1' has base value 0"),
    (["--method", "morris", "--model", "models_for_tests:linear", "--rtol", "1e-6"],
     "takes no rtol"),
    (["--method", "morris", "--model", "models_for_tests:named_like_a_column"],
     "parameter 'output' has the name of a column of the store"),
])
def test_bad_gsa_input_exits_2_with_one_line(tmp_path, capsys, argv, message):
    code = cli.main(["gsa", *argv, "--quiet", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert message in err
    assert not (tmp_path / "x").exists()


def test_designs_are_reproducible_from_their_seed():
    problem = Problem(("a", "b"), ((0.0, 1.0), (2.0, 3.0)))
    assert np.array_equal(Morris(problem, 5, seed=3).matrix, Morris(problem, 5, seed=3).matrix)
    assert not np.array_equal(Sobol(problem, 8, 1).matrix, Sobol(problem, 8, 2).matrix)
    plan = GlobalPlan("sobol", params=("m", "A"), n=8)
    assert [s.id for s in plan.samples()] == [str(i) for i in range(48)]
    assert all(s.point["k_rs"] == 4e5 for s in plan.samples())  # the others at base


def test_rank_correlation_of_known_orderings():
    assert gsa.rank_correlation(["a", "b", "c"], ["a", "b", "c"])["spearman"] == 1
    assert gsa.rank_correlation(["a", "b", "c"], ["c", "b", "a"])["spearman"] == -1
    assert gsa.rank_correlation(["a", "b"], ["b", "a"])["spearman"] is None


def test_a_model_defined_in_place_runs_here_and_is_refused_for_workers(tmp_path):
    def cube(x):
        return x["u"] ** 3

    cube.parameters, cube.name = {"u": 1.0}, "cube"
    result = compare.Morris(models=cube, trajectories=3, range=(0, 200)).run(tmp_path / "a")
    assert result.models == ["cube"] and result.indices().loc[("cube", "u"), "mu_star"] > 0
    with pytest.raises(ValueError, match="cannot be sent to worker processes"):
        compare.Morris(models=cube, trajectories=3, range=(0, 200)).run(tmp_path / "b", jobs=2)
    assert not (tmp_path / "b").exists()


def test_a_global_store_is_locked_and_read_only_as_what_it_is(tmp_path, capsys):
    argv = ["gsa", "--method", "morris", "--model", "models_for_tests:linear",
            "--trajectories", "2", "--quiet", "--out", str(tmp_path)]
    with store.locked(tmp_path):  # another writer holds the store
        assert cli.main(argv) == cli.EXIT_BAD_INPUT
    assert "is being written by another sweep (host" in capsys.readouterr().err
    assert cli.main(argv) == cli.EXIT_OK
    with pytest.raises(store.StoreError, match="holds a global study"):
        compare.StudyResult(tmp_path)
    assert cli.main(["sweep", "--model", "models_for_tests:linear", "--levels", "1:2",
                     "--quiet", "--out", str(tmp_path)]) == cli.EXIT_BAD_INPUT
    assert "it holds a global study, and an OAT sweep is requested" in capsys.readouterr().err


def test_the_agreement_of_two_models_compares_indices_and_rankings(tmp_path):
    def twice(x):
        return 2 * models_for_tests.linear(x)

    twice.parameters, twice.name = models_for_tests.linear.parameters, "twice"
    result = compare.Morris(models=["models_for_tests:linear", twice], range=(0, 200),
                            trajectories=4).run(tmp_path)
    agr = result.report["agreement"]
    assert agr["models"] == ["models_for_tests:linear", "twice"]
    assert agr["spearman"] == 1 and agr["kendall"] == 1 and agr["same_top"]
    for p, a in models_for_tests.LINEAR_A.items():  # mu* = |a| (hi - lo), doubled
        assert agr["params"][p]["mu_star_diff"] == pytest.approx(2 * abs(a) * 2 - abs(a) * 2)
        assert not agr["params"][p]["mu_star_within_conf"]  # exact effects: intervals 0
    assert list(result.agreement()["rank_twice"]) == [3, 2, 1]  # x1, x2, x3: |a| 1, 2, 4


def test_a_truck_object_keeps_its_own_kinematics_and_options(tmp_path):
    from firetruck_core import OutputGrid

    truck = compare.Truck("analytic", kinematics="exact", options={"grid": OutputGrid(t_end=2.0)})
    result = compare.OAT(models=[truck], params=["m"], levels=[50, 100]).run(tmp_path)
    assert list(result.table["kinematics"]) == ["exact", "exact"]
    assert result.table["rms"].iloc[1] == truck({})["rms"]  # the base point, the same truck
    settings = store.read_provenance(tmp_path)["settings"]["analytic"]
    assert settings["kinematics"] == "exact" and settings["grid"]["t_end"] == 2.0
