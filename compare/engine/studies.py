"""What the API's study classes (compare.api: OAT, Morris, Sobol, FAST, Delta, PAWN) share:
their arguments checked in Python's terms, a plan run into its store, the `problem` field.
"""

from __future__ import annotations

import numbers
import tempfile
from collections.abc import Mapping
from concurrent.futures import Executor
from pathlib import Path


from compare import store
from compare.errors import ArgumentError
from compare.engine import executors, models
from compare.engine.plan import check_levels
from compare.engine.sweep import SweepResult, default_hard_wall_s, run_sweep


def check_jobs(jobs, executor) -> None:
    """jobs: None (the processors here, `executors.AutoJobs`) or a whole number in range."""
    if isinstance(jobs, bool) or not isinstance(jobs, (numbers.Integral, type(None))):
        raise TypeError(f"jobs must be a whole number of worker processes; got {jobs!r}")
    if jobs is not None and not 1 <= jobs <= executors.MAX_JOBS:
        raise ArgumentError("jobs", f"need at least 1 and at most {executors.MAX_JOBS} worker "
                                    "processes (4 x the cores here)", jobs)
    if executor is not None and not isinstance(executor, (str, Executor)):
        raise TypeError("executor must be a Dask address (\"dask-local:N\", "
                        "\"dask://HOST:PORT\") or a concurrent.futures.Executor; got "
                        f"{type(executor).__name__}")


def store_dir(out) -> Path:
    """The store directory of a run (a new temporary one if None); "" is refused."""
    if out is None:
        return Path(tempfile.mkdtemp(prefix="compare-study-"))
    if not str(out).strip():
        raise ValueError("out is empty: give a directory (or None for a temporary one)")
    return Path(out)


def check_inputs(plan) -> None:
    """Before any run: each model that can check its runs' inputs (`check_points`: a truck's
    road covers every run) does, on every sample of the plan; an ArgumentError otherwise."""
    points = [(sample.id, sample.point) for sample in plan.samples()]
    for name in plan.models:
        check = getattr(plan.model(name), "check_points", None)
        if check is not None:
            check(points)


def run_into(plan, out, output: str | None, *, jobs: int, executor, progress: bool,
         hard_wall_s: float | None, make_executor) -> tuple[Path, SweepResult]:
    """Run a plan into the store `out`, after checking that it will hold `output` (None:
    the models' default output) and that every run's inputs are there (`check_inputs`)."""
    check_jobs(jobs, executor)
    check_inputs(plan)
    out = store_dir(out)
    store.output_column(output, plan.record(), out)  # one the store holds, or refused now
    given = executor if isinstance(executor, Executor) else None
    if given is None and make_executor is None:
        make_executor = executors.executor_factory(None if jobs is None else int(jobs),
                                                   executor)
    if given is not None:
        return out, run_sweep(plan, out, given, progress=progress, output=output)
    return out, run_sweep(plan, out, make_executor=make_executor, progress=progress,
                          output=output,
                          hard_wall_s=hard_wall_s or default_hard_wall_s(plan))


def levels_of(levels) -> tuple[int, ...]:
    """Levels as whole percents: ints (numpy's too); 50.0, 50.5 or True are refused, before
    anything is written (`plan.check_levels`)."""
    return check_levels(levels)


def common(study) -> dict:
    """What the plan of every study (OAT, Morris, Sobol') takes from it: models, parameters,
    base, kinematics, options (`accuracy` defaulting to the study accuracy)."""
    names = models.model_names(study.models)
    if isinstance(study.params, str):
        raise TypeError(f"params must be a sequence of names, e.g. [{study.params!r}]; got "
                        "a string")
    if not isinstance(study.options, Mapping):
        raise TypeError(f"options must be a mapping of settings options; got "
                        f"{type(study.options).__name__}")
    return dict(models=names, params=None if study.params is None else tuple(study.params),
                base=study.base, kinematics=study.kinematics,
                options=models.with_study_accuracy(names, dict(study.options)))


class Problem:
    """A study's `problem`: what was given as ``problem=`` (`given`: a SALib ProblemSpec, its
    dict, or None), and, called, the design's problem as a SALib ``ProblemSpec``."""

    def __init__(self, study, given):
        self.study, self.given = study, given

    def __call__(self):
        """The design's problem (names, bounds, groups) as a SALib ``ProblemSpec``, to check
        the design in SALib directly (see the study's `matrix`)."""
        from SALib import ProblemSpec

        return ProblemSpec(self.study.plan().design.problem.salib())

    def __eq__(self, other):
        return isinstance(other, Problem) and self.given == other.given

    def __repr__(self):
        return repr(self.given)


class ProblemField:
    """The `problem` field of a global study: set with ``problem=...``, read as a `Problem`
    (``study.problem()`` exports the design's ProblemSpec, ``study.problem.given`` is what
    was given); its default (the class's) is None."""

    def __set_name__(self, owner, name):
        self.key = f"_{name}_given"

    def __get__(self, study, owner=None):
        if study is None:
            return None  # the dataclass's default
        return Problem(study, study.__dict__.get(self.key))

    def __set__(self, study, value):
        study.__dict__[self.key] = value.given if isinstance(value, Problem) else value


def design_size(name: str, value):
    """A design size given in Python: a whole number >= 1 (0 and None are not a default)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ArgumentError(name, "must be a whole number >= 1", value)
    return int(value)
