"""The sweep engine: resume after an interruption, serial = process pool, refusal, failures.

Engine logic, not physics: the plans are tiny and the record is 2 s (OutputGrid),
a few milliseconds per run.
"""

import json
import multiprocessing
import os
import subprocess
import sys
import textwrap
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import pytest

import compare
import models_for_tests
from firetruck_core.parameters import nominal
from firetruck_core.response import OutputGrid
from compare import cli
from compare.engine import models, sweep
from compare.engine import trucks  # the seam where a Truck runs its package
from compare import store
from compare.engine.plan import Plan
from compare.cli.parsing import parse_levels, parse_param_names
from compare.engine.sweep import InlineExecutor, run_sweep, tasks

SHORT = {"grid": OutputGrid(t_end=2.0)}
PLAN = Plan(params=("m", "k_rt"), levels=(50, 75, 100, 125, 150), options=SHORT)


def table(rows):
    """The results without the timing column."""
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


class CrashingExecutor(InlineExecutor):
    """Runs `k` tasks, then dies as a killed sweep would."""

    def __init__(self, k):
        self.k = k

    def submit(self, fn, /, *args, **kwargs):
        if self.k == 0:
            raise KeyboardInterrupt("simulated crash")
        self.k -= 1
        return super().submit(fn, *args, **kwargs)


def test_interrupted_sweep_resumes_to_the_same_table(tmp_path):
    whole = run_sweep(PLAN, tmp_path / "whole")
    assert whole.new == PLAN.n_runs() == 10
    assert all(r["status"] == "ok" for r in whole.rows)

    with pytest.raises(KeyboardInterrupt):
        run_sweep(PLAN, tmp_path / "cut", CrashingExecutor(4), flush_s=1e9)
    saved = store.read_rows(tmp_path / "cut")
    assert len(saved) == 4  # what finished is on disk, nothing more

    resumed = run_sweep(PLAN, tmp_path / "cut")
    assert resumed.new == 6
    assert table(resumed.rows) == table(whole.rows)
    assert table(store.read_rows(tmp_path / "cut")) == table(whole.rows)
    assert run_sweep(PLAN, tmp_path / "cut").new == 0  # nothing left to run
    assert [s["new_runs"] for s in store.read_provenance(tmp_path / "cut")["sessions"]] == [4, 6]


@pytest.mark.slow
def test_a_killed_cli_sweep_resumes_to_the_same_table(tmp_path, wait_for_first_flush):
    # 400 runs (8 s or more): still running when the first batch is saved, however idle
    args = ["sweep", "--params", "m_f,m_r", "--levels", "1:200", "--quiet"]
    proc = subprocess.Popen([sys.executable, "-m", "compare", *args, "--out", str(tmp_path / "cut")])
    wait_for_first_flush(proc, tmp_path / "cut", timeout_s=120)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    proc.kill()  # SIGKILL: no cleanup, as in a crash
    proc.wait()
    saved = len(store.read_rows(tmp_path / "cut"))
    assert 0 < saved < 400
    assert cli.main([*args, "--out", str(tmp_path / "cut")]) == cli.EXIT_OK
    assert cli.main([*args, "--out", str(tmp_path / "whole")]) == cli.EXIT_OK
    assert table(store.read_rows(tmp_path / "cut")) == table(store.read_rows(tmp_path / "whole"))
    sessions = store.read_provenance(tmp_path / "cut")["sessions"]
    assert [s["new_runs"] for s in sessions] == [400 - saved]  # the killed one never logged


def test_serial_and_process_pool_give_the_same_table(tmp_path):
    serial = run_sweep(PLAN, tmp_path / "serial")
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        pooled = run_sweep(PLAN, tmp_path / "pool", pool, max_pending=3)
    assert table(pooled.rows) == table(serial.rows)
    assert table(store.read_rows(tmp_path / "pool")) == table(serial.rows)


def test_row_order_and_values(tmp_path):
    rows = run_sweep(PLAN, tmp_path).rows
    assert [(r["param"], r["level_pct"]) for r in rows] == \
        [(p, lv) for p in ("m", "k_rt") for lv in (50, 75, 100, 125, 150)]
    assert rows[0]["value"] == 0.5 * nominal()["m"]
    assert rows[2]["rms"] == rows[7]["rms"]  # both are the base set


def test_a_different_sweep_is_refused(tmp_path):
    run_sweep(PLAN, tmp_path)
    before = (tmp_path / "results.csv").read_text()
    others = {
        "levels": Plan(params=PLAN.params, levels=(50, 100, 150), options=SHORT),
        "params": Plan(params=("k_rt", "m"), levels=PLAN.levels, options=SHORT),
        "parameter set differs: A": Plan(params=PLAN.params, levels=PLAN.levels, options=SHORT,
                                         base=nominal().replace(A=0.01)),
        "analytic settings differ: rtol": Plan(params=PLAN.params, levels=PLAN.levels,
                                               options={**SHORT, "rtol": 1e-6}),
        "models": Plan(models=("analytic", "mbs"), params=PLAN.params, levels=PLAN.levels,
                       options=SHORT),
    }
    for what, plan in others.items():
        with pytest.raises(store.StoreError, match=what):
            run_sweep(plan, tmp_path)
    assert (tmp_path / "results.csv").read_text() == before  # untouched


def test_a_half_row_is_never_trusted(tmp_path):
    whole = run_sweep(PLAN, tmp_path)
    with open(tmp_path / "results.csv", "a") as f:
        f.write("analytic,small-angle,m,1,72.0,0.3")  # a torn append
    with pytest.raises(store.StoreError, match="line 12"):
        store.read_rows(tmp_path)  # the report refuses it
    again = run_sweep(PLAN, tmp_path)  # the sweep sets it aside (more in test_faults.py)
    assert len(again.rejected) == 1 and "line 12" in again.rejected[0]
    assert table(store.read_rows(tmp_path)) == table(whole.rows)


def test_a_task_that_raises_is_a_failed_row(tmp_path, monkeypatch):
    real = trucks.simulate

    def flaky(model, params, settings):
        if params["m"] == 0.75 * nominal()["m"]:
            raise RuntimeError("boom at 75 %")
        return real(model, params, settings)

    monkeypatch.setattr(trucks, "simulate", flaky)
    rows = run_sweep(PLAN, tmp_path).rows
    bad = [r for r in rows if r["status"] == "failed"]
    assert [(r["param"], r["level_pct"]) for r in bad] == [("m", 75)]
    assert bad[0]["reason"] == "RuntimeError: boom at 75 %" and bad[0]["rms"] is None
    assert sum(r["status"] == "ok" for r in rows) == 9


def test_model_failures_are_rows_and_a_sweep_with_none_ok_exits_1(tmp_path):
    code = cli.main(["sweep", "--params", "m", "--levels", "99:100", "--max-steps", "1",
                     "--quiet", "--out", str(tmp_path)])
    assert code == cli.EXIT_FAILED
    rows = store.read_rows(tmp_path)
    assert [r["status"] for r in rows] == ["failed", "failed"]
    assert "step budget" in rows[0]["reason"]


def test_tasks_are_small_and_skip_what_is_done():
    todo = tasks(PLAN, {("analytic", "m", 50)})
    assert len(todo) == 9 and (todo[0].param, todo[0].level_pct) == ("m", 75)
    assert dict(todo[0].base) == nominal().to_dict() and todo[0].kinematics == "small-angle"


@pytest.mark.parametrize("argv, message", [
    (["--params", "m,nope"], "unknown parameter 'nope'"),
    (["--params", "m,m"], "listed twice"),
    (["--levels", "5:1"], "levels '5:1'"),
    (["--levels", "a:b"], "START:STOP"),
    (["--jobs", "0"], "--jobs 0"),
    (["--set", "m=-1"], "'m'"),
    # (in a plan of both, --kinematics goes to the model that offers it: that runs)
    (["--model", "mbs", "--kinematics", "small-angle"], "not available for model 'mbs'"),
])
def test_bad_sweep_input_exits_2_with_one_line(tmp_path, capsys, argv, message):
    code = cli.main(["sweep", "--out", str(tmp_path / "x"), "--quiet", *argv])
    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "x").exists()


def test_cli_refuses_a_mismatched_plan(tmp_path, capsys):
    args = ["sweep", "--params", "m_f", "--quiet", "--out", str(tmp_path), "--levels"]
    assert cli.main(args + ["99:100"]) == cli.EXIT_OK
    assert cli.main(args + ["98:100"]) == cli.EXIT_BAD_INPUT
    assert "holds a different sweep: plan levels differ" in capsys.readouterr().err
    assert cli.main(args + ["99:100"]) == cli.EXIT_OK  # the same sweep again: nothing to do


def test_level_and_name_parsing():
    assert parse_levels("1:200:1") == tuple(range(1, 201))
    assert parse_levels("10:200:10")[-1] == 200
    assert parse_levels("1:5") == (1, 2, 3, 4, 5)
    assert parse_param_names("k_rs, s_rs") == ("k_rs", "s_rs")


def test_store_files_get_the_usual_mode_not_mkstemps_0600(tmp_path):
    run_sweep(PLAN, tmp_path)
    umask = os.umask(0)
    os.umask(umask)
    for name in (store.RESULTS, store.PROVENANCE):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o666 & ~umask


def test_a_session_records_the_revision_it_started_with(tmp_path, monkeypatch):
    """A commit made while a long sweep runs is not the sweep's code: the session keeps the
    revision of its start (the store's own `git_revision` is its creation's)."""
    revisions = iter(["at-start", "later", "later", "later"])
    monkeypatch.setattr(sweep, "git_revision", lambda: next(revisions))
    run_sweep(PLAN, tmp_path / "s")
    sessions = store.read_provenance(tmp_path / "s")["sessions"]
    assert [s["git_revision"] for s in sessions] == ["at-start"]


@pytest.mark.parametrize("kind, reason", [
    ("nan", "the model returned status ok with the output nan, not a finite number"),
    ("inf", "the model returned status ok with the output inf, not a finite number"),
    ("string", "evaluate() returned str 'ok', not an Outcome"),
    ("status", "evaluate() returned status 'fine'; expected one of ok, uncertain, failed"),
    ("text", "the model returned status ok with the output '0.5', not a finite number"),
])
def test_an_evaluate_that_returns_no_valid_result_is_a_failed_run(tmp_path, kind, reason):
    """Truth: the row rules (an ok row has a finite output). Before, a NaN was an ok row
    that the store then refused on every resume, and a string an AttributeError."""
    study = compare.OAT(models=models_for_tests.Misbehaving(kind), levels=[50, 100])
    for _ in range(2):  # the resume reads the store back and runs nothing
        result = study.run(tmp_path)
        rows = result.table
        assert list(rows["status"]) == ["failed", "ok"]
        assert rows["reason"][0] == reason
        assert "none" in result.summary()
    assert result.sweep.new == 0


def test_a_model_whose_call_returns_nan_fails_through_the_command_line(tmp_path, capsys):
    out = str(tmp_path / "s")
    argv = ["sweep", "--model", "models_for_tests:nan_call", "--levels", "50:100:50", "--out", out]
    for _ in range(2):
        assert cli.main(argv) == cli.EXIT_OK
    rows = store.read_rows(out)
    assert [r["status"] for r in rows] == ["failed", "ok"]
    assert rows[0]["reason"] == "the model returned nan, not a finite number"
    assert cli.main(["report", out, "--json"]) == cli.EXIT_OK
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["models"]


def test_a_thread_pool_is_an_executor_that_runs_here(tmp_path):
    """The guide: any concurrent.futures.Executor. A thread pool sends nothing to another
    process, so a model that does not pickle runs in it."""
    class Local:
        name, parameters = "local", {"x": 1.0}

        def __call__(self, point):
            return 2 * point["x"]

        def __reduce__(self):
            raise TypeError("not picklable")

    with ThreadPoolExecutor(2) as pool:
        result = compare.OAT(models=Local(), levels=[50, 100]).run(tmp_path / "a", executor=pool)
        assert list(result.table["output"]) == [1.0, 2.0]
        trucks = compare.OAT(params=["m"], levels=[50, 100], options=SHORT).run(
            tmp_path / "b", executor=pool)
    serial = compare.OAT(params=["m"], levels=[50, 100], options=SHORT).run(tmp_path / "c")
    assert table(trucks.sweep.rows) == table(serial.sweep.rows)
    with pytest.raises(ValueError, match="ThreadPoolExecutor"):
        compare.OAT(models=Local(), levels=[50, 100]).run(tmp_path / "d", jobs=2)
    assert not (tmp_path / "d").exists()


def test_the_mbs_runs_one_task_at_a_time_in_a_thread_pool(tmp_path, monkeypatch):
    """One Exudyn system per process: two MBS runs must never overlap in threads."""
    import threading
    import time

    running, overlap = [0], [False]
    lock = threading.Lock()

    def fake(model, params, settings):
        with lock:
            running[0] += 1
            overlap[0] |= running[0] > 1
        time.sleep(0.05)
        with lock:
            running[0] -= 1
        from firetruck_core.response import failed
        return failed(model, "exact", params, {}, "not run")

    monkeypatch.setattr(trucks, "simulate", fake)
    with ThreadPoolExecutor(4) as pool:
        compare.OAT(models="mbs", params=["m"], levels=[50, 75, 100, 125]).run(
            tmp_path, executor=pool)
    assert not overlap[0]


def test_a_function_of_the_running_script_runs_in_this_process(tmp_path):
    """The docs: a function in a notebook or script runs here (jobs=1); it needs no name."""
    script = tmp_path / "study.py"
    script.write_text(textwrap.dedent(f"""
        import compare
        def f(x):
            return 2.0 * x["a"]
        f.parameters = {{"a": 1.0}}
        result = compare.OAT(models=f, levels=[50, 100]).run({str(tmp_path / "s")!r})
        print(list(result.table["status"]), result.models)
    """))
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          cwd=os.getcwd(), env={**os.environ, "PYTHONPATH": os.getcwd()})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "['ok', 'ok'] ['f']"
