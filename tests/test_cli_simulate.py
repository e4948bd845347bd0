"""`python -m compare simulate`: JSON contract and exit codes."""

import json
import subprocess
import sys

import pytest

from firetruck_core.parameters import NAMES
from compare.cli import main


def run(*args):
    proc = subprocess.run([sys.executable, "-m", "compare", "simulate", *args],
                          capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def test_json_contract_for_an_ok_run():
    code, out, err = run("--model", "analytic", "--kinematics", "exact", "--set", "v=60",
                         "--set", "lambda=15", "--json")
    assert code == 0, err
    record = json.loads(out)  # exactly one JSON object on stdout
    for key in ("model", "kinematics", "status", "reason", "rms", "params", "solver", "wall_s"):
        assert key in record
    assert record["model"] == "analytic" and record["kinematics"] == "exact"
    assert record["status"] == "ok" and record["reason"] == "" and record["rms"] > 0
    assert list(record["params"]) == list(NAMES)
    assert record["params"]["v"] == 60.0 and record["params"]["lambda"] == 15.0
    assert record["solver"]["method"] == "DOP853" and record["wall_s"] > 0
    assert record["versions"]["numpy"]


def test_human_summary_and_default_kinematics():
    code, out, _ = run()
    assert code == 0 and "small-angle" in out and "RMS" in out


def test_failed_solve_exits_1_with_null_rms():
    code, out, err = run("--max-steps", "20", "--json")
    record = json.loads(out)
    assert code == 1 and record["status"] == "failed" and record["rms"] is None
    assert "step budget" in record["reason"] and "Traceback" not in err


@pytest.mark.parametrize("args,names", [
    (["--set", "k_fs=-3"], "'k_fs'"),
    (["--set", "lambda=nan"], "'lambda'"),
    (["--set", "v=fast"], "'v'"),
    (["--set", "A=-0.1"], ">= 0"),
    (["--set", "zeta=1"], "unknown parameter 'zeta'"),
    (["--set", "m=1", "--set", "m=2"], "'m' is set twice"),
    (["--set", "novalue"], "NAME=VALUE"),
    (["--kinematics", "sideways"], "--kinematics"),
    (["--model", "fem"], "--model"),
    (["--rtol", "-1"], "rtol"),
    (["--params", "/nonexistent/set.toml"], "cannot read"),
])
def test_bad_input_exits_2_naming_the_problem(args, names, capsys):
    assert main(["simulate", *args]) == 2
    err = capsys.readouterr().err
    assert names in err and "Traceback" not in err


def test_bad_input_through_a_real_process_has_no_traceback():
    code, out, err = run("--set", "s_rs=0")
    assert code == 2 and out == "" and "'s_rs'" in err and "> 0" in err
    assert "Traceback" not in err


def test_params_file(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text('name = "stiff"\n[parameters]\nk_rs = 8e5\nv = 70\n')
    assert main(["simulate", "--params", str(path), "--set", "A=0.01", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["params"]["k_rs"] == 8e5 and record["params"]["v"] == 70.0
    assert record["params"]["A"] == 0.01 and record["params"]["m"] == 7200.0
