"""Issue #30, the rest of the hostile pass: model lists, global designs, modes, roads and
stores. Each test reproduces one case of the issue (it failed before its fix) and names its
truth; most are a refusal in one line naming the option, or the exit code the faults page
(docs/faults.md) gives the case.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import analytic_model.modes
from compare import cli
from compare import store
from firetruck_core.modes import compare_modes
from helpers import one_line_error

TESTS = Path(__file__).parent
ROOT = TESTS.parent
LINEAR = ["--model", "models_for_tests:linear", "--quiet"]


def run(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def refused(argv, capsys, what, code=cli.EXIT_BAD_INPUT):
    got, out, err = run(argv, capsys)
    assert got == code, (got, out, err)
    one_line_error(err)
    assert what in err, err
    return err


def python_m_compare(*argv, **kwargs):
    """`python -m compare ARGV` in a child process (the tests' models importable)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), str(ROOT)])}
    return subprocess.run([sys.executable, "-m", "compare", *argv], capture_output=True,
                          text=True, env=env, cwd=ROOT, timeout=300, **kwargs)


# -- global designs: groups, sizes, ranges ------------------------------------------------

def test_a_group_named_like_an_ungrouped_parameter_is_refused(tmp_path, capsys):
    """Truth: the group x3 = [x2] would absorb the ungrouped x3 into x2's group (it was
    {"mass": [x1], "x3": [x2, x3]}, exit 0); as 'x1=x2;x2=x1' is refused."""
    refused(["gsa", "--method", "sobol", *LINEAR, "--params", "x1,x2,x3",
             "--groups", "mass=x1;x3=x2", "--samples", "8", "--out", str(tmp_path / "g")],
            capsys, "group 'x3' has the name of parameter 'x3', which is not in it")
    assert not (tmp_path / "g").exists()


def test_a_group_named_after_its_own_member_is_kept(tmp_path, capsys):
    """Truth: x3 = [x2, x3] names the group after one of its own members: no parameter is
    absorbed, the grouping is what was asked."""
    code, _, err = run(["gsa", "--method", "sobol", *LINEAR, "--params", "x1,x2,x3",
                        "--groups", "x3=x2,x3", "--samples", "8", "--out", str(tmp_path)],
                       capsys)
    assert code == cli.EXIT_OK, err
    assert store.read_provenance(tmp_path)["design"]["groups"] == ["x1", "x3", "x3"]


@pytest.mark.parametrize("size, message", [
    (["--method", "sobol", "--samples", "-1"], "--samples -1: must be a whole number >= 1"),
    (["--method", "sobol", "--samples", "0"], "--samples 0: must be a whole number >= 1"),
    (["--method", "morris", "--trajectories", "0"],
     "--trajectories 0: must be a whole number >= 1")])
def test_design_sizes_name_the_option(tmp_path, capsys, size, message):
    """Truth: the option given on the command line (it was the Python argument name)."""
    refused(["gsa", *size, *LINEAR, "--out", str(tmp_path / "s")], capsys, message)


@pytest.mark.parametrize("argv", [["--range", "-50:150"], ["--range=-50:150"]])
def test_a_range_starting_with_a_minus_is_a_value(tmp_path, capsys, argv):
    """Truth: the range's own check (LOW >= 0), not argparse's 'expected one argument'."""
    refused(["gsa", "--method", "sobol", *argv, *LINEAR, "--samples", "8",
             "--out", str(tmp_path / "r")], capsys,
            "--range '-50:150': need 0 <= LOW < HIGH")


def test_a_negative_level_is_a_value(tmp_path, capsys):
    refused(["sweep", "--levels", "-5:10:1", "--quiet", "--out", str(tmp_path / "l")],
            capsys, "levels '-5:10:1': need 1 <= START")


# -- modes ----------------------------------------------------------------------------------

@pytest.mark.parametrize("model", ["analytic", pytest.param("mbs", marks=pytest.mark.slow)])
@pytest.mark.parametrize("point", ["s_rt=0.01", "s_fs=1e300", "b=1e300"])
def test_modes_without_a_usable_linearisation_are_refused(capsys, model, point):
    """Truth: s_rt = 0.01 under gravity has a static tire deflection of ~1e-200 m (W / k)
    ** 100, so its tangent stiffness and frequency (it printed 2.4e62 Hz) are round-off;
    s_fs = 1e300 has no equilibrium in floating point (a traceback), b = 1e300 overflows
    the matrices (a RuntimeWarning, then 'array must not contain infs or NaNs')."""
    err = refused(["modes", "--model", model, "--gravity", "--set", point], capsys,
                  "no usable linearisation at this point")
    assert "Warning" not in err


def test_modes_of_a_nominal_point_are_usable():
    """Truth: the nominal modes (0.96 to 8.72 Hz, a spread of 82 in omega^2) pass the
    conditioning check: it refuses round-off, not the truck."""
    r = analytic_model.modes.modes(gravity=True)
    assert 0.9 < r["frequencies_hz"][0] < r["frequencies_hz"][-1] < 9.0


def test_modes_of_both_models_exit_1_when_they_disagree(capsys, monkeypatch):
    """Truth: an MBS whose frequencies are 1 % off the analytic model's (the modes as the
    analytic model gives them, scaled), beyond the 0.1 % agreement; the same pair unscaled
    agrees (exit 0)."""
    from compare.engine import models

    def modes(model, params, gravity):
        r = analytic_model.modes.modes(params, gravity=gravity)
        if model == "mbs":
            r = {**r, "frequencies_hz": [1.01 * f for f in r["frequencies_hz"]]}
        return r

    monkeypatch.setattr(models, "modes", modes)
    code, out, err = run(["modes", "--gravity"], capsys)
    assert code == cli.EXIT_FAILED, (out, err)
    assert "the models disagree" in err
    code, _, _ = run(["modes", "--gravity", "--json"], capsys)
    assert code == cli.EXIT_FAILED
    a = analytic_model.modes.modes(gravity=True)
    assert compare_modes(a, a)["agree"]
