"""The Python entry point: one run, the verification ladder, an OAT study, in a few lines.

    import compare
    r = compare.simulate("mbs", {"k_rs": 2e5})          # a firetruck_core.Response
    r.rms, r.to_pandas(), r.plot()
    compare.verification_ladder("mbs")                   # a DataFrame, one row per rung

    study = compare.OAT(models="both", params=["m", "k_rs"], levels=range(10, 201, 10))
    result = study.run("results/quick")                  # the resumable store of the CLI
    result.table                                         # one row per run (pandas)
    result.indices()                                     # SI worst and memberships
    result.agreement()                                   # the MBS against the ODE
    rms_fig, si_fig = result.figures()
    compare.StudyResult("results/quick", output="rms_wk").indices()  # a comfort metric

    gsa = compare.Morris(params=["m", "k_rs", "s_rs"], trajectories=10)
    result = gsa.run("results/morris", oat="results/quick")  # a GlobalResult
    result.indices()                                     # mu*, its interval, sigma, rank
    result.versus_oat()                                  # beside the OAT fuzzy ranking
    compare.Sobol(models=my_model, bounds={"x": (0, 1)}, samples=1024).run().indices()

A model of your own is an object with `parameters` (name -> nominal value) that
is called with a dict of values and returns a float (compare.models); pass it
as `models=` directly, or as "MODULE:NAME".

The command line is a thin layer over the same functions: `python -m compare sweep
... --out DIR` and `compare.OAT(...).run(DIR)` write the same store, and
`compare.StudyResult(DIR)` reads one either made; `python -m compare gsa ...` and
`compare.Morris(...)` / `compare.Sobol(...)` likewise, read by `compare.GlobalResult(DIR)`.
"""

from __future__ import annotations

import functools
import numbers
import tempfile
import time
from concurrent.futures import Executor
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from firetruck_core import ParameterSet, Response, nominal
from firetruck_core.files import WriteError

from compare import store
from compare.analysis import designs, gsa
from compare.analysis.designs import ArgumentError
from compare.analysis.sensitivity import SET_NAMES, SETS
from compare.engine import executors, models, verify
from compare.engine.executors import ExecutorUnavailable
from compare.engine.models import Outcome, RunFailed, Truck
from compare.engine.plan import (MODEL_CHOICES, STUDY_ACCURACY, GlobalPlan, Plan, check_levels,
                                 model_names, parse_levels, with_study_accuracy)
from compare.engine.provenance import versions
from compare.engine.sweep import SweepResult, default_hard_wall_s, run_sweep
from compare.reports import gsa as gsa_report
from compare.reports import oat as report
from compare.store import StoreError, StoreLocked, StoreWriteError

# What the command line takes from here (it imports nothing else of the engine).
GSA_METHODS = tuple(designs.METHODS)
DEFAULT_TRAJECTORIES, DEFAULT_SAMPLES = GlobalPlan.DEFAULT_TRAJECTORIES, GlobalPlan.DEFAULT_SAMPLES
DEFAULT_RANGE = designs.DEFAULT_RANGE
LADDER_MODELS = tuple(verify.MODELS)
TRUCKS = models.MODELS
T_STUDY = verify.T_STUDY
parse_range, parse_bounds, describe_holder = designs.parse_range, designs.parse_bounds, \
    store.describe_holder
executor_factory = executors.executor_factory

__all__ = ["ArgumentError", "DEFAULT_RANGE", "DEFAULT_SAMPLES", "DEFAULT_TRAJECTORIES",
           "GSA_METHODS", "LADDER_MODELS", "MODEL_CHOICES", "STUDY_ACCURACY", "TRUCKS",
           "ExecutorUnavailable", "GlobalResult", "Ladder", "Morris", "OAT", "Outcome", "RunFailed", "Sobol",
           "StoreError", "StoreLocked", "StoreWriteError", "StudyResult", "SweepResult",
           "T_STUDY", "Truck", "WriteError", "default_hard_wall_s", "model_names", "describe_holder",
           "executor_factory", "ladder", "open_result", "parameters", "parse_bounds",
           "parse_levels", "parse_range", "simulate", "verification_ladder", "versions",
           "write_report"]


def parameters(params: ParameterSet | Mapping[str, float] | None = None) -> ParameterSet:
    """The trucks' parameter set from a set, a mapping of changes over nominal, or None.

    Parameters
    ----------
    params : ParameterSet, mapping or None
        A whole set, changes over the nominal set (``{"k_rs": 2e5}``), or None (nominal).

    Returns
    -------
    ParameterSet
        Validated: a value outside its parameter's range is a ValueError naming it.

    Example
    -------
    >>> parameters({"m": 7000.0}).m
    7000.0
    """
    if params is None:
        return nominal()
    if isinstance(params, ParameterSet):
        return params
    if not isinstance(params, Mapping):
        raise TypeError(f"params must be a ParameterSet, a mapping of parameter names to "
                        f"values, or None; got {type(params).__name__}")
    return nominal().replace(dict(params))


def simulate(model: str = "analytic", params: ParameterSet | Mapping[str, float] | None = None,
             *, kinematics: str | None = None, **options) -> Response:
    """One run of a truck with the model's own settings options.

    Parameters
    ----------
    model : {"analytic", "mbs"}
        The hand-written ODE or the Exudyn multibody model.
    params : ParameterSet, mapping or None
        As for `parameters`.
    kinematics : str, optional
        ``"small-angle"`` (the analytic model's default, the paper's) or ``"exact"``.
    **options
        Fields of the model's Settings (``gravity=True``, ``road="iso8608:C"``,
        ``rtol=1e-10`` for the analytic model); an option the model does not take is a
        ValueError naming it. A road may be given as its text (``"sine"``,
        ``"iso8608:C"``, ``"csv:FILE"``).

    Returns
    -------
    firetruck_core.Response
        The labelled time series, its metrics, status and provenance.

    Example
    -------
    >>> r = simulate("analytic", {"v": 40.0})   # doctest: +SKIP
    >>> r.ok, round(r.rms, 3)                    # doctest: +SKIP
    (True, 0.33)
    """
    if not (isinstance(model, str) and model in models.MODELS):
        raise ValueError(f"model {model!r}: choose from {', '.join(models.MODELS)}")
    settings = models.make_settings(model, kinematics, **models.options_from_python(options))
    return models.simulate(model, parameters(params), settings)


@dataclass
class Ladder:
    """The verification ladder's outcome on one model and point.

    Attributes
    ----------
    model : verify.Model
        The model under test.
    params : ParameterSet
        The point.
    rungs : list of verify.Rung
        One record per rung (name, measured, tolerance, passed, detail).
    wall_s : float
        The ladder's run time.
    """

    model: object
    params: ParameterSet
    rungs: list
    wall_s: float

    @property
    def passed(self) -> bool:
        """Whether every rung passed."""
        return all(r.passed for r in self.rungs)

    def to_json(self) -> dict:
        """The ladder as one JSON object (as ``verify --json`` prints it)."""
        return verify.to_json(self.model, self.params, self.rungs, self.wall_s)

    def to_pandas(self):
        """One row per rung (pandas DataFrame)."""
        import pandas as pd

        return pd.DataFrame([{"rung": r.name, "passed": r.passed, "measured": r.measured,
                              "criterion": r.criterion, "tolerance": r.tolerance,
                              "detail": r.detail} for r in self.rungs])


def ladder(model: str = "mbs", params=None) -> Ladder:
    """Run the verification ladder on a truck.

    Parameters
    ----------
    model : {"analytic", "mbs"}
        The model under test.
    params : ParameterSet, mapping or None
        The point (as for `parameters`); it needs a road (A > 0).

    Returns
    -------
    Ladder
        The rungs, each against an independent truth (closed form, energy, a tight
        reference solve, the other model).

    Example
    -------
    >>> ladder("analytic").passed   # doctest: +SKIP
    True
    """
    if model not in verify.MODELS:
        raise ValueError(f"model {model!r}: choose from {', '.join(verify.MODELS)}")
    params = parameters(params)
    if params.A == 0:
        raise ValueError("the ladder needs a road (A > 0): with A = 0 there is nothing to "
                         "compare")
    under_test = verify.MODELS[model]()
    start = time.perf_counter()
    rungs = verify.run_ladder(under_test, params)
    return Ladder(under_test, params, rungs, time.perf_counter() - start)


def verification_ladder(model: str = "mbs", params=None):
    """The verification ladder on a truck, as a table.

    Parameters
    ----------
    model : {"analytic", "mbs"}
        The model under test.
    params : ParameterSet, mapping or None
        The point.

    Returns
    -------
    pandas.DataFrame
        One row per rung: rung, passed, measured, criterion, tolerance, detail.

    Example
    -------
    >>> verification_ladder("mbs")["passed"].all()   # doctest: +SKIP
    True
    """
    return ladder(model, params).to_pandas()


def _check_jobs(jobs, executor) -> None:
    if isinstance(jobs, bool) or not isinstance(jobs, numbers.Integral):
        raise TypeError(f"jobs must be a whole number of worker processes; got {jobs!r}")
    if not 1 <= jobs <= executors.MAX_JOBS:
        raise ArgumentError("jobs", f"need at least 1 and at most {executors.MAX_JOBS} worker "
                                    "processes (4 x the cores here)", jobs)
    if executor is not None and not isinstance(executor, (str, Executor)):
        raise TypeError("executor must be a Dask address (\"dask-local:N\", "
                        "\"dask://HOST:PORT\") or a concurrent.futures.Executor; got "
                        f"{type(executor).__name__}")


def _store_dir(out) -> Path:
    """The store directory of a run (a new temporary one if None); "" is refused."""
    if out is None:
        return Path(tempfile.mkdtemp(prefix="firetruck-oat-"))
    if not str(out).strip():
        raise ValueError("out is empty: give a directory (or None for a temporary one)")
    return Path(out)


def _run(plan, out, output: str, *, jobs: int, executor, progress: bool,
         hard_wall_s: float | None, make_executor) -> tuple[Path, SweepResult]:
    """Run a plan into the store `out`, after checking that it will hold `output`."""
    _check_jobs(jobs, executor)
    out = _store_dir(out)
    store.output_column(output, plan.record(), out)
    given = executor if isinstance(executor, Executor) else None
    if given is None and make_executor is None:
        make_executor = executors.executor_factory(int(jobs), executor)
    if given is not None:
        return out, run_sweep(plan, out, given, progress=progress, output=output)
    return out, run_sweep(plan, out, make_executor=make_executor, progress=progress,
                          output=output,
                          hard_wall_s=hard_wall_s or default_hard_wall_s(plan))


@dataclass
class OAT:
    """The one-at-a-time study of the paper (spec section 7) on one or more models.

    Parameters
    ----------
    models : str, model object or sequence
        ``"analytic"``, ``"mbs"``, ``"both"``, ``"MODULE:NAME"``, a model object, or a
        sequence of them; the first is the reference the others are compared with.
    params : sequence of str, optional
        The parameters to vary (default all of the model's).
    levels : iterable of int
        Whole percents of the base value (default 1..200).
    base : ParameterSet or mapping, optional
        The base point (a set, or changes over nominal).
    kinematics : str, optional
        The trucks' kinematics.
    options : dict
        The trucks' settings options (each model takes its own; ``accuracy`` defaults to
        `STUDY_ACCURACY`).
    output : str
        What the result analyses (``"rms"``, or a metric the store records).

    Example
    -------
    >>> study = OAT(models="both", params=["m", "k_rs"], levels=range(10, 201, 10))
    >>> study.n_runs()   # doctest: +SKIP
    80
    """

    models: object = "analytic"
    params: Sequence[str] | None = None
    levels: Iterable[int] = range(1, 201)
    base: ParameterSet | Mapping[str, float] | None = None
    kinematics: str | None = None
    options: dict = field(default_factory=dict)
    output: str = "rms"

    def plan(self) -> Plan:
        """The plan (validated: a bad value is a ValueError naming it).

        Returns
        -------
        compare.engine.plan.Plan
        """
        return Plan(levels=_levels(self.levels), **_common(self))

    def n_runs(self) -> int:
        """The number of runs of the whole study (models x parameters x levels)."""
        return self.plan().n_runs()

    def run(self, out: str | Path | None = None, *, jobs: int = 1, executor=None,
            progress: bool = False, hard_wall_s: float | None = None,
            make_executor=None) -> "StudyResult":
        """Run what is not yet in the store `out`.

        Parameters
        ----------
        out : str or Path, optional
            The store directory (a new temporary one if None). Interrupted, the finished
            runs stay there; the same call resumes.
        jobs : int
            Worker processes (1: serial, in this process).
        executor : str or concurrent.futures.Executor, optional
            ``"dask-local:N"``, ``"dask://HOST:PORT"``, or an executor of yours.
        progress : bool
            Show a progress bar.
        hard_wall_s : float, optional
            With ``jobs >= 2``: a run still going after this long has its worker killed.
        make_executor : callable, optional
            A factory of executors (as `executor_factory` makes), instead of `jobs`.

        Returns
        -------
        StudyResult
            The store read back; ``result.sweep`` says what this call ran.
        """
        plan = self.plan()
        out, sweep = _run(plan, out, self.output, jobs=jobs, executor=executor,
                          progress=progress, hard_wall_s=hard_wall_s,
                          make_executor=make_executor)
        return StudyResult(out, output=self.output, sweep=sweep)


def _levels(levels) -> tuple[int, ...]:
    """Levels as whole percents: ints (numpy's too); 50.0, 50.5 or True are refused, before
    anything is written (`plan.check_levels`)."""
    return check_levels(levels)


def _common(study) -> dict:
    """What the plan of every study (OAT, Morris, Sobol') takes from it: models, parameters,
    base, kinematics, options (`accuracy` defaulting to the study accuracy)."""
    names = model_names(study.models)
    if isinstance(study.params, str):
        raise TypeError(f"params must be a sequence of names, e.g. [{study.params!r}]; got "
                        "a string")
    if not isinstance(study.options, Mapping):
        raise TypeError(f"options must be a mapping of settings options; got "
                        f"{type(study.options).__name__}")
    return dict(models=names, params=None if study.params is None else tuple(study.params),
                base=_base(study.models, study.base), kinematics=study.kinematics,
                options=with_study_accuracy(names, models.options_from_python(study.options)))


def _base(models_, base):
    """The trucks' base as a parameter set; a user model's as changes to its parameters."""
    specs = model_names(models_)
    if all(isinstance(m, str) and m in models.TRUCKS for m in specs):
        return parameters(base)
    return base


@dataclass
class _Global:
    """What Morris and Sobol' studies share: models, parameters, ranges, seed, settings.

    Each parameter varies uniformly within `range` percent of its base value, or
    within `bounds[name] = (low, high)` where given; `options` and `output` as for OAT
    (`accuracy` defaults to `STUDY_ACCURACY`).
    """

    models: object = "analytic"
    params: Sequence[str] | None = None
    bounds: Mapping[str, tuple[float, float]] | None = None
    range: tuple[float, float] = designs.DEFAULT_RANGE
    seed: int = 0
    base: ParameterSet | Mapping[str, float] | None = None
    kinematics: str | None = None
    options: dict = field(default_factory=dict)
    output: str = "rms"

    def plan(self) -> GlobalPlan:
        """The plan (validated: a bad value is a ValueError naming it).

        Returns
        -------
        compare.engine.plan.GlobalPlan
        """
        if self.bounds is not None and not isinstance(self.bounds, Mapping):
            raise TypeError(f"bounds must be a mapping of parameter names to (low, high); got "
                            f"{type(self.bounds).__name__}")
        return GlobalPlan(method=self.method, range_pct=self.range,
                          bounds=dict(self.bounds or {}), seed=self.seed, **self._size(),
                          **_common(self))

    def n_runs(self) -> int:
        """The number of runs of the whole study (all models)."""
        return self.plan().n_runs()

    def cost(self) -> str:
        """What the study costs in runs, in one line (said before it starts)."""
        plan = self.plan()
        d, design = len(plan.params), plan.design
        per_model = (f"r (D + 1) = {design.trajectories} x {d + 1}" if plan.method == "morris"
                     else f"N (2D + 2) = {design.n} x {2 * d + 2}")
        return (f"{plan.method} on {', '.join(plan.models)}: {per_model} = {design.size()} "
                f"runs per model, {plan.n_runs()} runs in all (those already in the store "
                "are not rerun)")

    def run(self, out: str | Path | None = None, *, jobs: int = 1, executor=None,
            progress: bool = False, oat: str | Path | None = None,
            hard_wall_s: float | None = None, make_executor=None) -> "GlobalResult":
        """Run what is not yet in the store `out`.

        Parameters
        ----------
        out, jobs, executor, progress, hard_wall_s, make_executor
            As for `OAT.run`.
        oat : str or Path, optional
            An OAT store whose fuzzy ranking the result sets beside the global one.

        Returns
        -------
        GlobalResult
            The store read back; ``result.sweep`` says what this call ran.
        """
        plan = self.plan()
        out, sweep = _run(plan, out, self.output, jobs=jobs, executor=executor,
                          progress=progress, hard_wall_s=hard_wall_s,
                          make_executor=make_executor)
        return GlobalResult(out, oat, output=self.output, sweep=sweep)


def _size(name: str, value):
    """A design size given in Python: a whole number >= 1 (0 and None are not a default)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"{name} must be a whole number >= 1; got {value!r}")
    return int(value)


@dataclass
class Morris(_Global):
    """Morris' elementary effects (SALib) on `trajectories` trajectories: r (D + 1) runs.

    Parameters
    ----------
    models, params, bounds, range, seed, base, kinematics, options, output
        As for `Sobol` (see `_Global`).
    trajectories : int
        r, the number of trajectories (>= 1).

    Example
    -------
    >>> Morris(params=["m", "k_rs"], trajectories=4).n_runs()   # doctest: +SKIP
    12
    """

    trajectories: int = GlobalPlan.DEFAULT_TRAJECTORIES

    method = "morris"

    def _size(self) -> dict:
        return {"trajectories": _size("trajectories", self.trajectories)}


@dataclass
class Sobol(_Global):
    """Sobol' indices (SALib, Saltelli's scheme) from N = `samples` base samples.

    Parameters
    ----------
    models, params, bounds, range, seed, base, kinematics, options, output
        As for `OAT`; `bounds` absolute per parameter, else `range` in percent of the base.
    samples : int
        N, a power of 2: N (2D + 2) runs.

    Example
    -------
    >>> Sobol(params=["m", "k_rs"], samples=8).n_runs()   # doctest: +SKIP
    48
    """

    samples: int = GlobalPlan.DEFAULT_SAMPLES

    method = "sobol"

    def _size(self) -> dict:
        return {"n": _size("samples", self.samples)}


class _Result:
    """What a study's result read from its store offers whatever the design: the models,
    the table, the output analysed, the report (built on first use by `_build`), and
    `sweep`, what the run that made it did (None when read from a store)."""

    def __init__(self, directory: str | Path, output: str = "rms",
                 sweep: SweepResult | None = None):
        self.directory = Path(directory)
        self._output = output
        self.sweep = sweep
        provenance = store.read_provenance(directory)
        if store.is_global(provenance) != self._global:
            held = ("an OAT sweep", "a global study")[not self._global]
            reader = ("compare.StudyResult", "compare.GlobalResult")[not self._global]
            raise StoreError(f"{directory} holds {held}: read it with {reader} or python -m "
                             "compare report")
        store.table_of(provenance).column(output)  # an output it does not hold: said now

    @functools.cached_property
    def report(self) -> dict:
        """The report of the store (tables, indices, agreement), as a dict."""
        return self._build(self._output)

    @property
    def models(self) -> list[str]:
        """The study's models, the reference first."""
        return self.report["provenance"]["plan"]["models"]

    @property
    def output(self) -> str:
        """The output analysed (one of `outputs`)."""
        return self.report["output"]

    @property
    def outputs(self) -> tuple[str, ...]:
        """The outputs the store holds (a store of the format before the metrics: rms)."""
        return self.report["outputs"]

    @property
    def table(self):
        """One row per run, as the store holds them (pandas DataFrame)."""
        import pandas as pd

        return pd.DataFrame(self.report["rows"])

    def report_command(self) -> str:
        """The command that prints this result's report."""
        return report.report_command(str(self.directory), self._output)


class GlobalResult(_Result):
    """A finished (or partial) global study read from its store: table, indices, agreement,
    the OAT ranking beside (with `oat`, an OAT store, or DIR/oat), figures; of `output`."""

    _global = True

    def __init__(self, directory: str | Path, oat: str | Path | None = None,
                 output: str = "rms", sweep: SweepResult | None = None):
        self.oat = oat
        super().__init__(directory, output, sweep)

    def _build(self, output: str) -> dict:
        return gsa_report.build(self.directory, self.oat, output)

    @property
    def method(self) -> str:
        return self.report["method"]

    def indices(self):
        """Per model and parameter: the indices with their 95 % intervals and the rank by
        the main index (ST or mu_star), as a DataFrame (empty for a model without indices)."""
        import pandas as pd

        records = []
        for m, r in self.report["results"].items():
            if r["indices"] is None:
                continue
            rank = {p: i + 1 for i, p in enumerate(gsa.ranking(r["indices"], self.method))}
            records += [{"model": m, "param": p, **x, "rank": rank[p]}
                        for p, x in r["indices"].items()]
        return pd.DataFrame(records).set_index(["model", "param"]) if records else pd.DataFrame()

    def agreement(self):
        """Per parameter: the second model's indices and rank against the first's (None with
        one model); the rank correlations are in `self.report["agreement"]`."""
        import pandas as pd

        agr = self.report["agreement"]
        if agr is None:
            return None
        a, b = agr["models"]
        records = []
        for p, r in agr["params"].items():
            row = {"param": p, f"rank_{a}": r["rank"][0], f"rank_{b}": r["rank"][1]}
            for k in ("mu_star", "S1", "ST"):
                if k in r:
                    row.update({f"{k}_{a}": r[k][0], f"{k}_{b}": r[k][1],
                                f"{k}_diff": r[f"{k}_diff"],
                                f"{k}_within_conf": r[f"{k}_within_conf"]})
            records.append(row)
        return pd.DataFrame(records).set_index("param")

    def versus_oat(self):
        """Per model and parameter: the global rank, the OAT rank over the OAT store's whole
        range and within this study's bounds, and whether they disagree (None without an
        OAT store); the rank correlations are in `self.report["oat"]`."""
        import pandas as pd

        versus = self.report["oat"]
        if versus is None:
            return None
        records = []
        for m, both in versus["models"].items():
            for p, x in (both["whole"] or {"params": {}})["params"].items():
                inside = (both["within"] or {"params": {}})["params"].get(p, {})
                records.append({"model": m, "param": p, "global_rank": x["global_rank"],
                                "oat_rank": x["oat_rank"], "disagree": x["disagree"],
                                "oat_rank_within": inside.get("oat_rank"),
                                "disagree_within": inside.get("disagree")})
        return pd.DataFrame(records).set_index(["model", "param"])

    def figures(self):
        """(the mu*-sigma plane or the S1/ST bars,) as matplotlib Figures."""
        return (gsa_report.figure(self.report),)

    def summary(self) -> str:
        """One line: each model's parameters by the main index (the three first)."""
        return gsa_report.summary_line(self.report, self.report_command())

    def write_report(self) -> Path:
        """report.md, report.json and the figure into the store; returns report.md's path."""
        gsa_report.write(self.directory, self.oat, self.output)
        return self.directory / report.REPORT_MD


class StudyResult(_Result):
    """A finished (or partial) OAT study read from its store: tables, indices, agreement,
    figures; of `output` (default the spec's rms)."""

    _global = False

    def _build(self, output: str) -> dict:
        return report.build(self.directory, output)

    def indices(self):
        """Per model and parameter: SI worst, the four memberships, failed steps (DataFrame)."""
        import pandas as pd

        records = []
        for m, by_param in self.report["results"].items():
            for p, r in by_param.items():
                membership = r["membership"] or [None] * len(SETS)
                records.append({"model": m, "param": p, "si_worst": r["si_worst"],
                                **{SET_NAMES[k]: x for k, x in zip(SETS, membership)},
                                "failed_steps": r["failed"], "steps": r["steps"]})
        return pd.DataFrame(records).set_index(["model", "param"])

    def agreement(self):
        """Per parameter: the second model against the first (None with one model)."""
        import pandas as pd

        agr = self.report["agreement"]
        if agr is None:
            return None
        return pd.DataFrame([{"param": p, "max_rms_rel_diff": r["max_rms_rel_diff"],
                              "max_abs_si_diff": r["max_abs_si_diff"],
                              "max_membership_diff": r["max_membership_diff"],
                              "dominant_set": tuple(r["dominant"]),
                              "dominant_agrees": r["dominant_agrees"],
                              "same_set_fraction": r["same_set_fraction"]}
                             for p, r in agr["params"].items()]).set_index("param")

    def figures(self):
        """(RMS against parameter value, SI per step) as matplotlib Figures."""
        return report.rms_figure(self.report), report.si_figure(self.report)

    def summary(self) -> str:
        """One line: the most sensitive parameter of each model."""
        return report.summary_line(self.report, self.report_command())

    def write_report(self) -> Path:
        """report.md, report.json and the figures into the store; returns report.md's path."""
        report.write(self.directory, self.output)
        return self.directory / report.REPORT_MD


def open_result(directory: str | Path, output: str = "rms",
                oat: str | Path | None = None) -> StudyResult | GlobalResult:
    """The result of the store at `directory`, whatever its design.

    Parameters
    ----------
    directory : str or Path
        A store (`OAT.run`, `Morris.run`, `python -m compare sweep|gsa`).
    output : str
        The output to analyse.
    oat : str or Path, optional
        A global store only: an OAT store whose ranking goes beside.

    Returns
    -------
    StudyResult or GlobalResult

    Raises
    ------
    StoreError
        Not a store, or a damaged one (one line naming the file).

    Example
    -------
    >>> open_result("results/quick").summary()   # doctest: +SKIP
    """
    if not str(directory).strip():
        raise ValueError("directory is empty: give a store directory")
    if store.is_global(store.read_provenance(directory)):
        return GlobalResult(directory, oat, output)
    if oat is not None:
        raise ValueError(f"oat sets an OAT store beside a global one; {directory} is an OAT "
                         "store")
    return StudyResult(directory, output)


def write_report(directory: str | Path, output: str = "rms",
                 oat: str | Path | None = None) -> dict:
    """Write the report of a store into it (report.md, report.json, figures).

    Parameters
    ----------
    directory, output, oat
        As for `open_result`.

    Returns
    -------
    dict
        ``global`` (bool), ``report`` (the report's dict), ``markdown`` (its text),
        ``json`` (what ``report --json`` prints) and ``files`` (the names written).

    Example
    -------
    >>> write_report("results/quick")["files"]   # doctest: +SKIP
    ['report.md', 'report.json', 'rms.png', 'si.png']
    """
    result = open_result(directory, output, oat)
    if isinstance(result, GlobalResult):
        rep, text = gsa_report.write(directory, oat, output)
        return {"global": True, "report": rep, "markdown": text,
                "json": gsa_report.to_json(rep),
                "files": [report.REPORT_MD, report.REPORT_JSON,
                          gsa_report.FIGURE[rep["method"]]]}
    rep, text = report.write(directory, output)
    return {"global": False, "report": rep, "markdown": text, "json": report.to_json(rep),
            "files": [report.REPORT_MD, report.REPORT_JSON, report.RMS_PNG, report.SI_PNG]}
