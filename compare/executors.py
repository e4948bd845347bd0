"""Where the sweep's executors come from: the one place that turns `--jobs` into one.

The engine (`compare.sweep.run_sweep`) asks for an executor *factory*, not an
executor, because it must be able to replace a pool whose worker died or was
killed. Everything that depends on the kind of executor lives here:

- `executor_factory(jobs)`: `--jobs 1` runs in this process (InlineExecutor),
  `--jobs N` in N spawned worker processes. A new kind (e.g. a Dask cluster,
  `--executor dask://...`) is one more branch here.
- `kill_workers(executor)`: stop the workers of a pool at once (for a run that
  hangs where the model's own budget cannot act). Returns False for executors
  whose workers cannot be killed from here; the engine then does not enforce
  its hard wall limit.
- `dead_worker_exit_codes(executor)`: the exit codes of a broken pool's dead
  workers, for the failed row's reason.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor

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


def executor_factory(jobs: int) -> ExecutorFactory:
    """`--jobs N` as a function that makes a fresh executor each time it is called."""
    if not 1 <= jobs <= MAX_JOBS:
        raise ValueError(f"--jobs {jobs}: need at least 1 and at most {MAX_JOBS} "
                         f"(4 x the {os.cpu_count() or 1} cores here)")
    if jobs == 1:
        return InlineExecutor
    return lambda: process_pool(jobs)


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
    """Shut an executor down; with kill, without waiting for its running tasks."""
    if kill:
        kill_workers(executor)
    executor.shutdown(wait=not kill, cancel_futures=True)
