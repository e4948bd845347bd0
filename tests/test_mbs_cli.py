"""`python -m compare simulate --model mbs`: the same contract as the analytic model."""

import json
import subprocess
import sys

from firetruck_core.parameters import NAMES


def run(*args):
    proc = subprocess.run([sys.executable, "-m", "compare", "simulate", "--model", "mbs", *args],
                          capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def test_ok_run_prints_one_json_object_and_exits_0():
    code, out, err = run("--set", "v=60", "--rms-t-start", "40", "--json")
    assert code == 0, err
    record = json.loads(out)  # nothing else (no Exudyn console output) on stdout
    for key in ("model", "kinematics", "status", "reason", "rms", "params", "solver", "wall_s"):
        assert key in record
    assert record["model"] == "mbs" and record["kinematics"] == "exact"
    assert record["status"] == "ok" and record["reason"] == "" and record["rms"] > 0
    assert list(record["params"]) == list(NAMES) and record["params"]["v"] == 60.0
    assert record["solver"]["library"] == "exudyn" and record["solver"]["method"] == "RK44"
    assert record["solver"]["rms_t_start"] == 40.0
    assert record["versions"]["exudyn"] and err == ""


def test_failed_run_exits_1_without_traceback():
    code, out, err = run("--max-steps", "50", "--json")
    record = json.loads(out)
    assert code == 1 and record["status"] == "failed" and record["rms"] is None
    assert "step budget" in record["reason"] and "Traceback" not in err


def test_bad_input_exits_2_naming_the_option():
    code, out, err = run("--rtol", "2")
    assert code == 2 and out == "" and "rtol" in err and "Traceback" not in err
    code, out, err = run("--kinematics", "small-angle")
    assert code == 2 and "kinematics" in err and "Traceback" not in err
    code, out, err = run("--method", "DOP853")
    assert code == 2 and "method" in err and "RK44" in err
