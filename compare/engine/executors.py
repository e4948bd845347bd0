"""Where the sweep's executors come from: the one place that turns `--jobs` into one.

The engine (`compare.engine.sweep.run_sweep`) asks for an executor *factory*, not an
executor, because it must be able to replace a pool whose worker died or was
killed. Everything that depends on the kind of executor lives here:

- `executor_factory(jobs, executor)`: `--jobs 1` runs in this process
  (InlineExecutor), `--jobs N` in N spawned worker processes, `--jobs` not given
  (None) `AutoJobs`: the processors this process may use, or this process for a plan
  too small to pay for a pool (`compare.engine.schedule.jobs_for`), `--executor
  dask://HOST:PORT` on an existing Dask cluster and `--executor dask-local[:N]`
  on a LocalCluster of N worker processes started for the sweep (DaskExecutor).
- `kill_workers(executor)`: stop the workers of a pool at once (for a run that
  hangs where the model's own budget cannot act). Returns False for executors
  whose workers cannot be killed from here (InlineExecutor, DaskExecutor); the
  engine then does not enforce its hard wall limit.
- `dead_worker_exit_codes(executor)`: the exit codes of a broken pool's dead
  workers, for the failed row's reason.
- `max_in_flight(executor)`: how many tasks the engine keeps submitted.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor

from compare.engine import schedule

ExecutorFactory = Callable[[], Executor]


class InlineExecutor(Executor):
    """Runs each task at submit, in this process: the default, serial executor."""

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:
            future.set_exception(exc)
        return future


def _exit_with_parent(parent_pid: int) -> None:
    """Worker initializer: exit when the sweep process is gone.

    A sweep killed with SIGKILL cannot shut its pool down, and an idle
    ProcessPoolExecutor worker would wait for work forever.
    """
    def watch():
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def process_pool(jobs: int) -> ProcessPoolExecutor:
    # spawn: workers start clean (no inherited threads or Exudyn state) and build
    # their models once each.
    return ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_exit_with_parent, initargs=(os.getpid(),))


MAX_JOBS = 4 * (os.cpu_count() or 1)  # more workers than that only thrash


def executor_factory(jobs: int | None = 1, executor: str | None = None) -> ExecutorFactory:
    """`--jobs N` or `--executor SPEC` as a function that makes a fresh executor each call;
    jobs None: `AutoJobs` (the sweep picks the number from the plan's expected cost).

    Raises ValueError (one line, for the command line) on a bad value, or when
    Dask is asked for but not installed.
    """
    if executor is not None:
        return dask_factory(executor)
    if jobs is None:
        return AutoJobs()
    if not 1 <= jobs <= MAX_JOBS:
        raise ValueError(f"--jobs {jobs}: need at least 1 and at most {MAX_JOBS} "
                         f"(4 x the {os.cpu_count() or 1} cores here)")
    if jobs == 1:
        return InlineExecutor
    return lambda: process_pool(jobs)


class AutoJobs:
    """`--jobs` not given: `schedule.default_jobs()` processes (os.sched_getaffinity), or one
    (this process) for a plan expected to take too little to pay for a pool
    (`schedule.jobs_for`). `run_sweep` calls `for_cost` with the plan's expected cost; called
    itself (as a factory), it makes the pool of every processor.

    Example
    -------
    >>> AutoJobs().for_cost(0.1) is InlineExecutor
    True
    """

    def for_cost(self, expected_s: float) -> ExecutorFactory:
        """The factory for a plan expected to take `expected_s` in one process."""
        jobs = schedule.jobs_for(expected_s)
        return InlineExecutor if jobs == 1 else (lambda: process_pool(jobs))

    def __call__(self) -> Executor:
        jobs = schedule.default_jobs()
        return InlineExecutor() if jobs == 1 else process_pool(jobs)


# -- Dask ---------------------------------------------------------------------

DASK_MISSING = ("--executor {spec}: needs Dask distributed, which is not installed "
                "(pip install -e \".[dask]\")")
# How many workers may die while running one task before Dask gives up on it
# (KilledWorker: the sweep reruns it alone, then records it failed). Dask counts
# every task assigned to a dying worker, queued ones too, so 1 would give up on
# innocent tasks queued behind a crashing one at once; 3 is Dask's own default,
# set here so a user's Dask config cannot turn retries off (0) or make a crashing
# task run forever.
ALLOWED_FAILURES = 3
CONNECT_TIMEOUT_S = 20
# No dashboard, and the scheduler's HTTP server (health, metrics) on a free port
# rather than 8787, which another cluster on this machine may hold.
NO_FIXED_PORT = {"dashboard_address": ":0"}
# A cluster without a single worker for this long (all lost, or none ever joined) fails the
# tasks in flight with ExecutorUnavailable: the sweep saves what finished and stops, and the
# same command resumes once the cluster has workers (Dask itself would wait for ever).
NO_WORKER_WAIT_S = 60.0
WATCH_EVERY_S = 1.0


def dask_factory(spec: str) -> ExecutorFactory:
    """`dask://HOST:PORT` (an existing scheduler) or `dask-local[:N]` (N processes here)."""
    if spec.startswith("dask://") and len(spec) > len("dask://"):
        address, n_workers = "tcp://" + spec[len("dask://"):], None
    elif spec == "dask-local" or spec.startswith("dask-local:"):
        address, n = None, spec.partition(":")[2]
        try:
            n_workers = int(n) if n else (os.cpu_count() or 1)
        except ValueError:
            n_workers = 0
        if not 1 <= n_workers <= MAX_JOBS:
            raise ValueError(f"--executor {spec}: N must be a whole number from 1 to {MAX_JOBS}")
    else:
        raise ValueError(f"--executor {spec!r}: expected dask://HOST:PORT or dask-local[:N]")
    try:
        import distributed  # noqa: F401  (an optional extra: fail here, before any run)
    except ImportError:
        raise ValueError(DASK_MISSING.format(spec=spec)) from None
    return lambda: DaskExecutor(address, n_workers)


class ExecutorUnavailable(RuntimeError):
    """The executor could not be started (e.g. no Dask scheduler at the address)."""


class WorkerDied(Exception):
    """Dask gave up on a task: every worker that ran it died (the sweep reruns it alone)."""


_one_task_per_process = threading.Lock()


def _alone_in_process(fn, *args, **kwargs):
    # The MBS model re-parameterises one Exudyn system per process, so two tasks
    # must never run at once in one worker, whatever its --nthreads.
    with _one_task_per_process:
        return fn(*args, **kwargs)


def _ignore_ctrl_c():
    """A Dask worker plugin for dask-local: Ctrl-C in a terminal reaches the worker
    processes too, and the sweep stops them itself (they would only print tracebacks)."""
    from distributed import WorkerPlugin  # here: distributed is an optional extra

    class IgnoreCtrlC(WorkerPlugin):
        def setup(self, worker):
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # runs in the worker's main thread

    return IgnoreCtrlC()


class DaskExecutor(Executor):
    """The sweep's tasks on a Dask cluster through `Client.get_executor()`.

    With `address` None it starts (and at shutdown stops) a LocalCluster of
    `n_workers` processes with one thread each. A worker that dies has its
    tasks rerun by Dask on other workers; after ALLOWED_FAILURES deaths (the
    scheduler's setting on an existing cluster) the task ends as WorkerDied.
    That is the only crash mechanism on Dask: its futures never raise
    BrokenExecutor, so the engine's suspect reruns do not apply. A cluster with no worker
    at all for NO_WORKER_WAIT_S fails every task in flight with ExecutorUnavailable
    (`_watch_workers`).
    """

    def __init__(self, address: str | None, n_workers: int | None = None):
        import dask
        from distributed import Client, LocalCluster

        self.cluster = None
        if address is None:
            with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}):
                self.cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1,
                                            processes=True, dashboard_address=None,
                                            scheduler_kwargs=NO_FIXED_PORT,
                                            silence_logs=logging.ERROR)
        try:
            self.client = Client(self.cluster or address, timeout=CONNECT_TIMEOUT_S)
        except BaseException as exc:
            if self.cluster is not None:
                self.cluster.close()
            if isinstance(exc, (OSError, TimeoutError)):
                raise ExecutorUnavailable(f"cannot connect to the Dask scheduler at {address}: "
                                          f"{exc}") from None
            raise
        if self.cluster is not None:
            self.client.register_plugin(_ignore_ctrl_c())
        self._executor = self.client.get_executor(pure=False)  # every task is a new run
        self._in_flight: set[Future] = set()
        self._lock = threading.Lock()
        self._closed = threading.Event()
        threading.Thread(target=self._watch_workers, daemon=True).start()

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        with self._lock:
            self._in_flight.add(future)
        future.add_done_callback(self._forget)
        inner = self._executor.submit(_alone_in_process, fn, *args, **kwargs)
        inner.add_done_callback(lambda f: _settle(future, f))
        return future

    def _forget(self, future: Future) -> None:
        with self._lock:
            self._in_flight.discard(future)

    def _workers(self) -> int:
        try:
            return len(self.client.nthreads())
        except Exception:  # the scheduler is gone too
            return 0

    def _watch_workers(self) -> None:
        """Fail the tasks in flight once the cluster has had no worker for NO_WORKER_WAIT_S."""
        since = None
        while not self._closed.wait(WATCH_EVERY_S):
            if self._workers():
                since = None
                continue
            since = time.monotonic() if since is None else since
            if time.monotonic() - since < NO_WORKER_WAIT_S:
                continue
            with self._lock:
                lost = list(self._in_flight)
            error = ExecutorUnavailable(
                f"the Dask cluster has had no worker for {NO_WORKER_WAIT_S:g} s (all lost?): "
                "finished runs are saved; rerun the same command once it has workers")
            for future in lost:
                try:
                    future.set_exception(error)
                except Exception:  # settled meanwhile (InvalidStateError)
                    pass

    def n_threads(self) -> int:
        return sum(self.client.nthreads().values())

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        # Teardown after an interrupt can make tornado/distributed log errors from callbacks
        # of the closing connections: noise once the sweep has saved its results. Dask's
        # logging config gives tornado.application a level of its own, so it is named too.
        for name in ("tornado", "tornado.application", "distributed"):
            logging.getLogger(name).setLevel(logging.CRITICAL)
        self._closed.set()
        try:
            self._executor.shutdown(wait=wait and not cancel_futures)
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()  # stops its worker processes


def _settle(future: Future, inner: Future) -> None:
    """Pass a Dask task's outcome on; KilledWorker as WorkerDied (with no random task key
    or worker address in it, so that the table stays deterministic)."""
    if future.done():  # cancelled by the engine on an interrupt, or failed by the watch
        return
    if inner.cancelled():
        future.cancel()
        future.set_running_or_notify_cancel()
        return
    exc = inner.exception()
    if exc is None:
        future.set_result(inner.result())
    elif type(exc).__name__ == "KilledWorker":
        future.set_exception(WorkerDied(
            f"worker process died while running it, on {exc.allowed_failures + 1} Dask "
            "workers in turn"))
    else:
        future.set_exception(exc)


def max_in_flight(executor: Executor) -> int:
    """Tasks the engine keeps submitted: enough to keep every worker busy, few enough that
    an interrupt leaves little behind."""
    local = 4 * (os.cpu_count() or 1)
    if isinstance(executor, DaskExecutor):
        return max(local, 2 * executor.n_threads())
    return local


def workers(executor: Executor) -> int:
    """How many tasks the executor runs at once (1 for InlineExecutor)."""
    if isinstance(executor, DaskExecutor):
        return max(1, executor.n_threads())
    return max(1, getattr(executor, "_max_workers", 1))


def in_process(executor: Executor) -> bool:
    """Whether the executor runs its tasks in this process (inline or in threads): nothing
    it runs has to be sent to another process."""
    return isinstance(executor, (InlineExecutor, ThreadPoolExecutor))


def alone_in_process(fn, *args, **kwargs):
    """`fn(*args, **kwargs)` with no other such call running in this process at the time
    (a model that is not thread-safe, run in a pool of threads)."""
    return _alone_in_process(fn, *args, **kwargs)


def can_kill(executor: Executor) -> bool:
    """Whether `kill_workers` can stop this executor's workers."""
    return isinstance(executor, ProcessPoolExecutor)


def kill_workers(executor: Executor) -> bool:
    """SIGKILL every worker of a process pool (the pool is broken afterwards)."""
    if not can_kill(executor):
        return False
    # ProcessPoolExecutor has no public way to do this before Python 3.14.
    for process in list(getattr(executor, "_processes", {}).values()):
        if process.is_alive():
            process.kill()
    return True


def dead_worker_exit_codes(executor: Executor) -> list[int]:
    """Exit codes of a broken process pool's dead workers (not those it terminated itself)."""
    processes = list((getattr(executor, "_processes", None) or {}).values())
    # The pool's own thread reaps its workers concurrently; give it a moment so
    # that every exit code is known.
    deadline = time.monotonic() + 2.0
    while any(p.exitcode is None for p in processes) and time.monotonic() < deadline:
        time.sleep(0.02)
    codes = [p.exitcode for p in processes]
    return [c for c in codes if c is not None and c != -signal.SIGTERM]


def describe_exit(codes: list[int]) -> str:
    """'exit code 3' or 'exit code -11 (SIGSEGV)', for the failed row's reason."""
    if not codes:
        return "exit code unknown"
    parts = []
    for code in codes:
        if code < 0:
            try:
                parts.append(f"{code} ({signal.Signals(-code).name})")
                continue
            except ValueError:
                pass
        parts.append(str(code))
    return f"exit code {', '.join(parts)}"


def shutdown(executor: Executor, *, kill: bool = False) -> None:
    """Shut an executor down; with kill, without waiting for its running tasks.

    A killed pool fails its queued tasks itself (BrokenProcessPool); cancelling them as
    well races with that in Python 3.11's ProcessPoolExecutor (InvalidStateError in its
    manager thread), so they are cancelled only when the workers cannot be killed.
    """
    killed = kill and kill_workers(executor)
    executor.shutdown(wait=not kill, cancel_futures=not killed)
