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

The command line is a thin layer over the same functions: `python -m compare sweep
... --out DIR` and `compare.OAT(...).run(DIR)` write the same store, and
`compare.StudyResult(DIR)` reads one either made.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from firetruck_core import NAMES, ParameterSet, Response, nominal

from . import executors, models, report, verify
from .plan import MODEL_CHOICES, Plan, with_study_accuracy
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


def _model_names(models_: str | Sequence[str]) -> tuple[str, ...]:
    if isinstance(models_, str):
        if models_ not in MODEL_CHOICES:
            raise ValueError(f"models {models_!r}: choose from {', '.join(MODEL_CHOICES)} "
                             "or give a sequence of model names")
        return MODEL_CHOICES[models_]
    return tuple(models_)


@dataclass
class OAT:
    """The one-at-a-time study of spec section 7 on one or two models.

    `levels` in whole percent of the base value (default 1..200); `base` a parameter
    set or changes over nominal; `options` the models' settings options (each model
    takes its own, as with the CLI; `accuracy` defaults to plan.STUDY_ACCURACY).
    """

    models: str | Sequence[str] = "analytic"
    params: Sequence[str] = NAMES
    levels: Iterable[int] = range(1, 201)
    base: ParameterSet | Mapping[str, float] | None = None
    kinematics: str | None = None
    options: dict = field(default_factory=dict)

    def plan(self) -> Plan:
        names = _model_names(self.models)
        return Plan(models=names, params=tuple(self.params), levels=tuple(self.levels),
                    base=parameters(self.base), kinematics=self.kinematics,
                    options=with_study_accuracy(names, dict(self.options)))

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
        run_sweep(plan, out, make_executor=executors.executor_factory(jobs, executor),
                  progress=progress)
        return StudyResult(out)


class StudyResult:
    """A finished (or partial) study read from its store: tables, indices, agreement, figures."""

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)
        self.report = report.build(self.directory)

    @property
    def models(self) -> list[str]:
        return self.report["provenance"]["plan"]["models"]

    @property
    def table(self):
        """One row per run, as the store holds them (pandas DataFrame)."""
        import pandas as pd

        return pd.DataFrame(self.report["rows"])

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
        report.write(self.directory)
        return self.directory / report.REPORT_MD
