"""Execution of a plan (any design: OAT, Morris, Sobol') through any
concurrent.futures.Executor, into a store.

A task is one model at one sample of the plan's design: the model object (small
and picklable, compare.engine.models: a truck carries its name, base and options and
builds its Settings once per process; a user's model travels as its
"MODULE:NAME" and the worker imports it) and the sample (its full parameter
point). The worker calls `compare.engine.protocol.evaluate` and writes the row the
store's table layout asks for (`store.table_of`): a model that caches its
system per process (the MBS model) reuses it across tasks.

A task that raises becomes a failed row with the exception text as its reason
(an interrupt is not a task's failure: it stops the sweep and leaves no row).
Finished rows are saved (atomically, the whole table, merged with what is on
disk) at least every `flush_s` seconds and when the sweep ends or is
interrupted, so a rerun resumes. The sweep holds the store's lock throughout
(`compare.store.locked`): a second sweep into the same directory is refused.

Faults the engine survives when it owns its executor (`make_executor`, see
`compare.engine.executors`):

- A worker process dies (os._exit, a segfault in compiled code, the OOM
  killer). A broken ProcessPoolExecutor fails every task in flight without
  saying which one killed it, so all of them become *suspects*. Suspects are
  rerun one at a time in a fresh pool: one that succeeds alone is innocent;
  one that breaks the pool again while alone is the culprit and becomes a
  failed row ("worker process died (exit code ...)"). So a task runs at most
  twice and a task that always crashes cannot stall the sweep.
- A run hangs where the model's own budgets (max_steps, max_wall_s) cannot act,
  e.g. inside compiled code. The engine notes when each task is first seen
  running and, past `hard_wall_s`, kills the pool's workers (there is no way to
  stop one task in a worker) and records that task as failed ("exceeded hard
  wall limit"); the other tasks in flight are requeued as they were, and the
  pool is replaced. A task is marked running when it enters the pool's call
  queue, which can be one task ahead of a free worker, so the default limit
  (`default_hard_wall_s`) leaves room for two full model budgets.
- The store cannot be written (disk full): StoreWriteError; the previous
  complete table stays on disk and nothing after it is claimed.

With an `executor` passed in instead (the caller's, never replaced), a broken
pool stops the sweep as before: finished rows are saved, BrokenExecutor
propagates. InlineExecutor runs tasks in this process: a crash there ends the
sweep, and the hard wall limit cannot apply. On a Dask cluster
(`executors.DaskExecutor`) Dask itself reruns the tasks of a worker that died,
on other workers, and gives up on a task whose workers keep dying (WorkerDied).
Dask counts a death against every task queued on that worker too, so such a task
is a suspect: rerun alone, with nothing else in flight, it is a failed row only if
it is given up again. Dask futures never break, so the pool is never replaced, and
its workers cannot be killed from here (no hard wall limit).
"""

from __future__ import annotations

import pickle
import sys
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import (FIRST_COMPLETED, BrokenExecutor, Executor, Future,
                                ThreadPoolExecutor, wait)
from dataclasses import dataclass, field

from tqdm import tqdm

from compare.engine import executors, guard
from compare.engine import models
from compare.engine import schedule
from compare import store
from compare.engine import models  # its `evaluate` (the protocol's): one seam for tests
from compare.errors import RunTimedOut
from compare.analysis.designs import Sample
from compare.engine.executors import InlineExecutor  # (also here, for callers)
from compare.engine.plan import GlobalPlan, Plan
from compare.engine.provenance import git_revision, origin, study_versions
from firetruck_core.files import now
from firetruck_core.response import STATUSES, WITH_RESULT


@dataclass(frozen=True)
class Task:
    """One run: a model at one sample, with the row's cells that come from the design."""

    model: object  # a model object (compare.engine.models.resolve)
    sample: Sample
    columns: tuple[tuple[str, object], ...]  # the design's cells (store.table_of(...))
    # output name -> the store column holding it (store.table_of(...).value_columns)
    outputs: tuple[tuple[str, str], ...]

    # The OAT sample's parameter, level, kinematics and base (tests and fault helpers pick
    # tasks by them).
    @property
    def param(self) -> str | None:
        return dict(self.columns).get("param")

    @property
    def level_pct(self) -> int | None:
        return dict(self.columns).get("level_pct")

    @property
    def kinematics(self) -> str:
        return getattr(self.model, "kinematics", "")

    @property
    def base(self) -> tuple[tuple[str, float], ...]:
        return tuple(self.model.parameters.items())


def _row(task: Task, outcome=None, **fields) -> dict:
    """The row of a task: its design's cells, each output's column (empty without a
    result; the output None is the model's default one), what the run says."""
    values = dict(outcome.values) if outcome is not None else {}
    if outcome is not None:
        values[None] = outcome.output
    row = {"model": task.model.name, **dict(task.columns),
           **{column: values.get(name) for name, column in task.outputs},
           "status": "failed", "reason": "", "wall_s": 0.0, "steps": None,
           "function_evaluations": None, "error_estimate": None}
    row.update(fields)
    return row


def run_task(task: Task) -> dict:
    """Run one task and return its results row; never raises for a failing run."""
    start = time.perf_counter()
    try:
        # the trucks have budgets of their own; a model's exit or prints are its fault
        with guard.model_call(task.model):
            outcome = models.evaluate(task.model, task.sample.point)
    except (Exception, SystemExit) as exc:  # a crash in a run is a result, not the end of the sweep
        return _row(task, reason=f"{type(exc).__name__}: {exc}",
                    wall_s=time.perf_counter() - start)
    # `evaluate` checked the outcome: a result (ok, or uncertain with its estimate) has
    # every declared output finite.
    return _row(task, outcome if outcome.ok else None, status=outcome.status, reason=outcome.reason,
                wall_s=time.perf_counter() - start, steps=outcome.steps,
                function_evaluations=outcome.function_evaluations,
                error_estimate=_error_estimate(outcome))


def _error_estimate(outcome) -> float | None:
    """The run's relative error estimate (None where the model gives none, or gives no
    finite number >= 0: such a cell would make the row invalid and rerun for ever)."""
    return models.stored_estimate(getattr(outcome, "error_estimate", None))


def tasks(plan: Plan | GlobalPlan, done: set = frozenset(),
          table: store.OATTable | store.GlobalTable | None = None) -> list[Task]:
    """The plan's tasks in table order, leaving out those whose store key is in `done`."""
    table = table or store.table_of(plan.record())
    every = [Task(plan.model(m), s, tuple(table.task_columns(m, s).items()),
                  tuple(table.value_columns.items()))
             for m in plan.models for s in plan.samples()]
    return [t for t in every if table.key(_row(t)) not in done]


HARD_WALL_FACTOR, HARD_WALL_MARGIN_S = 2.0, 60.0


def default_hard_wall_s(plan: Plan | GlobalPlan) -> float:
    """Twice the largest per-run wall budget (max_wall_s) of the plan's models, plus a minute
    (ten minutes assumed for a model without one)."""
    return HARD_WALL_FACTOR * max(plan.max_wall_s(), default=600.0) + HARD_WALL_MARGIN_S


@dataclass
class SweepResult:
    rows: list[dict]  # the whole table, in store order
    new: int  # runs made in this call
    wall_s: float
    rejected: list[str] = field(default_factory=list)  # store rows not trusted, so rerun
    worker_deaths: int = 0  # pools replaced because a worker died or was killed
    lock_problem: str | None = None  # why the store could not be locked (ran unlocked)
    stale_lock: dict | None = None  # holder info left by a writer that died

    @property
    def counts(self) -> dict[str, int]:
        """The table's runs by status: ok, uncertain (a result short of the accuracy asked
        for), failed."""
        return {status: sum(r["status"] == status for r in self.rows) for status in STATUSES}

    @property
    def results(self) -> int:
        """The runs with a result (ok or uncertain): a sweep with none has failed."""
        return sum(r["status"] in WITH_RESULT for r in self.rows)


def run_sweep(plan: Plan, directory, executor: Executor | None = None, *,
              make_executor: Callable[[], Executor] | None = None,
              hard_wall_s: float | None = None, task_fn: Callable[[Task], dict] = run_task,
              progress: bool = False, flush_s: float = 2.0,
              max_pending: int | None = None, output: str | None = None) -> SweepResult:
    """Run what of `plan` is not yet in the store at `directory`; return the whole table.

    Execution: `executor` (the caller's; default InlineExecutor) or
    `make_executor` (a factory: the engine owns the pools it makes and replaces
    one whose worker died). `hard_wall_s`: the per-task limit enforced by
    killing a process pool's workers (default `default_hard_wall_s(plan)`;
    only with `make_executor` and a killable pool). `task_fn` runs one task
    (picklable, importable by the workers). `output`: the output the caller's
    summary analyses, recorded in the session (every run records them all).

    Raises store.StoreError if the directory holds a different sweep (or a
    damaged one), store.StoreLocked if another sweep is writing into it, and
    store.StoreWriteError if the store cannot be written. If the sweep is
    interrupted (or a caller's executor breaks), the finished rows are saved
    before the exception propagates; rerunning the same call resumes.
    """
    if executor is not None and make_executor is not None:
        raise ValueError("give run_sweep an executor or make_executor, not both")
    if isinstance(make_executor, executors.AutoJobs):  # --jobs not given: from the cost model
        make_executor = make_executor.for_cost(sum(map(schedule.task_cost, tasks(plan))))
    here = executors.in_process(executor) if executor is not None else \
        make_executor in (None, InlineExecutor)
    if not here:  # the tasks go to other processes: their models must travel
        _check_sendable(plan)
    started, start = now(), time.perf_counter()
    revision = git_revision()  # the code that runs: a commit during the sweep is not it
    record = plan.record()
    # One writer at a time, for the whole sweep: the existing-store check, the runs, the saves.
    with store.locked(directory) as lock:
        on_disk, rejected = store.open_store(directory, record, origin(record))
        # The store keeps the layout it was made with (an older format: its own columns).
        run = _Run(plan, directory, store.read_provenance(directory), on_disk, executor=executor,
                   make_executor=make_executor, hard_wall_s=hard_wall_s, task_fn=task_fn,
                   progress=progress, flush_s=flush_s, max_pending=max_pending)
        session = {"started": started, "lock": lock, "output": output,
                   "git_revision": revision}
        try:
            while run.todo or run.suspects or run.pending:
                run.step()
        except BaseException as exc:
            run.stop(exc, session)
            raise
        table = run.finish(session)
        return SweepResult(table, run.new, time.perf_counter() - start, rejected, run.deaths,
                           lock.problem, lock.stale)


def _check_sendable(plan) -> None:
    """ValueError, before anything runs, for a model that cannot travel to a worker."""
    for m in plan.models:
        try:
            pickle.dumps(plan.model(m))
        except Exception as exc:
            raise ValueError(f"model {m!r} cannot be sent to worker processes "
                             f"({type(exc).__name__}: {exc}); define it at module level, so "
                             "that workers import it as MODULE:NAME, or run it in this "
                             "process (jobs=1, or a ThreadPoolExecutor)") from None


class _Run:
    """A sweep in progress (run_sweep's work, under the store's lock): the tasks to do, the
    pool and what is in flight on it, the rows so far, and the steps that move them on.

    `step` is one round of the loop: fill the pool (or run the next suspect alone), wait
    for a result, deal with a pool a worker death broke (`_recover`) or a hung task
    (`_fail_hung`), save now and then. `stop` saves what finished when the loop is left by
    an exception; `finish` when it ends.
    """

    def __init__(self, plan, directory, record: dict, on_disk: list[dict], *, executor,
                 make_executor, hard_wall_s, task_fn, progress, flush_s, max_pending):
        self.directory, self.record, self.task_fn, self.flush_s = (directory, record, task_fn,
                                                                   flush_s)
        self.table = store.table_of(record)
        self.rows = {self.table.key(r): r for r in on_disk}
        # The costliest first (compare.engine.schedule), so that the processes finish together.
        self.todo = deque(schedule.longest_first(tasks(plan, set(self.rows), self.table)))
        self.suspects: deque[Task] = deque()  # in flight when a worker died: each rerun alone
        self.owned = executor is None
        self.factory = make_executor or InlineExecutor
        self.pool = executor if executor is not None else self.factory()
        self.progress = schedule.Progress(self.todo, executors.workers(self.pool))  # time left
        self.limit = default_hard_wall_s(plan) if hard_wall_s is None else hard_wall_s
        # A bounded number of tasks in flight: results are saved as they come, and an
        # interrupt does not leave thousands of queued tasks behind.
        self.max_pending = max_pending or executors.max_in_flight(self.pool)
        self.pending: dict[Future, Task] = {}
        self.first_running: dict[Future, float] = {}  # when each task was first seen running
        self.solo = False  # True while the one task in flight is a suspect run alone
        self.new, self.deaths, self.last_flush = 0, 0, time.perf_counter()
        self.bar = tqdm(total=len(self.todo), disable=not progress, unit="run",
                        file=sys.stderr, postfix=self.progress.postfix(),
                        bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]")

    # -- the loop -----------------------------------------------------------------------

    def step(self) -> None:
        """One round of the loop."""
        if not self._fill():
            return
        poll = min(1.0, self.limit / 10) if self._enforcing() else None
        done, _ = wait(self.pending, timeout=poll, return_when=FIRST_COMPLETED)
        lost = self._collect(done)
        hung = self._overdue()
        if hung:
            self._fail_hung(hung)
        if lost or hung:
            self._recover(lost, hung)
        if not self.pending:
            self.solo = False
        if time.perf_counter() - self.last_flush >= self.flush_s:
            self._save()

    def _fill(self) -> bool:
        """Put tasks in flight: the next suspect alone, or todo up to max_pending. False if
        the pool was found broken before anything could be sent (it is replaced)."""
        if not self.pending and self.suspects:
            self.solo = True
            if not self._submit(self.suspects.popleft(), self.suspects):
                self._replace_pool()  # it broke while idle; the suspect keeps its turn
                return False
        elif not self.solo:
            while self.todo and len(self.pending) < self.max_pending:
                if not self._submit(self.todo.popleft(), self.todo):
                    break  # the pool broke: what is in flight will tell
            if not self.pending:  # broken before anything could be sent
                self._replace_pool()
                return False
        return True

    def _submit(self, task: Task, queue: deque) -> bool:
        """Submit `task`; if the pool is already broken, put it back at the front of `queue`.
        In a pool of threads, a model that is not thread-safe (the MBS: one Exudyn system
        per process) runs one task at a time."""
        try:
            if isinstance(self.pool, ThreadPoolExecutor) and \
                    not getattr(task.model, "thread_safe", True):
                future = self.pool.submit(executors.alone_in_process, self.task_fn, task)
            else:
                future = self.pool.submit(self.task_fn, task)
            self.pending[future] = task
            return True
        except BrokenExecutor:
            queue.appendleft(task)
            return False

    def _add(self, row: dict, task: Task) -> None:
        self.rows[self.table.key(row)] = row
        self.new += 1
        self.progress.finished(task, row.get("wall_s") or 0.0)
        self.bar.set_postfix_str(self.progress.postfix(), refresh=False)
        self.bar.update(1)

    def _collect(self, done) -> list[Task]:
        """Harvest finished futures into rows; returns the tasks a broken pool lost."""
        lost = []
        for future in done:
            task = self.pending.pop(future)
            self.first_running.pop(future, None)
            try:
                self._add(future.result(), task)
            except BrokenExecutor:
                lost.append(task)
            except executors.ExecutorUnavailable:
                raise  # no worker left: stop, the store resumes (not a row)
            except executors.WorkerDied as exc:
                # Dask also counts the deaths of a worker against the tasks queued on it or
                # whose results it held: an innocent task can be given up beside a culprit.
                if self.solo:
                    self._add(_row(task, reason=f"WorkerDied: {exc}, again when rerun alone"),
                              task)
                else:
                    self.suspects.append(task)
            except Exception as exc:  # e.g. the task could not be sent to a worker
                self._add(_row(task, reason=f"{type(exc).__name__}: {exc}"), task)
        return lost

    # -- faults -------------------------------------------------------------------------

    def _enforcing(self) -> bool:
        """Whether the hard wall limit applies (our own pool, whose workers can be killed)."""
        return self.owned and self.limit > 0 and executors.can_kill(self.pool)

    def _overdue(self) -> list[Future]:
        """The tasks in flight running for longer than the hard wall limit."""
        if not self._enforcing():
            return []
        now = time.perf_counter()
        for future in self.pending:
            if future.running():
                self.first_running.setdefault(future, now)
        return [f for f, t0 in self.first_running.items()
                if f in self.pending and now - t0 > self.limit]

    def _fail_hung(self, hung: list[Future]) -> None:
        """Kill the pool's workers; the hung tasks become failed rows."""
        executors.kill_workers(self.pool)
        for future in hung:
            task = self.pending.pop(future)
            self.first_running.pop(future)
            self._add(_row(task, reason=f"exceeded hard wall limit of {self.limit:g} s "
                                        "(worker killed)", wall_s=self.limit), task)

    def _recover(self, lost: list[Task], hung: list[Future]) -> None:
        """After a worker death or a kill: requeue, suspect or fail what was in flight, and
        replace the pool."""
        # The pool is unusable: every task still in flight ends, broken or (if it finished
        # just before) with its result.
        lost += self._collect(wait(self.pending, timeout=60)[0])
        lost += [self.pending.pop(f) for f in list(self.pending)]  # should not happen
        self.first_running.clear()
        if hung:
            self.todo.extendleft(reversed(lost))  # killed by us, not by themselves
        elif self.solo:  # it broke a pool again, alone: it is the cause
            codes = executors.describe_exit(executors.dead_worker_exit_codes(self.pool))
            for culprit in lost:
                self._add(_row(culprit, reason=f"worker process died ({codes}), "
                                               "again when rerun alone"), culprit)
        else:
            self.suspects.extend(lost)
        self._replace_pool()

    def _replace_pool(self) -> None:
        if not self.owned:  # the caller's executor: not ours to replace
            raise BrokenExecutor("the executor broke; run_sweep was given no make_executor "
                                 "to replace it")
        executors.shutdown(self.pool, kill=True)
        self.pool, self.deaths = self.factory(), self.deaths + 1

    # -- the end ------------------------------------------------------------------------

    def _save(self) -> list[dict]:
        table = store.write_rows(self.directory, self.rows.values(), self.record)
        self.last_flush = time.perf_counter()
        return table

    def _log(self, session: dict, interrupted: bool) -> None:
        if self.new:
            store.log_session(self.directory, session["started"], self.new,
                              _engine(self.pool, self.limit, self.deaths, interrupted,
                                      session["lock"]), session["output"],
                              session["git_revision"], study_versions(self.record))

    def stop(self, exc: BaseException, session: dict) -> None:
        """The loop was left by `exc` (an interrupt, a broken caller's executor, a failed
        write): keep what finished, stop the pool, save."""
        # A future holding e.g. the interrupt itself is not a result.
        self._collect([f for f in self.pending if f.done() and not f.cancelled() and
                       isinstance(f.exception(), (Exception, type(None))) and
                       not isinstance(f.exception(), executors.ExecutorUnavailable)])
        self.bar.close()
        if self.owned and executors.can_kill(self.pool):
            executors.shutdown(self.pool, kill=True)  # its queued tasks fail with it
        else:
            for future in self.pending:
                future.cancel()
            if self.owned:
                executors.shutdown(self.pool, kill=True)
        if not isinstance(exc, store.StoreWriteError):  # that write has just failed
            self._save()
            self._log(session, interrupted=True)

    def finish(self, session: dict) -> list[dict]:
        """The loop ended: stop our pool, save the whole table, log the session."""
        self.bar.close()
        if self.owned:
            executors.shutdown(self.pool)
        table = self._save()
        self._log(session, interrupted=False)
        return table


def _engine(pool: Executor, limit: float, deaths: int, interrupted: bool,
            lock: store.Lock) -> dict:
    """How a session ran, for the provenance (not part of the sweep's identity)."""
    return {"executor": type(pool).__name__, "hard_wall_s": limit,
            "pools_replaced": deaths, "interrupted": interrupted, **lock.record()}
