"""The Python API against the command line and the models it wraps."""

import csv
import subprocess
import sys

import pytest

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
