"""A ladder that cannot be fooled (issue #33): each model of tests/hostile_models.py does one
thing wrong, and `verify` (and `simulate`, `sweep` where they call the model) must fail it
with its reason, never pass it, crash, hang or exit 0.

Truths: what each hostile model does by construction (its docstring).
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from compare import cli

HERE = Path(__file__).resolve().parent
REF = "hostile_models:reference"
# the tree these tests are in first (not whichever copy is installed), then the test models
PATH = os.pathsep.join([str(HERE.parent), str(HERE)])


def verify_json(args, capsys):
    code = cli.main(["verify", *args, "--json"])
    out = capsys.readouterr().out
    return code, json.loads(out) if out.strip() else None


def rung(record, name):
    return next(r for r in record["rungs"] if r["name"] == name)


def run_cli(args, **env):
    """`python -m compare ARGS` in a fresh process from tests/ (a model's exit ends it)."""
    return subprocess.run([sys.executable, "-m", "compare", *args], cwd=HERE,
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": PATH, **env})


@pytest.mark.parametrize("other", ["nan_series", "all_nan_series", "inf_series"])
def test_a_series_that_is_not_finite_fails_the_series_rung(other, capsys):
    code, record = verify_json(["--model", f"{REF},hostile_models:{other}", "--points", "8"],
                               capsys)
    series = rung(record, "series")
    assert code == 1 and not series["passed"] and "non-finite" in series["detail"]


def test_a_response_that_raises_fails_the_series_rung_instead_of_dropping_it(capsys):
    code, record = verify_json(["--model", f"{REF},hostile_models:raising_response",
                                "--points", "2"], capsys)
    series = rung(record, "series")
    assert code == 1 and not series["passed"] and "diverged" in series["detail"]


def test_verify_and_simulate_stop_a_model_at_its_max_wall_s(capsys):
    start = time.perf_counter()
    code, record = verify_json(["--model", f"{REF},hostile_models:sleeper", "--points", "0"],
                               capsys)
    assert code == 1 and "max_wall_s of 0.5 s" in rung(record, "agreement")["detail"]
    assert cli.main(["simulate", "--model", "hostile_models:sleeper", "--json"]) == 1
    assert "max_wall_s" in capsys.readouterr().out
    assert time.perf_counter() - start < 20  # each call stopped at 0.5 s, not 5 s


@pytest.mark.parametrize("model", ["os_exit", "sys_exit"])
@pytest.mark.parametrize("command", [["verify", "--points", "0"], ["simulate"]])
def test_a_model_that_exits_is_a_failed_run_and_a_nonzero_exit(model, command):
    models = f"{REF},hostile_models:{model}"
    proc = run_cli([command[0], "--model", models, *command[1:], "--json"])
    assert proc.returncode == 1, proc.stderr
    record = json.loads(proc.stdout)
    text = json.dumps(record)
    assert "the model called" in text and "exit(0)" in text


@pytest.mark.parametrize("extra", [[], ["--jobs", "2"]])
def test_sweep_of_a_model_that_exits_records_failed_runs(tmp_path, extra):
    proc = run_cli(["sweep", "--model", "hostile_models:os_exit", "--params", "a",
                    "--levels", "50:150:50", "--out", str(tmp_path / "s"), *extra])
    assert proc.returncode == 1, proc.stdout + proc.stderr  # no run succeeded
    rows = (tmp_path / "s" / "results.csv").read_text()
    assert rows.count("ModelExited: the model called os._exit(0)") == 3


def test_gsa_of_a_model_that_exits_records_failed_runs(tmp_path):
    proc = run_cli(["gsa", "--method", "morris", "--model", "hostile_models:os_exit",
                    "--trajectories", "4", "--out", str(tmp_path / "g")])
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "ModelExited" in (tmp_path / "g" / "results.csv").read_text()


@pytest.mark.parametrize("module, call", [("exits_at_import", "sys.exit(0)"),
                                          ("os_exits_at_import", "os._exit(0)")])
@pytest.mark.parametrize("command", [["verify"], ["simulate"],
                                     ["sweep", "--params", "a", "--out", "unused"],
                                     ["gsa", "--method", "morris", "--out", "unused"]])
def test_a_module_that_exits_at_import_is_refused_in_one_line(module, call, command,
                                                             tmp_path):
    if "--out" in command:
        command = [*command[:-1], str(tmp_path / "out")]
    proc = run_cli([command[0], "--model", f"{module}:f", *command[1:]])
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and call in proc.stderr


def test_determinism_reads_the_fresh_process_on_a_channel_of_its_own():
    """A model that prints at exit passes (its prints are not the result); one that exits
    in the fresh process fails the rung with its reason, no traceback."""
    proc = run_cli(["verify", "--model", "hostile_models:chatty", "--json"])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert rung(json.loads(proc.stdout), "determinism")["passed"]
    for model, words in (("exits_in_child", "the model called os._exit(0)"),
                         ("exits_in_child_c", "without a result")):
        proc = subprocess.run(
            [sys.executable, "-c", "import os, runpy, sys; os.environ['HOSTILE_PARENT_PID'] "
             "= str(os.getpid()); sys.argv = ['compare', 'verify', '--model', "
             f"'hostile_models:{model}', '--json']; runpy.run_module('compare', "
             "run_name='__main__')"],
            cwd=HERE, capture_output=True, text=True, timeout=300,
            env={**os.environ, "PYTHONPATH": PATH})
        assert proc.returncode == 1, proc.stderr
        determinism = rung(json.loads(proc.stdout), "determinism")
        assert not determinism["passed"] and words in determinism["detail"]
        assert "Traceback" not in proc.stderr


def test_a_models_prints_never_reach_the_json(capsys):
    proc = run_cli(["verify", "--model", f"{REF},hostile_models:chatty", "--points", "1",
                    "--json"])
    json.loads(proc.stdout)  # stdout is the JSON and nothing else
    assert "chatty" in proc.stderr
    proc = run_cli(["simulate", "--model", f"{REF},hostile_models:chatty", "--json"])
    json.loads(proc.stdout)


def test_points_is_bounded(capsys):
    start = time.perf_counter()
    assert cli.main(["verify", "--model", REF, "--points", "1000000000"]) == 2
    assert "--points" in capsys.readouterr().err and time.perf_counter() - start < 5


@pytest.mark.parametrize("model, words", [
    ("accuracy_raises", "with_accuracy(1e-07) gave no model: RuntimeError"),
    ("accuracy_returns_string", "with_accuracy(1e-07) gave no model"),
    ("accuracy_is_string", "its accuracy is '1e-6'")])
def test_an_accuracy_member_that_is_not_one_is_a_failed_rung(model, words, capsys):
    code, record = verify_json(["--model", f"hostile_models:{model}"], capsys)
    sc = rung(record, "self-convergence")
    assert code == 1 and not sc["passed"] and words in sc["detail"]


def test_zero_against_tiny_is_judged_absolutely_and_fails(capsys):
    code, record = verify_json(["--model", "hostile_models:zero,hostile_models:tiny",
                                "--points", "2"], capsys)
    agreement = rung(record, "agreement")
    assert code == 1 and not agreement["passed"] and "absolutely" in agreement["detail"]
    assert record["points"][0]["basis:hostile_models:tiny"] == "absolute"
    # a tolerance the user sets is honoured, and said
    code, record = verify_json(["--model", "hostile_models:zero,hostile_models:tiny",
                                "--points", "2", "--atol", "1e-4"], capsys)
    assert code == 0 and rung(record, "agreement")["tolerance"] == 1e-4


@pytest.mark.parametrize("text, words", [
    ("a,a,expected,tolerance\n1,1,3,0.1\n", "column 'a' is given twice"),
    ("a,expected,tolerance\n1,5,0.1,7\n", "line 2: 4 cells for the header's 3 columns"),
])
def test_reference_file_faults_are_refused(tmp_path, text, words, capsys):
    path = tmp_path / "ref.csv"
    path.write_text(text)
    assert cli.main(["verify", "--model", REF, "--reference", str(path)]) == 2
    assert words in capsys.readouterr().err


def test_an_empty_reference_is_refused(capsys):
    assert cli.main(["verify", "--model", REF, "--reference", ""]) == 2
    assert "reference file" in capsys.readouterr().err
    assert cli.main(["verify", "--model", "analytic", "--reference", ""]) == 2


def test_the_trucks_refuse_the_sample_options(capsys):
    for option in (["--points", "3"], ["--seed", "1"], ["--bounds", "m2=80:120"],
                   ["--fix", "m2"], ["--tol", "agreement=1e-3"], ["--csv", "x.csv"]):
        assert cli.main(["verify", "--model", "analytic", *option]) == 2, option
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and option[0].lstrip("-") in err, err


def test_mismatched_models_are_refused_in_one_line(capsys):
    for models in (f"{REF},hostile_models:other_parameters", f"analytic,{REF}"):
        assert cli.main(["verify", "--model", models]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and ("lacks" in err or "trucks" in err), err


def test_the_engines_own_exits_still_exit_inside_a_guarded_call():
    """A second Ctrl-C (compare.cli.interrupts) exits at once even while a model runs; only
    the model's own os._exit becomes a failed run."""
    code = ("from compare.engine import guard\n"
            "from compare.cli import interrupts\n"
            "with guard.no_exit():\n"
            "    interrupts._received = 1  # the first Ctrl-C was had\n"
            "    interrupts._handler(2, None)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, env={**os.environ, "PYTHONPATH": PATH})
    assert proc.returncode == 130 and "exiting now" in proc.stderr, proc.stderr
