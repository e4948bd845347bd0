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

A model of your own follows `compare.Model`: an object with `parameters` (name ->
nominal value) that is called with a dict of values and returns a float, or a mapping of
the outputs it declares (`outputs`: name -> unit; docs/models.md); pass it as `models=`
directly, or as "MODULE:NAME". The trucks are models of the same protocol.

The command line is a thin layer over the same functions: `python -m compare sweep
... --out DIR` and `compare.OAT(...).run(DIR)` write the same store, and
`compare.StudyResult(DIR)` reads one either made; `python -m compare gsa ...` and
`compare.Morris(...)` / `compare.Sobol(...)` likewise, read by `compare.GlobalResult(DIR)`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from firetruck_core import ParameterSet, Response
from firetruck_core.parameters import as_parameter_set as parameters

from compare import store
from compare.analysis import problem
from compare.analysis import methods
from compare.engine import executors, models, schedule, truck_rungs
from compare.engine.verification import Ladder, verification_ladder, verify_models as ladder
from compare.engine.runs import modes, run_models
from compare.engine.studies import ProblemField, common, design_size, levels_of, run_into
from compare.engine.executors import ExecutorUnavailable  # noqa: F401 (for the command line)
from compare.engine.models import Model, Outcome, Truck
from compare.analysis.designs import MAX_LEVEL_PCT  # noqa: F401 (for the command line)
from compare.engine.plan import (MODEL_CHOICES, STUDY_ACCURACY, GlobalPlan, Plan,  # noqa: F401
                                 check_param_names, check_size_arguments, model_names)
from compare.engine.models import outputs_of, registered  # noqa: F401 (for the command line)
from compare.engine.provenance import versions  # noqa: F401 (for the command line)
from compare.engine.sweep import SweepResult, default_hard_wall_s  # noqa: F401
from compare.reports.ladder_figures import write_ladder_csv, write_ladder_plots  # noqa: F401
from compare.reports.results import (GlobalResult, StudyResult, compare_stores, open_result,
                                     write_report)
from compare.errors import (ArgumentError, ModelError, RunFailed, StoreError,  # noqa: F401
                            StoreLocked, StoreWriteError, WriteError)

# What the command line takes from here (it imports nothing else of the engine): module
# attributes, not the public API (`__all__`, the names of `compare`).
GSA_METHODS = tuple(methods.METHODS)
DEFAULT_TRAJECTORIES, DEFAULT_SAMPLES = GlobalPlan.DEFAULT_TRAJECTORIES, GlobalPlan.DEFAULT_SAMPLES
DEFAULT_SIZES = GlobalPlan.DEFAULT_SIZES
DEFAULT_RANGE = problem.DEFAULT_RANGE
LADDER_MODELS = tuple(truck_rungs.MODELS)
T_STUDY = truck_rungs.T_STUDY
describe_holder = store.describe_holder
executor_factory = executors.executor_factory
default_jobs = schedule.default_jobs

# The public API: the names of `compare` (compare/__init__.py), the same list.
__all__ = ["Delta", "FAST", "GlobalResult", "Ladder", "Model", "Morris", "OAT", "Outcome",
           "PAWN", "Sobol", "StudyResult", "Truck", "compare_stores", "ladder", "modes",
           "open_result", "parameters", "run_models", "simulate", "verification_ladder",
           "write_report"]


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
    return models.resolve(model, parameters(params), kinematics, options).simulate()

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
    output : str, optional
        The output the result analyses: one the models declare (default their first; the
        trucks' ``"rms"``, or another metric of theirs).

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
    output: str | None = None

    def plan(self) -> Plan:
        """The plan (validated: a bad value is a ValueError naming it).

        Returns
        -------
        compare.engine.plan.Plan
        """
        return Plan(levels=levels_of(self.levels), **common(self))

    def n_runs(self) -> int:
        """The number of runs of the whole study.

        Returns
        -------
        int
            models x parameters x levels.
        """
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
        jobs : int or None
            Worker processes (1: serial, in this process; None: the processors this
            process may use, or this process for a study too small to pay for them,
            `compare.engine.schedule.jobs_for`).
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
        out, sweep = run_into(plan, out, self.output, jobs=jobs, executor=executor,
                          progress=progress, hard_wall_s=hard_wall_s,
                          make_executor=make_executor)
        return StudyResult(out, output=self.output, sweep=sweep)

@dataclass
class _Global:
    """What every global study shares: models, parameters, ranges, groups, seed, settings.

    Each parameter varies uniformly within `range` percent of its base value, or
    within `bounds[name] = (low, high)` where given; `options` and `output` as for OAT
    (`accuracy` defaults to `STUDY_ACCURACY`). `groups` (Morris and Sobol'): ``"truck"``
    (the trucks' natural groups), a mapping group -> parameters (a parameter in none is a
    group of its own) or SALib's list of a group per parameter. `problem`: a SALib
    ``ProblemSpec`` or its ``{"names", "bounds", "groups"}`` dict, instead of `params`,
    `bounds` and `groups` (uniform distributions only); ``study.problem()`` gives the
    design's problem back as a ``ProblemSpec``, and ``study.matrix()`` its sample matrix,
    so that the design can be checked in SALib directly.
    """

    models: object = "analytic"
    params: Sequence[str] | None = None
    bounds: Mapping[str, tuple[float, float]] | None = None
    range: tuple[float, float] = problem.DEFAULT_RANGE
    seed: int = 0
    base: ParameterSet | Mapping[str, float] | None = None
    kinematics: str | None = None
    options: dict = field(default_factory=dict)
    output: str | None = None
    groups: object = None
    problem: Mapping | None = ProblemField()

    def plan(self) -> GlobalPlan:
        """The plan (validated: a bad value is a ValueError naming it).

        Returns
        -------
        compare.engine.plan.GlobalPlan
        """
        params, bounds, groups = self._problem_arguments()
        shared = common(self)
        if self.problem.given is not None:
            shared["params"] = params
        if isinstance(groups, str) and groups != "truck":
            raise ArgumentError("groups", "give \"truck\", a mapping group -> parameters or "
                                          "SALib's list of a group per parameter", groups)
        return GlobalPlan(method=self.method, range_pct=self.range, bounds=bounds,
                          seed=self.seed, groups=groups, **self._size(), **shared)

    def _size(self) -> dict:
        """The design's size as the plan takes it: Morris' trajectories, the others' N."""
        if self.method == "morris":
            return {"trajectories": design_size("trajectories", self.trajectories)}
        return {"n": design_size("samples", self.samples)}

    def _problem_arguments(self) -> tuple:
        """(params, bounds, groups) from `problem`, or as given."""
        problem = self.problem.given
        if problem is None:
            if self.bounds is not None and not isinstance(self.bounds, Mapping):
                raise TypeError("bounds must be a mapping of parameter names to (low, high); "
                                f"got {type(self.bounds).__name__}")
            return self.params, dict(self.bounds or {}), self.groups
        if self.params is not None or self.bounds or self.groups is not None:
            raise ValueError("problem gives the parameters, their bounds and groups: give "
                             "problem, or params, bounds and groups, not both")
        if not isinstance(problem, Mapping):
            raise TypeError("problem must be a SALib ProblemSpec or a dict with names and "
                            f"bounds (and groups); got {type(problem).__name__}")
        names, bounds = problem.get("names"), problem.get("bounds")
        if names is None or bounds is None:
            raise ValueError("problem needs 'names' and 'bounds' (SALib's problem keys)")
        if isinstance(names, str) or len(names) != len(bounds):
            raise ValueError(f"problem has {len(names)} names and {len(bounds)} bounds")
        if problem.get("num_vars") not in (None, len(names)):
            raise ValueError(f"problem: num_vars {problem['num_vars']!r} but {len(names)} "
                             "names")
        dists = problem.get("dists")
        if dists is not None and any(d != "unif" for d in dists):
            raise ValueError("problem: every parameter varies uniformly within its bounds "
                             "here (dists 'unif'); got "
                             + ", ".join(sorted({str(d) for d in dists if d != "unif"})))
        groups = problem.get("groups")
        groups = None if not groups or list(groups) == list(names) else list(groups)
        return tuple(names), {n: tuple(b) for n, b in zip(names, bounds)}, groups

    def matrix(self):
        """SALib's sample matrix of the design.

        Returns
        -------
        numpy.ndarray
            One row per run of a model, in sample id order; the columns the parameters
            varied: what ``study.problem().sample_*`` gives with the same size and seed.

        Example
        -------
        >>> study = Sobol(params=["m", "A"], samples=8)
        >>> bool((study.problem().sample_sobol(8, calc_second_order=True, scramble=True,
        ...                                    seed=0).samples == study.matrix()).all())
        True
        """
        return self.plan().design.matrix.copy()

    def n_runs(self) -> int:
        """The number of runs of the whole study.

        Returns
        -------
        int
            The design's size x the models.
        """
        return self.plan().n_runs()

    def cost(self) -> str:
        """What the study costs, in one line (said before it starts).

        Returns
        -------
        str
            The runs per model and in all, e.g. "morris on analytic: r (D + 1) = 20 x 24
            = 480 runs per model, 480 runs in all ...".
        """
        plan = self.plan()
        design = plan.design
        g, grouped = len(design.labels), bool(design.problem.groups)
        f = "G" if grouped else "D"
        per_model = {"morris": lambda: f"r ({f} + 1) = {design.trajectories} x {g + 1}",
                     "sobol": lambda: f"N (2{f} + 2) = {design.n} x {2 * g + 2}",
                     "fast": lambda: f"N D = {design.n} x {len(design.problem.names)}",
                     }.get(plan.method, lambda: f"N = {design.n}")()
        return (f"{plan.method} on {', '.join(plan.models)}: {per_model} = {design.size()} "
                f"runs per model" + (f" (G = {g} groups)" if grouped else "")
                + f", {plan.n_runs()} runs in all (those already in the store are not rerun)")

    def run(self, out: str | Path | None = None, *, jobs: int = 1, executor=None,
            progress: bool = False, oat: str | Path | None = None,
            hard_wall_s: float | None = None, make_executor=None) -> "GlobalResult":
        """Run what is not yet in the store `out`.

        A store of the same study at a smaller size (fewer Morris trajectories or Sobol'
        base samples, the same seed and bounds) grows: its runs are kept, only the new
        samples run.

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
        out, sweep = run_into(plan, out, self.output, jobs=jobs, executor=executor,
                          progress=progress, hard_wall_s=hard_wall_s,
                          make_executor=make_executor)
        return GlobalResult(out, oat, output=self.output, sweep=sweep)

@dataclass
class Morris(_Global):
    """Morris' elementary effects (SALib) on `trajectories` trajectories: r (D + 1) runs
    (r (G + 1) with G groups).

    Parameters
    ----------
    models, params, bounds, range, seed, base, kinematics, options, output, groups, problem
        As for `Sobol` (see `_Global`).
    trajectories : int
        r, the number of trajectories (>= 2); raised on an existing store, the store grows.

    Example
    -------
    >>> Morris(params=["m", "k_rs"], trajectories=4).n_runs()   # doctest: +SKIP
    12
    """

    trajectories: int = GlobalPlan.DEFAULT_TRAJECTORIES

    method = "morris"


@dataclass
class Sobol(_Global):
    """Sobol' indices (SALib, Saltelli's scheme) from N = `samples` base samples.

    Parameters
    ----------
    models, params, bounds, range, seed, base, kinematics, options, output
        As for `OAT`; `bounds` absolute per parameter, else `range` in percent of the base.
    groups, problem
        See `_Global`.
    samples : int
        N, a power of 2: N (2D + 2) runs (N (2G + 2) with G groups); raised on an existing
        store, the store grows.

    Example
    -------
    >>> Sobol(params=["m", "k_rs"], samples=8).n_runs()   # doctest: +SKIP
    48
    """

    samples: int = GlobalPlan.DEFAULT_SAMPLES

    method = "sobol"


@dataclass
class FAST(_Global):
    """The extended FAST (eFAST, SALib): S1 and ST from one search curve of N = `samples`
    points per parameter, N D runs. No groups; a new N is a new design.

    Parameters
    ----------
    models, params, bounds, range, seed, base, kinematics, options, output, problem
        See `_Global`.
    samples : int
        N per parameter, > 4 M^2 = 64 (M = 4 harmonics).

    Example
    -------
    >>> FAST(params=["m", "k_rs"], samples=129).n_runs()
    258
    """

    samples: int = GlobalPlan.DEFAULT_SIZES["fast"]

    method = "fast"


@dataclass
class Delta(_Global):
    """Borgonovo's moment-independent delta and S1 (SALib.analyze.delta) from a Latin
    hypercube of N = `samples` runs. No groups; a new N is a new design.

    Parameters
    ----------
    models, params, bounds, range, seed, base, kinematics, options, output, problem
        See `_Global`.
    samples : int
        N, at least 100.

    Example
    -------
    >>> Delta(params=["m", "k_rs"], samples=200).n_runs()
    200
    """

    samples: int = GlobalPlan.DEFAULT_SIZES["delta"]

    method = "delta"


@dataclass
class PAWN(_Global):
    """PAWN (SALib.analyze.pawn): the Kolmogorov-Smirnov distance of the output's
    distribution conditioned on 10 slices of each parameter (median, mean, ...), from a
    Latin hypercube of N = `samples` runs. No groups; a new N is a new design.

    Parameters
    ----------
    models, params, bounds, range, seed, base, kinematics, options, output, problem
        See `_Global`.
    samples : int
        N, at least 50.

    Example
    -------
    >>> PAWN(samples=200).n_runs()
    200
    """

    samples: int = GlobalPlan.DEFAULT_SIZES["pawn"]

    method = "pawn"



GLOBAL_STUDIES = {"morris": Morris, "sobol": Sobol, "fast": FAST, "delta": Delta, "pawn": PAWN}
