"""Execution of a sweep plan through any concurrent.futures.Executor, into a store.

The engine knows the models only through `compare.models` (make_settings and
simulate), so a model - or a faster integrator of one - is swapped in by name
there. Tasks are small picklable records; the worker builds each model's
Settings once per process (`_settings` is cached) and otherwise only calls
`compare.models.simulate`, so a model that caches its system per process (the
MBS model) reuses it across tasks.

A task that raises becomes a failed row with the exception text as its reason.
Finished rows are saved (atomically, the whole table) at least every `flush_s`
seconds and when the sweep ends or is interrupted, so a rerun resumes.
"""

from __future__ import annotations

import functools
import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, wait
from dataclasses import dataclass

from analytic_model.parameters import ParameterSet
from tqdm import tqdm

from . import models, store
from .plan import Plan


@dataclass(frozen=True)
class Task:
    """One run: the model, the varied parameter at one level, and what it varies from."""

    model: str
    kinematics: str
    param: str
    level_pct: int
    value: float
    base: tuple[tuple[str, float], ...]  # all 23 base parameter values
    options: tuple[tuple[str, object], ...]  # for models.make_settings


@functools.lru_cache(maxsize=None)
def _settings(model: str, kinematics: str, options: tuple):
    """Once per worker process and model."""
    return models.make_settings(model, kinematics, **dict(options))


def _row(task: Task, **fields) -> dict:
    row = {"model": task.model, "kinematics": task.kinematics, "param": task.param,
           "level_pct": task.level_pct, "value": task.value, "rms": None, "status": "failed",
           "reason": "", "wall_s": 0.0, "steps": None, "function_evaluations": None}
    row.update(fields)
    return row


def run_task(task: Task) -> dict:
    """Run one task and return its results row; never raises for a failing run."""
    start = time.perf_counter()
    try:
        params = ParameterSet(dict(task.base)).replace({task.param: task.value})
        response = models.simulate(task.model, params, _settings(task.model, task.kinematics,
                                                                 task.options))
    except Exception as exc:  # a crash in a run is a result, not the end of the sweep
        return _row(task, reason=f"{type(exc).__name__}: {exc}",
                    wall_s=time.perf_counter() - start)
    return _row(task, rms=response.rms if response.ok else None,
                status="ok" if response.ok else "failed", reason=response.reason,
                wall_s=time.perf_counter() - start, steps=response.stats.steps,
                function_evaluations=response.stats.function_evaluations)


def tasks(plan: Plan, done: set = frozenset()) -> list[Task]:
    """The plan's tasks in table order, leaving out the (model, param, level) keys in `done`."""
    base = tuple(plan.base.to_dict().items())
    options = tuple(sorted(plan.options.items()))
    return [Task(m, plan.kinematics_of(m), p, level, plan.value(p, level), base, options)
            for m in plan.models for p in plan.params for level in plan.levels
            if (m, p, level) not in done]


class InlineExecutor(Executor):
    """Runs each task at submit, in this process: the default, serial executor."""

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:
            future.set_exception(exc)
        return future


@dataclass
class SweepResult:
    rows: list[dict]  # the whole table, in store order
    new: int  # runs made in this call
    wall_s: float


def run_sweep(plan: Plan, directory, executor: Executor | None = None, *,
              progress: bool = False, flush_s: float = 2.0,
              max_pending: int | None = None) -> SweepResult:
    """Run what of `plan` is not yet in the store at `directory`; return the whole table.

    Raises store.StoreError if the directory holds a different sweep. If the
    executor breaks or the sweep is interrupted, the finished rows are saved
    before the exception propagates; rerunning the same call resumes.
    """
    started, start = store.now(), time.perf_counter()
    record = plan.record()
    rows = {store.row_key(r): r for r in store.open_store(directory, record)}
    todo = tasks(plan, set(rows))
    executor = executor or InlineExecutor()
    # A bounded number of tasks in flight: results are saved as they come, and an
    # interrupt does not leave thousands of queued tasks behind.
    max_pending = max_pending or 4 * (os.cpu_count() or 1)
    new, last_flush, pending = 0, time.perf_counter(), {}

    bar = tqdm(total=len(todo), disable=not progress, unit="run", file=sys.stderr,
               smoothing=0.05)

    def harvest(done_futures):
        nonlocal new, last_flush
        for future in done_futures:
            task = pending.pop(future)
            try:
                row = future.result()
            except BrokenExecutor:
                raise  # the pool is gone: stop, keep what finished, resume later
            except Exception as exc:  # e.g. the task could not be sent to a worker
                row = _row(task, reason=f"{type(exc).__name__}: {exc}")
            rows[store.row_key(row)] = row
            new += 1
            bar.update(1)
        if time.perf_counter() - last_flush >= flush_s:
            store.write_rows(directory, rows.values(), record)
            last_flush = time.perf_counter()

    try:
        for task in todo:
            pending[executor.submit(run_task, task)] = task
            if len(pending) >= max_pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
            else:
                done = [f for f in pending if f.done()]
            harvest(done)
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            harvest(done)
    finally:
        for future in pending:
            future.cancel()
        bar.close()
        store.write_rows(directory, rows.values(), record)
        if new:
            store.log_session(directory, started, new)
    return SweepResult(store.sort_rows(rows.values(), record), new,
                       time.perf_counter() - start)
