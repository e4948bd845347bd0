"""The Python API against the command line and the models it wraps."""

import csv
import subprocess
import sys

import pytest

from compare.cli.options import flag_message

import compare
from analytic_model import Settings, simulate
from compare.engine.plan import Plan
from firetruck_core import nominal


def test_simulate_is_the_model_run():
    """Truth: the model package called directly with the same settings."""
    r = compare.simulate("analytic", {"k_rs": 2e5}, kinematics="exact")
    direct = simulate(nominal().replace(k_rs=2e5), Settings(kinematics="exact"))
    assert r.rms == direct.rms


def test_simulate_refuses_an_option_the_model_does_not_take():
    with pytest.raises(ValueError, match="option 'backend' is not an option of model 'mbs'"):
        compare.simulate("mbs", backend="scipy")


def test_each_model_gets_its_own_options_in_a_plan_of_both():
    plan = Plan(models=("analytic", "mbs"), params=("m",), levels=(50, 51),
                kinematics="small-angle", options={"backend": "scipy", "gravity": True})
    analytic, mbs = plan.settings("analytic"), plan.settings("mbs")
    assert analytic.backend == "scipy" and analytic.gravity and mbs.gravity
    assert analytic.kinematics == "small-angle" and plan.kinematics_of("mbs") == "exact"
    with pytest.raises(ValueError, match="not an option of any model"):
        Plan(models=("analytic", "mbs"), params=("m",), levels=(50, 51),
             options={"no_such_option": 1})
    with pytest.raises(ValueError, match="option 'backend' is not an option of model 'mbs'"):
        Plan(models=("mbs",), params=("m",), levels=(50, 51), options={"backend": "scipy"}).settings("mbs")


def test_options_not_given_are_left_out_in_one_place(tmp_path):
    """(issue 29: resolve once) The command line hands over every option, None for one not
    given; the registry, where models are resolved, leaves those out (`given_options`);
    the Truck and the plan receive clean options, and a None reaching a Truck is refused.
    Truth: the model's own defaults, and the source of the three places that dropped them."""
    import ast
    from pathlib import Path

    from compare.cli.commands import build_parser
    from compare.cli.options import model_options
    from compare.engine import models

    args = build_parser().parse_args(["sweep", "--out", str(tmp_path), "--accuracy", "1e-6"])
    given = model_options(args)
    assert given["accuracy"] == 1e-6 and given["rtol"] is None  # not filtered at the CLI
    truck = models.resolve("analytic", options=given)
    assert dict(truck.options) == {"accuracy": 1e-6}
    assert truck.settings() == Settings(accuracy=1e-6)
    plan = Plan(models=("analytic", "mbs"), params=("m",), levels=(50, 51), options=given)
    assert plan.options == {"accuracy": 1e-6}
    assert plan.record()["plan"]["options"] == {"accuracy": 1e-6}
    assert [dict(plan.model(m).options) for m in ("analytic", "mbs")] == [{"accuracy": 1e-6}] * 2
    with pytest.raises(ValueError, match="option 'rtol' of model 'analytic' is None: leave it"):
        compare.Truck("analytic", options={"rtol": None})
    root = Path(compare.__file__).parent
    for name in ("cli/options.py", "engine/models.py", "engine/plan.py"):
        source = ast.unparse(ast.parse((root / name).read_text()))
        assert "if v is not None" not in source, name


def _table(path):
    with open(path, newline="") as f:
        return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(f)]


def test_oat_run_writes_the_store_the_cli_writes(tmp_path):
    """Truth: `python -m compare sweep` on the same plan (same rows, wall time aside)."""
    result = compare.OAT(models="analytic", params=["m", "k_rs"], levels=range(80, 121, 20),
                         options={"rtol": 1e-8}).run(tmp_path / "api")
    subprocess.run([sys.executable, "-m", "compare", "sweep", "--params", "m,k_rs",
                    "--levels", "80:120:20", "--rtol", "1e-8", "--quiet",
                    "--out", str(tmp_path / "cli")], check=True)
    assert _table(tmp_path / "api" / "results.csv") == _table(tmp_path / "cli" / "results.csv")
    assert len(result.table) == 6 and set(result.table["status"]) == {"ok"}
    indices = result.indices()
    assert indices.loc[("analytic", "k_rs"), "steps"] == 2
    memberships = indices.iloc[:, 1:5].sum(axis=1)
    assert memberships.to_numpy() == pytest.approx([1.0, 1.0])
    assert result.agreement() is None  # one model
    rms_fig, si_fig = result.figures()
    assert len(rms_fig.axes) >= 2 and len(si_fig.axes) >= 2
    assert compare.StudyResult(tmp_path / "cli").indices().equals(indices)


# -- messages in Python's terms ----------------------------------------------------------

@pytest.mark.parametrize("call, error, message", [
    (lambda: compare.simulate("foo"), ValueError, "model 'foo': choose from analytic, mbs"),
    (lambda: compare.OAT(params=["m"], levels=[50, 100]).run(jobs="2"), TypeError,
     "jobs must be a whole number of worker processes; got '2'"),
    (lambda: compare.OAT(params=["m"], levels=[50, 100]).run(jobs=0), ValueError,
     "jobs=0: need at least 1"),
    (lambda: compare.OAT(params="m", levels=[50, 100]).plan(), TypeError,
     "params must be a sequence of names, e.g. ['m']; got a string"),
    (lambda: compare.OAT(params=["m", "m"], levels=[50, 100]).plan(), ValueError,
     "params: parameter 'm' is listed twice"),
    (lambda: compare.OAT(params=[], levels=[50, 100]).plan(), ValueError,
     "params: give at least one parameter name"),
    (lambda: compare.OAT(params=["A"], levels=[50, 100], options={"road": "iso8608:C"}).plan(),
     ValueError, "params: parameter 'A' belongs to the sine road"),
    (lambda: compare.Morris(params=["m"], bounds={"m": (1, 2, 3)}).plan(), ValueError,
     "bounds: parameter 'm': (1, 2, 3) is not a pair (low, high) of numbers"),
    (lambda: compare.Morris(params=["m"], bounds={"m": (2e3, 1e3)}).plan(), ValueError,
     "bounds: parameter 'm': (2000, 1000) gives low 2000 >= high 1000"),
    (lambda: compare.Morris(params=["m"], bounds={"k": (1, 2)}).plan(), ValueError,
     "bounds: 'k' is not one of the parameters varied (m)"),
    (lambda: compare.Morris(params=["m"], bounds="m=1:2").plan(), TypeError,
     "bounds must be a mapping"),
    (lambda: compare.Morris(params=["m"], range="50:150").plan(), ValueError,
     "range: '50:150' is not a pair (low, high) of numbers"),
    (lambda: compare.Morris(params=["m"], trajectories=1).plan(), ValueError,
     "trajectories=1: need a whole number from 2 to"),
    (lambda: compare.Sobol(params=["m"], samples=3).plan(), ValueError,
     "samples=3: the Sobol' sequence keeps its balance only for a power of 2"),
    (lambda: compare.Sobol(params=["m"], seed=-1).plan(), ValueError,
     "seed=-1: need a whole number from 0 to"),
    (lambda: compare.OAT(models=5).plan(), ValueError,
     "model 5 is not a model: give 'analytic', 'mbs', 'MODULE:NAME', or an object with "
     "`parameters`"),
])
def test_python_callers_get_python_messages(call, error, message):
    """Truth: the names of the Python arguments; no command-line option (--params,
    --bounds, ...) and no internals (unpacking, kinematics None)."""
    with pytest.raises(error) as info:
        call()
    text = str(info.value)
    assert message in text and "--" not in text, text


def test_the_command_line_names_its_option_for_the_same_error():
    from compare.analysis.designs import ArgumentError

    with pytest.raises(ArgumentError) as info:
        compare.Morris(params=["m"], trajectories=1).plan()
    assert info.value.argument == "trajectories"
    assert flag_message(info.value).startswith("--trajectories 1: need a whole number from 2 to")
