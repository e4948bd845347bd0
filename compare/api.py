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

import tempfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from firetruck_core import ParameterSet, Response, nominal

from . import designs, executors, gsa, gsa_report, models, report, store, verify
from .plan import GlobalPlan, Plan, model_names, with_study_accuracy
from .sensitivity import SET_NAMES, SETS
from .sweep import run_sweep


def parameters(params: ParameterSet | Mapping[str, float] | None = None) -> ParameterSet:
    """A parameter set from a set, a mapping of changes over nominal, or None (nominal)."""
    if params is None:
        return nominal()
    if isinstance(params, ParameterSet):
        return params
    return nominal().replace(dict(params))


def simulate(model: str = "analytic", params: ParameterSet | Mapping[str, float] | None = None,
             *, kinematics: str | None = None, **options) -> Response:
    """One run of `model` ("analytic" or "mbs") with the model's own settings options.

    `options` are fields of the model's Settings (e.g. `rtol=1e-10` for the analytic
    model, `gravity=True` for either); an option the model does not take is an error.
    """
    settings = models.make_settings(model, kinematics, **options)
    return models.simulate(model, parameters(params), settings)


def verification_ladder(model: str = "mbs", params=None):
    """The five rungs of the verification ladder on `model` (see compare.verify) as a DataFrame."""
    import pandas as pd

    if model not in verify.MODELS:
        raise ValueError(f"unknown model {model!r}; choose from {', '.join(verify.MODELS)}")
    rungs = verify.run_ladder(verify.MODELS[model](), parameters(params))
    return pd.DataFrame([{"rung": r.name, "passed": r.passed, "measured": r.measured,
                          "criterion": r.criterion, "tolerance": r.tolerance,
                          "detail": r.detail} for r in rungs])


@dataclass
class OAT:
    """The one-at-a-time study of spec section 7 on one or two models.

    `models`: "analytic", "mbs", "both", "MODULE:NAME", a model object or a sequence
    of them; `params` default all of the model's; `levels` in whole percent of the
    base value (default 1..200); `base` a parameter set or changes over nominal;
    `options` the trucks' settings options (each model takes its own, as with the CLI;
    `accuracy` defaults to plan.STUDY_ACCURACY); `output` what the result analyses (one
    of firetruck_core.metrics.METRICS, default the spec's rms; the store records them all,
    and `StudyResult(DIR, output=...)` reads any of them).
    """

    models: object = "analytic"
    params: Sequence[str] | None = None
    levels: Iterable[int] = range(1, 201)
    base: ParameterSet | Mapping[str, float] | None = None
    kinematics: str | None = None
    options: dict = field(default_factory=dict)
    output: str = "rms"

    def plan(self) -> Plan:
        return Plan(levels=tuple(self.levels), **_common(self))

    def n_runs(self) -> int:
        return self.plan().n_runs()

    def run(self, out: str | Path | None = None, *, jobs: int = 1, executor: str | None = None,
            progress: bool = False) -> "StudyResult":
        """Run what is not yet in the store `out` (a new temporary directory if None).

        `jobs` worker processes, or `executor` ("dask-local:N" or "dask://HOST:PORT").
        Interrupted, the finished runs stay in `out`; the same call resumes.
        """
        plan = self.plan()
        out = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="firetruck-oat-"))
        _run(plan, out, jobs, executor, progress, self.output)
        return StudyResult(out, output=self.output)


def _common(study) -> dict:
    """What the plan of every study (OAT, Morris, Sobol') takes from it: models, parameters,
    base, kinematics, options (`accuracy` defaulting to the study accuracy)."""
    names = model_names(study.models)
    return dict(models=names, params=None if study.params is None else tuple(study.params),
                base=_base(study.models, study.base), kinematics=study.kinematics,
                options=with_study_accuracy(names, dict(study.options)))


def _run(plan, out: Path, jobs: int, executor: str | None, progress: bool, output: str) -> None:
    """Run a plan into the store `out`, after checking that it will hold `output`."""
    store.output_column(output, plan.record(), out)
    run_sweep(plan, out, make_executor=executors.executor_factory(jobs, executor),
              progress=progress, output=output)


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
    (`accuracy` defaults to plan.STUDY_ACCURACY).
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
        """The plan (its design's size from the subclass: `_size`)."""
        return GlobalPlan(method=self.method, range_pct=tuple(self.range),
                          bounds=dict(self.bounds or {}), seed=self.seed, **self._size(),
                          **_common(self))

    def n_runs(self) -> int:
        return self.plan().n_runs()

    def run(self, out: str | Path | None = None, *, jobs: int = 1, executor: str | None = None,
            progress: bool = False, oat: str | Path | None = None) -> "GlobalResult":
        """Run what is not yet in the store `out` (a new temporary directory if None).

        `jobs` worker processes, or `executor` ("dask-local:N" or "dask://HOST:PORT");
        `oat`: an OAT store whose fuzzy ranking the result sets beside the global one.
        Interrupted, the finished runs stay in `out`; the same call resumes.
        """
        plan = self.plan()
        out = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="firetruck-gsa-"))
        _run(plan, out, jobs, executor, progress, self.output)
        return GlobalResult(out, oat, output=self.output)


@dataclass
class Morris(_Global):
    """Morris' elementary effects (SALib) on `trajectories` trajectories: r (D + 1) runs."""

    trajectories: int = GlobalPlan.DEFAULT_TRAJECTORIES

    method = "morris"

    def _size(self) -> dict:
        return {"trajectories": self.trajectories}


@dataclass
class Sobol(_Global):
    """Sobol' indices (SALib, Saltelli's scheme) from N = `samples` base samples: N (2D + 2)
    runs; N a power of 2."""

    samples: int = GlobalPlan.DEFAULT_SAMPLES

    method = "sobol"

    def _size(self) -> dict:
        return {"n": self.samples}


class _Result:
    """What a study's result read from its store offers whatever the design: the models,
    the table, the output analysed (`self.report` is the design's report, built by
    `_build`)."""

    def __init__(self, directory: str | Path, output: str = "rms"):
        self.directory = Path(directory)
        self.report = self._build(output)

    @property
    def models(self) -> list[str]:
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


class GlobalResult(_Result):
    """A finished (or partial) global study read from its store: table, indices, agreement,
    the OAT ranking beside (with `oat`, an OAT store, or DIR/oat), figures; of `output`."""

    def __init__(self, directory: str | Path, oat: str | Path | None = None,
                 output: str = "rms"):
        self.oat = oat
        super().__init__(directory, output)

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

    def write_report(self) -> Path:
        """report.md, report.json and the figure into the store; returns report.md's path."""
        gsa_report.write(self.directory, self.oat, self.output)
        return self.directory / report.REPORT_MD


class StudyResult(_Result):
    """A finished (or partial) OAT study read from its store: tables, indices, agreement,
    figures; of `output` (default the spec's rms)."""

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

    def write_report(self) -> Path:
        """report.md, report.json and the figures into the store; returns report.md's path."""
        report.write(self.directory, self.output)
        return self.directory / report.REPORT_MD
