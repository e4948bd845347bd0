"""The verification ladder's one entry point, `verify_models` (`compare.ladder`, `python -m
compare verify`): a truck's six rungs (compare.engine.truck_rungs) or the rungs of any model
or pair (compare.engine.model_rungs, compare.engine.order_rung), one `Ladder` result."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from firetruck_core.parameters import ParameterSet, as_parameter_set

from firetruck_core.jsonio import jsonable, null_nonfinite

from compare.analysis.problem import ArgumentError
from compare.engine import model_checks, model_rungs, order_rung, truck_rungs
from compare.engine.plan import model_names
from compare.engine.models import parameter_mismatch, resolve
from compare.engine.user_models import UserModel

# The tolerances `--tol RUNG=VALUE` sets, and their defaults (None: the rung's own rule,
# said in its docstring). `gci` is the order rung's bound on the GCI of the finest run.
TOLERANCES = {"agreement": model_rungs.AGREEMENT_RTOL, "series": model_rungs.SERIES_RTOL,
              "self-convergence": None, "order": order_rung.ORDER_TOL, "gci": None,
              "reference": None}


@dataclass
class Ladder:
    """The verification ladder's outcome on one model, or on a reference and others.

    Attributes
    ----------
    models : list
        The models under test (`truck_rungs.Model` records for a truck's own ladder, UserModel
        objects for the general one).
    params : ParameterSet or None
        The trucks' point (None for models of yours: their nominal point and a sample).
    rungs : list of truck_rungs.Rung
        One record per rung (name, measured, tolerance, passed, detail).
    wall_s : float
        The ladder's run time.
    tolerances : dict
        The tolerances used (rung -> value; None: the rung's own rule).
    evidence : model_rungs.Evidence or None
        Every model's outcome at every sampled point (models of yours).
    output : str or None
        The named output verified (None: each model's first or only one).

    Example
    -------
    >>> result = verify_models("analytic")   # doctest: +SKIP
    >>> result.passed, [r.name for r in result.rungs]   # doctest: +SKIP
    """

    models: list
    params: ParameterSet | None
    rungs: list
    wall_s: float
    tolerances: dict = field(default_factory=dict)
    evidence: model_rungs.Evidence | None = None
    output: str | None = None

    @property
    def model(self):
        """The (last) model under test.

        Returns
        -------
        truck_rungs.Model or UserModel
        """
        return self.models[-1]

    @property
    def passed(self) -> bool:
        """Whether every rung passed.

        Returns
        -------
        bool
        """
        return all(r.passed for r in self.rungs)

    def to_json(self) -> dict:
        """The ladder as one JSON object.

        Returns
        -------
        dict
            What ``verify --json`` prints.
        """
        if self.params is None:
            return {"models": [m.name for m in self.models], "passed": self.passed,
                    "wall_s": self.wall_s, "output": self.output,
                    "tolerances": self.tolerances,
                    "rungs": [jsonable(r, null_nonfinite) for r in self.rungs],
                    "points": jsonable(self.evidence.rows(), null_nonfinite)
                    if self.evidence else []}
        return {**truck_rungs.to_json(self.model, self.params, self.rungs, self.wall_s),
                "tolerances": self.tolerances}

    def points(self):
        """The per-point evidence as a table (`to_json()["points"]`, `verify --csv`).

        Returns
        -------
        pandas.DataFrame
            One row per sampled point: point, the parameters, output:MODEL,
            difference:MODEL, basis:MODEL, threshold:MODEL.
        """
        import pandas as pd

        return pd.DataFrame(self.evidence.rows() if self.evidence else [])

    def worst_series(self) -> dict:
        """Each model's time series at the worst point (models that declare `response`).

        Returns
        -------
        dict
            model name -> (t, y); empty when no model gives a series.
        """
        if self.evidence is None:
            return {}
        point = self.evidence.points[model_rungs.worst_point(self.evidence)]
        out = {}
        for m in self.models:
            if model_rungs.declares_series(m):
                got, _ = model_rungs.series(m, point)
                if got is not None:
                    out[m.name] = got
        return out

    def to_pandas(self):
        """The rungs as a table.

        Returns
        -------
        pandas.DataFrame
            One row per rung: model (the one the rung checks; a pair's rungs name the model
            compared with the reference), rung, passed, measured, criterion, tolerance,
            detail.
        """
        import pandas as pd

        return pd.DataFrame([{"model": self._model_of(r), "rung": r.name, "passed": r.passed,
                              "measured": r.measured, "criterion": r.criterion,
                              "tolerance": r.tolerance, "detail": r.detail}
                             for r in self.rungs])

    def _model_of(self, rung) -> str:
        """The model a rung checks: a truck's ladder has one; the general ladder's details
        begin with the model's name (longest first: one name may start another)."""
        names = sorted((m.name for m in self.models), key=len, reverse=True)
        if self.params is not None or len(names) == 1:
            return self.model.name
        return next((n for n in names if rung.detail.startswith(n)), "")


def tolerances(given=None) -> dict:
    """The ladder's tolerances: TOLERANCES with `given` (rung -> value) over them.

    Parameters
    ----------
    given : mapping, optional
        ``{"agreement": 1e-3, "order": 0.3}``; a value must be a finite number >= 0 (> 0
        for order and gci).

    Returns
    -------
    dict

    Example
    -------
    >>> tolerances({"order": 0.3})["order"]
    0.3
    """
    out = dict(TOLERANCES)
    for rung, tol in dict(given or {}).items():
        if rung not in TOLERANCES:
            raise ArgumentError("tol", f"unknown rung {rung!r}; choose from "
                                f"{', '.join(TOLERANCES)}")
        low = 0.0 if rung in ("agreement", "series", "self-convergence", "reference") else None
        if not model_rungs.finite_number(tol) or tol < 0 or (low is None and tol == 0):
            raise ArgumentError("tol", f"{rung}={tol!r}: need a finite number "
                                + (">= 0" if low is not None else "> 0"))
        out[rung] = float(tol)
    return out


def verify_models(model: str = "mbs", params=None, *, reference: str | None = None,
                  points: int | None = None, seed: int | None = None,
                  agreement_rtol: float | None = None, tol=None, atol: float | None = None,
                  held=None, fixed=(), bounds=None, output: str | None = None) -> Ladder:
    """Run the verification ladder on a truck, or on any model or pair.

    Parameters
    ----------
    model : str or sequence
        ``"analytic"``, ``"mbs"`` (each truck's rungs against independent truths: closed
        form, energy, convergence, the other model, small angle, order), ``"both"`` (the
        MBS's rungs, its agreement rung against the ODE), or models of yours
        (``"MODULE:NAME[,MODULE:NAME]"``, objects): agreement with the first at the nominal
        point and a seeded sample, series, self-convergence, determinism, order, reference.
    params : ParameterSet, mapping or None
        The trucks' point (as for `parameters`); it needs a road (A > 0).
    reference : str, optional
        A CSV of reference points (parameter columns, `expected`, `tolerance`); for the
        trucks it adds the reference rung to theirs.
    points, seed : int, optional
        The agreement rung's sample (models of yours): `points` beside the nominal one
        (default 8, at most model_rungs.MAX_POINTS), from `seed` (default 0).
    agreement_rtol : float, optional
        The agreement tolerance (as ``tol={"agreement": ...}``).
    tol : mapping, optional
        rung -> tolerance (`tolerances`).
    atol : float, optional
        The agreement's absolute tolerance where the reference output is tiny (default
        `model_rungs.default_atol`).
    held : mapping, optional
        name -> value held at every point of a model of yours (the nominal one too).
    fixed : sequence of str
        Parameters held at nominal.
    bounds : mapping, optional
        name -> (low, high) percent of nominal (default 50:150).
    output : str, optional
        The named output to verify (a model's declared `outputs`).

    Returns
    -------
    Ladder

    Example
    -------
    >>> verify_models("quarter_car.ode:model,quarter_car.mbs:model").passed   # doctest: +SKIP
    True
    """
    tols = tolerances({**dict(tol or {}), **({} if agreement_rtol is None
                                             else {"agreement": agreement_rtol})})
    names = model_names(model)
    if all(isinstance(m, str) and m in truck_rungs.MODELS for m in names):
        sample_options = {"points": points, "seed": seed, "atol": atol,
                          "fix": tuple(fixed) or None, "bounds": bounds or None,
                          "tol": {k: v for k, v in dict(tol or {}).items() if k != "reference"}
                          or agreement_rtol}
        given = [k for k, v in sample_options.items() if v is not None and v != {}]
        if given:
            raise ArgumentError(given[0], "the trucks' ladder runs at one point with "
                                "tolerances from the physics (their rungs say why); this "
                                "option is for models of yours (give --set for the trucks' "
                                "point)")
        if held:
            params = {**dict(params or {}), **dict(held)}
        return _trucks_ladder(model, names, params, reference, tols, output)
    if params is not None:
        raise ValueError("params is the trucks' point; a model of yours takes held values "
                         "(held=, --set) and a sample around its nominal point")
    objects = [resolve(m) for m in names]
    check_matching(objects)
    check_output(objects, output)
    held = {name: objects[0].validate(name, v) for name, v in dict(held or {}).items()}
    start = time.perf_counter()
    sample = model_rungs.sample_points(
        objects[0], 8 if points is None else points, 0 if seed is None else seed,
        bounds=bounds, fixed=tuple(fixed), held=held)
    evidence, rungs = run_ladder(objects, sample, tols, atol=atol, reference=reference,
                                 output=output)
    if not rungs:
        raise ValueError(f"model {model!r}: no rung applies (give a second model to agree "
                         "with, a reference file, or a model with an accuracy setting, an "
                         "order (formal_order, refine) or a MODULE:NAME)")
    return Ladder(objects, None, rungs, time.perf_counter() - start, tols, evidence, output)


def check_matching(objects: list) -> None:
    """ValueError (one line) unless the models share their parameters (a truck beside a
    model of yours has others: refused).

    Parameters
    ----------
    objects : list of model
    """
    for o in objects[1:]:
        which = parameter_mismatch(objects[0], o)
        if which:
            raise ValueError(f"{which}: the models verified together must have the same "
                             "parameters")


def check_output(objects: list, output: str | None) -> None:
    """ValueError unless every model declares `output` (when one is asked for).

    Parameters
    ----------
    objects : list of model
    output : str or None
    """
    if output is None:
        return
    for o in objects:
        declared = model_rungs.declared_outputs(o)
        if output not in declared:
            raise ArgumentError("output", f"model {o.name!r} declares no output {output!r}"
                                + (f"; its outputs: {', '.join(declared)}" if declared else
                                   " (it declares none: leave --output out)"))


def run_ladder(models: list, sample: list[dict], tols: dict, *, atol=None,
               reference: str | None = None, output: str | None = None):
    """The rungs that apply to `models` (one model, or a reference and the others), and the
    evidence of every model at every sampled point.

    Parameters
    ----------
    models : list of UserModel
        The reference first.
    sample : list of dict
        The sampled points, the nominal (or held) one first.
    tols : dict
        `tolerances()`.
    atol : float, optional
    reference : str, optional
        A CSV of reference points (for every model).
    output : str, optional

    Returns
    -------
    tuple
        (model_rungs.Evidence, list of Rung).
    """
    references = {m.name: model_checks.read_reference(reference, m, tols["reference"])
                  for m in models} if reference is not None else {}
    rungs, evidence = [], model_rungs.gather(models, sample, output)
    for m in models[1:]:
        rungs.append(model_rungs.rung_agreement(models[0], m, evidence, tols["agreement"],
                                                atol))
        if model_rungs.declares_series(models[0]) and model_rungs.declares_series(m):
            rungs.append(model_rungs.rung_series(models[0], m, sample, tols["series"]))
    order_points = [sample[0], sample[model_rungs.worst_point(evidence)]]
    for m in models:
        if model_checks.declares_accuracy(m):
            rungs.append(model_checks.rung_self_convergence(m, sample[0],
                                                            tols["self-convergence"]))
        if getattr(m, "ref", None) is not None:
            rungs.append(model_checks.rung_determinism(m, sample[0], output))
        if order_rung.declares_order(m):
            gci = tols["gci"] or order_rung.accuracy_asked(m, tols["agreement"])
            rungs.append(order_rung.rung_order(
                m, order_points, value=lambda x, p: model_rungs.value(x, p, output),
                wrap=lambda obj, name: UserModel.wrap(obj, name=name),
                describe=lambda p: model_rungs.describe(p, sample[0]),
                tol=tols["order"], gci_tol=gci))
        if reference is not None:
            rungs.append(model_checks.rung_reference(m, references[m.name], output))
    return evidence, rungs


def _trucks_ladder(model, names: tuple, params, reference, tols, output) -> Ladder:
    """A truck's rungs (`truck_rungs.run_ladder`): on the one truck named, or on the MBS of
    "both" (its agreement rung against the ODE); the reference rung beside them."""
    under_test = names[1:] or names[:1]
    if len(under_test) != 1:
        raise ValueError(f"model {model!r}: the trucks' ladder runs on one truck (or "
                         "both: the MBS against the ODE)")
    params = as_parameter_set(params)
    if params.A == 0:
        raise ValueError("the ladder needs a road (A > 0): with A = 0 there is nothing to "
                         "compare")
    truck = truck_rungs.MODELS[under_test[0]]()
    runner = resolve(under_test[0], params, truck.kinematics)
    if output is not None and reference is None:
        raise ArgumentError("output", "the trucks' rungs check the body acceleration x_m'' "
                            "and its RMS; an output is read by the reference rung only "
                            "(give --reference)")
    check_output([runner], output)
    references = model_checks.read_reference(reference, runner, tols["reference"]) \
        if reference is not None else None
    start = time.perf_counter()
    rungs = truck_rungs.run_ladder(truck, params)
    if references is not None:
        rungs.append(model_checks.rung_reference(runner, references, output))
    used = {"reference": tols["reference"]} if reference is not None else {}
    return Ladder([truck], params, rungs, time.perf_counter() - start, used)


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
    return verify_models(model, params).to_pandas()
