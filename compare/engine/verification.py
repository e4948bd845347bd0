"""The verification ladder as the API runs it: a truck's five rungs (compare.engine.verify)
or the rungs of any model or pair (compare.engine.ladder), one `Ladder` result."""

from __future__ import annotations

import time
from dataclasses import dataclass

from firetruck_core.parameters import ParameterSet, as_parameter_set

from compare.engine import verify
from compare.engine.ladder import AGREEMENT_RTOL, run_ladder, to_json
from compare.engine.plan import model_names
from compare.engine.models import as_user_model, resolve


@dataclass
class Ladder:
    """The verification ladder's outcome on one model, or on a reference and others.

    Attributes
    ----------
    models : list
        The models under test (`verify.Model` records for a truck's own ladder, UserModel
        objects for the general one).
    params : ParameterSet or None
        The trucks' point (None for models of yours: their nominal point and a sample).
    rungs : list of verify.Rung
        One record per rung (name, measured, tolerance, passed, detail).
    wall_s : float
        The ladder's run time.

    Example
    -------
    >>> result = verify_models("analytic")   # doctest: +SKIP
    >>> result.passed, [r.name for r in result.rungs]   # doctest: +SKIP
    """

    models: list
    params: ParameterSet | None
    rungs: list
    wall_s: float

    @property
    def model(self):
        """The (last) model under test.

        Returns
        -------
        verify.Model or UserModel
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
            return to_json(self.models, self.rungs, self.wall_s)
        return verify.to_json(self.model, self.params, self.rungs, self.wall_s)

    def to_pandas(self):
        """The rungs as a table.

        Returns
        -------
        pandas.DataFrame
            One row per rung: rung, passed, measured, criterion, tolerance, detail.
        """
        import pandas as pd

        return pd.DataFrame([{"rung": r.name, "passed": r.passed, "measured": r.measured,
                              "criterion": r.criterion, "tolerance": r.tolerance,
                              "detail": r.detail} for r in self.rungs])


def verify_models(model: str = "mbs", params=None, *, reference: str | None = None,
           points: int = 8, seed: int = 0,
           agreement_rtol: float | None = None) -> Ladder:
    """Run the verification ladder on a truck, or on any model or pair.

    Parameters
    ----------
    model : str or sequence
        ``"analytic"``, ``"mbs"`` (each truck's five rungs against independent truths:
        closed form, energy, convergence, the other model, small angle), ``"both"`` (the
        MBS's rungs, its agreement rung against the ODE), or models of yours
        (``"MODULE:NAME[,MODULE:NAME]"``, objects): agreement with the first at the nominal
        point and a seeded sample, self-convergence, determinism, reference points.
    params : ParameterSet, mapping or None
        The trucks' point (as for `parameters`); it needs a road (A > 0).
    reference : str, optional
        A CSV of reference points (parameter columns, `expected`, `tolerance`), models of
        yours only.
    points, seed : int
        The agreement rung's sample: `points` beside the nominal one, from `seed`.
    agreement_rtol : float, optional
        The agreement rung's tolerance (relative; default `AGREEMENT_RTOL`).

    Returns
    -------
    Ladder

    Example
    -------
    >>> verify_models("quarter_car.ode:model,quarter_car.mbs:model").passed   # doctest: +SKIP
    True
    """
    names = model_names(model)
    if all(isinstance(m, str) and m in verify.MODELS for m in names) and reference is None:
        return _trucks_ladder(model, names, params)
    if params is not None:
        raise ValueError("params is the trucks' point; a model of yours is verified at its "
                         "nominal point and a sample around it")
    if isinstance(points, bool) or not isinstance(points, int) or points < 0:
        raise ValueError(f"points must be a whole number >= 0; got {points!r}")
    objects = [as_user_model(resolve(m)) for m in names]
    start = time.perf_counter()
    rungs = run_ladder(
        objects, points=points, seed=seed, reference=reference,
        agreement_rtol=AGREEMENT_RTOL if agreement_rtol is None
        else agreement_rtol)
    if not rungs:
        raise ValueError(f"model {model!r}: no rung applies (give a second model to agree "
                         "with, a reference file, or a model with an accuracy setting or a "
                         "MODULE:NAME)")
    return Ladder(objects, None, rungs, time.perf_counter() - start)


def _trucks_ladder(model, names: tuple, params) -> Ladder:
    """A truck's five rungs (`verify.run_ladder`): on the one truck named, or on the MBS of
    "both" (its agreement rung against the ODE)."""
    under_test = names[1:] or names[:1]
    if len(under_test) != 1:
        raise ValueError(f"model {model!r}: the trucks' ladder runs on one truck (or "
                         "both: the MBS against the ODE)")
    params = as_parameter_set(params)
    if params.A == 0:
        raise ValueError("the ladder needs a road (A > 0): with A = 0 there is nothing to "
                         "compare")
    truck = verify.MODELS[under_test[0]]()
    start = time.perf_counter()
    rungs = verify.run_ladder(truck, params)
    return Ladder([truck], params, rungs, time.perf_counter() - start)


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
