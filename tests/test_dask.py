"""The sweep on Dask: a LocalCluster of 2 worker processes gives the serial table; a
worker that dies has its tasks rerun by Dask; a task that always kills its worker is a
failed row; the cluster is torn down at the end and on Ctrl-C; a missing extra is one
line, exit 2.

As in test_faults.py: the plan is small, the record 2 s (the `small_plan` fixture), and
the crashes come from the `faults` fixture (tests/conftest.py: importable by the workers).
"""

import logging
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import Future

import dask
import pytest
from distributed import LocalCluster

from compare import cli

from compare.engine import executors

from compare import store
from compare.engine.executors import InlineExecutor, executor_factory
from compare.engine.sweep import run_sweep, run_task


@pytest.fixture(scope="module")
def dask_address(request):
    """`dask://HOST:PORT` of a LocalCluster standing in for an existing cluster."""
    with dask.config.set({"distributed.scheduler.allowed-failures":
                          executors.ALLOWED_FAILURES}):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None, scheduler_kwargs=executors.NO_FIXED_PORT,
                               silence_logs=logging.ERROR)
    request.addfinalizer(cluster.close)
    return "dask://" + cluster.scheduler_address.removeprefix("tcp://")


@pytest.fixture(scope="module")
def serial(tmp_path_factory, small_plan, results, without_timing):
    """results.csv of small_plan run serially, without its timing column."""
    directory = tmp_path_factory.mktemp("serial")
    run_sweep(small_plan, directory)
    return without_timing(results(directory))


def test_a_dask_cluster_gives_the_serial_table(tmp_path, dask_address, serial, small_plan,
                                                results, without_timing):
    done = run_sweep(small_plan, tmp_path, make_executor=executor_factory(executor=dask_address))
    assert done.new == small_plan.n_runs() and done.worker_deaths == 0
    assert without_timing(results(tmp_path)) == serial
    assert store.read_provenance(tmp_path)["sessions"][0]["executor"] == "DaskExecutor"
    pool = executor_factory(executor=dask_address)()
    assert not executors.kill_workers(pool)  # so the engine enforces no hard wall limit
    pool.shutdown()  # closes the client only: the cluster stays for the next tests


def test_a_worker_killed_mid_sweep_has_its_tasks_rerun(tmp_path, dask_address, serial, small_plan,
                                                       faults, results, without_timing):
    marker = tmp_path / "killed"
    run_sweep(small_plan, tmp_path / "store",
              make_executor=executor_factory(executor=dask_address),
              task_fn=faults.ExitOnceOnBad(marker))
    assert marker.exists()  # a worker really died, running the bad task
    assert without_timing(results(tmp_path / "store")) == serial


@pytest.mark.slow
def test_a_task_that_always_kills_its_worker_is_a_failed_row(tmp_path, dask_address, serial,
                                                              small_plan, faults, results,
                                                              without_timing):
    crashed = run_sweep(small_plan, tmp_path,
                        make_executor=executor_factory(executor=dask_address),
                        task_fn=faults.exit_on_bad)
    n = executors.ALLOWED_FAILURES + 1  # Dask's retries, then it gives up: never forever
    assert _only_the_bad_task_failed(crashed, tmp_path, serial, faults, results,
                                     without_timing) == (
        "WorkerDied: worker process died while running it, "  # no random key or address
        f"on {n} Dask workers in turn, again when rerun alone")


def _only_the_bad_task_failed(done, directory, serial, faults, results, without_timing) -> str:
    """Asserts that the one failed row is the bad task's and that every other row is the
    serial table's; returns the failed row's reason."""
    bad = [r for r in done.rows if r["status"] == "failed"]
    assert [(r["param"], r["level_pct"]) for r in bad] == [faults.BAD]
    good = [line for line in without_timing(results(directory)).splitlines()
            if ",failed," not in line]
    assert good == [line for line in serial.splitlines()
                    if not line.startswith("analytic,{},{},".format(*faults.BAD))]  # (format 4)
    return bad[0]["reason"]


class _DyingWorker(Future):
    """A task on the fake cluster below: its outcome is decided when the engine reads it."""

    def __init__(self, cluster, fn, task):
        super().__init__()
        self.cluster, self.fn, self.task = cluster, fn, task
        self.set_result(None)  # done at once for wait(); result() says how it went

    def result(self, timeout=None):
        self.cluster.in_flight.discard(self)
        if self.cluster.is_bad(self.task) or self in self.cluster.victims:
            raise executors.WorkerDied("worker process died while running it, on 4 Dask "
                                       "workers in turn")
        return self.fn(self.task)


class _DaskLikeCluster(InlineExecutor):
    """Dask's rule for a dying worker, without Dask: the bad task always kills its worker,
    and Dask gives up on every task in flight beside it too (queued on that worker)."""

    def __init__(self, is_bad):
        self.is_bad, self.in_flight, self.victims = is_bad, set(), set()

    def submit(self, fn, /, task):
        future = _DyingWorker(self, fn, task)
        if self.is_bad(task):
            self.victims |= self.in_flight
        elif any(self.is_bad(f.task) for f in self.in_flight):
            self.victims.add(future)
        self.in_flight.add(future)
        return future


def test_a_task_given_up_beside_a_crashing_one_is_rerun_alone(tmp_path, serial, small_plan,
                                                              faults, results, without_timing):
    # The truth is the serial table: every innocent run of the small plan is in it, and
    # only the task that kills its workers, also when alone, is a failed row.
    cluster = _DaskLikeCluster(faults.is_bad)
    done = run_sweep(small_plan, tmp_path, cluster, max_pending=4)
    assert cluster.victims  # the bad task did take innocent ones down with it at first
    reason = _only_the_bad_task_failed(done, tmp_path, serial, faults, results, without_timing)
    assert reason.endswith("in turn, again when rerun alone")


def _descendants(processes, pid: int) -> set[int]:
    found, todo = set(), [pid]
    while todo:
        kids = processes.children(todo.pop())
        found |= kids
        todo += kids
    return found


def _none_alive(processes, pids, within_s: float = 10.0) -> bool:
    deadline = time.time() + within_s
    while any(processes.alive(p) for p in pids) and time.time() < deadline:
        time.sleep(0.1)
    return not any(processes.alive(p) for p in pids)


def test_dask_local_from_the_cli_gives_the_serial_table_and_stops_its_workers(
        tmp_path, processes, results, without_timing):
    args = ["sweep", "--params", "m_f", "--levels", "96:100", "--quiet"]
    before = _descendants(processes, os.getpid())
    assert cli.main([*args, "--executor", "dask-local:2", "--out", str(tmp_path / "d")]) == 0
    started = _descendants(processes, os.getpid()) - before
    assert _none_alive(processes, started)
    assert cli.main([*args, "--out", str(tmp_path / "s")]) == cli.EXIT_OK
    assert without_timing(results(tmp_path / "d")) == without_timing(results(tmp_path / "s"))


@pytest.mark.slow
def test_ctrl_c_saves_what_finished_and_leaves_no_worker_behind(tmp_path, processes,
                                                                wait_for_first_flush):
    # Its own session, so that SIGINT goes to the whole group, as Ctrl-C in a terminal.
    # 800 quick runs (about 20 ms each): still running at the interrupt however idle the
    # machine (a 200-run plan finished first once: exit 0), and no slow run in flight to wait
    # for (the whole study starts with m at 1 %, which takes seconds).
    proc = subprocess.Popen([sys.executable, "-m", "compare", "sweep", "--params",
                             "m_f,m_r,c_ft,c_rt", "--levels", "1:200",
                             "--quiet", "--executor", "dask-local:2",
                             "--out", str(tmp_path)], start_new_session=True,
                            # as in a terminal: a test run started in the background (`cmd &`
                            # in a script) inherits SIGINT ignored, and the sweep would too
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wait_for_first_flush(proc, tmp_path)  # then the workers are running
    workers = _descendants(processes, proc.pid)
    assert proc.poll() is None and workers
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == cli.EXIT_INTERRUPTED and err.startswith("interrupted:")
    assert "Traceback" not in err  # the workers leave stopping to the sweep
    assert _none_alive(processes, workers)
    assert 0 < len(store.read_rows(tmp_path)) < 800


def test_missing_dask_is_one_line_exit_2(tmp_path, monkeypatch, capsys, one_line_error):
    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` fails
    code = cli.main(["sweep", "--executor", "dask-local:2", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert 'pip install -e ".[dask]"' in err
    assert not (tmp_path / "x").exists()


def test_an_unreachable_scheduler_is_one_line_exit_2(tmp_path, monkeypatch, capsys,
                                                     one_line_error):
    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 1)
    code = cli.main(["sweep", "--params", "m_f", "--levels", "99:100", "--quiet",
                     "--executor", "dask://127.0.0.1:9", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert "cannot connect to the Dask scheduler at tcp://127.0.0.1:9" in err


@pytest.mark.parametrize("argv, message", [
    (["--executor", "dask-local:0"], "N must be a whole number from 1 to"),
    (["--executor", "dask-local:two"], "N must be a whole number"),
    (["--executor", "dask:/x"], "expected dask://HOST:PORT or dask-local[:N]"),
    (["--executor", "dask-local:2", "--jobs", "2"], "not allowed with argument"),
    (["--executor", "dask-local:2", "--hard-wall-s", "9"], "Dask workers cannot be killed"),
])
def test_bad_executor_input_exits_2_with_one_line(tmp_path, capsys, argv, message,
                                                  one_line_error):
    code = cli.main(["sweep", "--out", str(tmp_path / "x"), "--quiet", *argv])
    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT
    one_line_error(err)
    assert message in err
    assert not (tmp_path / "x").exists()


def test_a_pair_of_user_models_runs_on_dask_workers_by_name(tmp_path, results, without_timing):
    """The workers import the quarter car's ODE and MBS by MODULE:NAME: the same table as
    serially. On a LocalCluster of its own (dask-local:2): the module's shared cluster has
    had its workers killed by the tests before."""
    from compare.engine.plan import Plan, model_names

    plan = Plan(models=model_names("quarter_car.ode:model,quarter_car.mbs:model"),
                params=("m_s",), levels=(90, 110))
    run_sweep(plan, tmp_path / "serial")
    done = run_sweep(plan, tmp_path / "dask",
                     make_executor=executor_factory(executor="dask-local:2"))
    assert done.new == 4 and all(r["status"] == "ok" for r in done.rows)
    assert without_timing(results(tmp_path / "dask")) == without_timing(
        results(tmp_path / "serial"))


def slow_task(task):
    """A run that takes at least half a second (so that the cluster can lose its workers
    while the sweep is under way)."""
    time.sleep(0.5)
    return run_task(task)


def test_a_cluster_that_lost_every_worker_fails_the_sweep_and_the_store_resumes(
        tmp_path, monkeypatch, serial, small_plan, results, without_timing):
    """The truth is the serial table: after the cluster lost its one worker the sweep stops
    (a bounded wait, ExecutorUnavailable in one line), the finished rows are in the store,
    and the same sweep on a cluster with workers again completes it."""

    monkeypatch.setattr(executors, "NO_WORKER_WAIT_S", 2.0)
    with dask.config.set({"distributed.scheduler.allowed-failures": executors.ALLOWED_FAILURES}):
        cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                               dashboard_address=None, scheduler_kwargs=executors.NO_FIXED_PORT,
                               silence_logs=logging.ERROR)
    try:
        address = "dask://" + cluster.scheduler_address.removeprefix("tcp://")
        store_dir = tmp_path / "store"

        def lose_the_workers():  # once the first rows are saved
            deadline = time.time() + 60
            table = store_dir / "results.csv"
            while time.time() < deadline and not (
                    table.exists() and len(table.read_text().splitlines()) >= 3):  # 2 rows
                time.sleep(0.05)
            cluster.scale(0)

        threading.Thread(target=lose_the_workers, daemon=True).start()
        started = time.perf_counter()
        with pytest.raises(executors.ExecutorUnavailable, match="no worker for 2 s"):
            run_sweep(small_plan, store_dir, make_executor=executor_factory(executor=address),
                      task_fn=slow_task, flush_s=0.0)
        assert time.perf_counter() - started < 30  # bounded, not for ever
        kept = store.load_rows(store_dir, store.read_provenance(store_dir))[0]
        assert 1 <= len(kept) < small_plan.n_runs()
        cluster.scale(1)
        cluster.wait_for_workers(1, timeout=60)
        done = run_sweep(small_plan, store_dir, make_executor=executor_factory(executor=address))
        assert done.new == small_plan.n_runs() - len(kept)
        assert without_timing(results(store_dir)) == serial
    finally:
        cluster.close()
