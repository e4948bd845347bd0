"""Verification of any pair of models (`--model A,B`, `verify`, `report --against`), on the
worked quarter-car pair (examples/quarter_car) and the test models.

Truths: the quarter car's two implementations agree to ~1e-8 (its own tests check both
against the closed-form linear limit); a pair with one model 2 % heavy must be flagged;
`models_for_tests:linear` is sum a_i x_i, so reference points follow in closed form.
"""

import json

import pytest

from compare import cli
from compare.engine import user_models
from compare.engine.plan import model_names

PAIR = "quarter_car.ode:model,quarter_car.mbs:model"
BROKEN = "quarter_car.ode:model,quarter_car.broken:heavy_body"
SWEEP = ["sweep", "--params", "m_s,s", "--levels", "90:110:10", "--quiet"]


def run(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def pair_store(tmp_path_factory):
    directory = tmp_path_factory.mktemp("pair") / "store"
    assert cli.main([*SWEEP, "--model", PAIR, "--out", str(directory)]) == cli.EXIT_OK
    return directory


def test_a_list_of_models_is_the_reference_first():
    assert model_names("both,models_for_tests:linear") == ("analytic", "mbs",
                                                           "models_for_tests:linear")
    with pytest.raises(ValueError, match="empty name"):
        model_names("analytic,,mbs")


def test_the_report_of_a_pair_has_the_agreement_keys(pair_store, capsys):
    code, out, _ = run(["report", str(pair_store), "--json"], capsys)
    agr = json.loads(out)["agreement"]
    assert code == cli.EXIT_OK
    # (the keys name the output, the quarter car's rms_a_s: issue 29)
    assert {"models", "same_set_fraction", "steps_compared", "max_rms_a_s_rel_diff",
            "worst_param", "params"} <= set(agr)
    assert agr["models"] == list(model_names(PAIR)) and agr["max_rms_a_s_rel_diff"] < 1e-6
    assert not agr["flagged"] and agr["same_set_fraction"] == 1.0


def test_a_user_model_report_uses_only_what_the_model_declares(pair_store, capsys):
    code, out, _ = run(["report", str(pair_store)], capsys)
    assert code == cli.EXIT_OK
    assert "paper" not in out and "kinematics" not in out and "Table 2" not in out
    assert "`rms_a_s` (m/s^2)" in out
    from compare.reports import oat
    from compare.reports.outputs import unit_of

    rep = oat.build(pair_store)
    assert unit_of("m_s", rep) == "kg" and unit_of("s", rep) == "-"
    assert "paper" not in json.loads(json.dumps(oat.to_json(rep)))


def test_a_model_two_percent_heavy_is_flagged_by_the_report(tmp_path, capsys):
    directory = tmp_path / "broken"
    assert cli.main([*SWEEP, "--model", BROKEN, "--out", str(directory)]) == cli.EXIT_OK
    code, out, _ = run(["report", str(directory), "--json"], capsys)
    agr = json.loads(out)["agreement"]
    assert agr["flagged"] and agr["max_rms_a_s_rel_diff"] > 1e-2
    _, text, _ = run(["report", str(directory)], capsys)
    assert "Flagged: the models disagree" in text


def test_two_stores_of_one_plan_compare_as_one(pair_store, tmp_path, capsys):
    other = tmp_path / "heavy"
    assert cli.main([*SWEEP, "--model", "quarter_car.broken:heavy_body",
                     "--out", str(other)]) == cli.EXIT_OK
    code, out, _ = run(["report", str(pair_store), "--against", str(other), "--json"], capsys)
    assert code == cli.EXIT_FAILED  # flagged (#33: --against exits 1 like verify)
    agr = json.loads(out)["agreement"]
    assert agr["models"] == ["quarter_car.ode:model", "quarter_car.broken:heavy_body"]
    assert {"same_set_fraction", "steps_compared", "max_rms_rel_diff", "worst_param",
            "params"} <= set(agr) and agr["flagged"]


def test_stores_of_different_plans_are_refused_naming_the_difference(pair_store, tmp_path,
                                                                    capsys, one_line_error):
    other = tmp_path / "fewer"
    assert cli.main(["sweep", "--params", "m_s", "--levels", "90:110:10", "--quiet",
                     "--model", "quarter_car.mbs:model", "--out", str(other)]) == cli.EXIT_OK
    code, _, err = run(["report", str(pair_store), "--against", str(other)], capsys)
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert "different plans (plan params: ['m_s', 's'] against ['m_s'])" in err


def test_verify_passes_the_worked_pair_and_fails_the_broken_one(capsys):
    code, out, _ = run(["verify", "--model", PAIR, "--points", "2", "--json"], capsys)
    result = json.loads(out)
    assert code == cli.EXIT_OK and result["passed"], result
    names = [r["name"] for r in result["rungs"]]
    assert names == ["agreement", "series", "self-convergence", "determinism",
                     "self-convergence", "determinism"]
    code, out, _ = run(["verify", "--model", BROKEN, "--points", "0", "--json"], capsys)
    result = json.loads(out)
    assert code == 1 and not result["passed"]
    assert [r["name"] for r in result["rungs"] if not r["passed"]] == ["agreement", "series"]


def test_reference_points_in_closed_form(tmp_path, capsys):
    """models_for_tests:linear is x1 - 2 x2 + 4 x3: the expected values are exact."""
    good = tmp_path / "good.csv"
    good.write_text("x1,x2,expected,tolerance\n1,1,3,1e-12\n2,0.5,5,1e-12\n")
    code, out, _ = run(["verify", "--model", "models_for_tests:linear", "--reference",
                        str(good), "--json"], capsys)
    rungs = {r["name"]: r for r in json.loads(out)["rungs"]}
    assert code == cli.EXIT_OK and rungs["reference"]["passed"]
    bad = tmp_path / "bad.csv"
    bad.write_text("x1,expected,tolerance\n1,3.1,0.01\n")
    code, out, _ = run(["verify", "--model", "models_for_tests:linear", "--reference",
                        str(bad)], capsys)
    assert code == 1 and "FAIL  reference" in out


@pytest.mark.parametrize("content, message", [
    ("x9,expected,tolerance\n1,1,1\n", "column 'x9' is not a parameter"),
    ("x1,expected\n1,1\n", "needs a header"),
    ("x1,expected,tolerance\n1,abc,1\n", "line 2: every cell must be a number"),
])
def test_a_bad_reference_file_is_one_line(tmp_path, capsys, one_line_error, content, message):
    path = tmp_path / "ref.csv"
    path.write_text(content)
    code, _, err = run(["verify", "--model", "models_for_tests:linear", "--reference",
                        str(path)], capsys)
    assert code == cli.EXIT_BAD_INPUT and message in err
    one_line_error(err)


@pytest.mark.parametrize("spec, message", [
    ("models_for_tests:linear,models_for_tests:named_like_a_column", "lacks parameter"),
    ("analytic,models_for_tests:linear", "not with the trucks"),
    ("no_such_module:f", "cannot import module"),
])
def test_models_that_do_not_fit_are_refused_before_anything_runs(tmp_path, capsys,
                                                                 one_line_error, spec, message):
    code, _, err = run([*SWEEP[:1], "--model", spec, "--levels", "50:100", "--quiet",
                        "--out", str(tmp_path / "s")], capsys)
    assert code == cli.EXIT_BAD_INPUT and message in err
    one_line_error(err)
    assert not (tmp_path / "s").exists()


def test_a_model_that_raises_is_a_failed_run_with_its_reason(tmp_path):
    from compare.engine.sweep import run_task, tasks
    from compare.engine.plan import Plan

    plan = Plan(models=("models_for_tests:linear_failing_above",), params=("x1",),
                levels=(100, 200))
    rows = [run_task(t) for t in tasks(plan)]
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(failed) == 1 and "no convergence at x1 = 2" in failed[0]["reason"]


def test_a_declared_unit_is_recorded_and_a_bare_function_declares_nothing():
    declared = user_models.UserModel.load("quarter_car.mbs:model").record()
    assert declared["units"]["k_s"] == "N/m^s" and declared["output_unit"] == "m/s^2"
    record = user_models.UserModel.load("models_for_tests:linear").record()
    # what it declares (nothing), the SHA-256 of its source and what it imports that matters
    # (and, issue 29, that its parameter set is not the trucks', for the store to read)
    assert {k: v for k, v in record.items() if k not in ("sources", "imports")} == {
        "model": "models_for_tests:linear", "truck_parameters": False}
    assert list(record["sources"]) == ["models_for_tests.py"] and record["imports"] == []


def test_a_model_may_return_a_response(tmp_path):
    """The truck's own Response through a model of yours: the same RMS as the truck's."""
    import compare

    result = compare.OAT(models="models_for_tests:truck_response", params=["v"],
                         levels=[80, 100]).run(tmp_path / "s")
    rows = {r["level_pct"]: r for r in result.report["rows"]}
    assert rows[100]["status"] == "ok"
    assert rows[100]["output"] == compare.simulate("analytic").rms  # (its one output, named
    # `output`: it declares none; issue 29)


def test_a_model_that_hangs_is_a_failed_run_with_its_reason(tmp_path, capsys):
    """Serial, in this process: the run past the model's max_wall_s is stopped and failed."""
    code = cli.main(["sweep", "--model", "models_for_tests:hangs", "--params", "x1",
                     "--levels", "100:200:100", "--quiet", "--out", str(tmp_path / "s")])
    assert code == cli.EXIT_OK
    import compare

    rows = {r["level_pct"]: r for r in compare.StudyResult(tmp_path / "s").report["rows"]}
    assert rows[100]["status"] == "ok"
    assert rows[200]["status"] == "failed"
    assert "longer than the model's max_wall_s of 1 s" in rows[200]["reason"]
