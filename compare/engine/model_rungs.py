"""The rungs of a pair of models that need nothing of the truck: the sample, each model's
guarded run at every point (the evidence table), agreement and series.

For `python -m compare verify --model A,B` (the trucks have their own six rungs,
compare.engine.truck_rungs; the single-model rungs are compare.engine.model_checks, the
order rung compare.engine.order_rung). Each rung is a `compare.engine.rungs.Rung`:

  agreement  B against A, the reference: at the nominal point and at a seeded Latin
             hypercube sample over each parameter's bounds (50-150 % of nominal unless
             set); relative where the reference's output is not tiny against the
             output's scale, absolute against `atol` where it is
  series     where both give a time series (`response(point) -> (t, y)`): the largest
             difference of the series at those points, relative to the reference's peak
"""

from __future__ import annotations

import math
import numbers
import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from compare.analysis.designs import check_count
from compare.analysis.problem import ArgumentError
from compare.engine import guard
from compare.engine.protocol import Outcome, evaluate
from compare.engine.rungs import Rung

AGREEMENT_RTOL = 1e-4  # relative: a pair that is the same system solved well agrees far better
SAMPLE_RANGE = (50.0, 150.0)  # percent of nominal: the sampled points' box
MAX_POINTS = 100_000  # a sample larger than this is a typo, not a check
# Of the reference's peak |y|. A sample-by-sample difference is far more sensitive than the
# RMS: the quarter car's RK44 MBS at h = 1 ms is off its ODE by 5.6e-4 of the peak where a
# damper exponent below 1 has an infinite slope at zero (its RMS by 8e-8); 2 % of the
# sprung mass moves the series by about 3e-2.
SERIES_RTOL = 1e-3
# Where the reference's output is below this fraction of the output's scale (the largest
# |output| at any point), a relative difference says nothing (0 against 5e-5 is "infinite",
# 1e-12 against 2e-12 is 1): judged absolutely, against rtol x this fraction x the scale.
TINY = 1e-3


# -- the model's members, read here only (the protocol's optional members) ------------------

def _target(model):
    return getattr(model, "target", model)


def declared_outputs(model) -> tuple[str, ...]:
    """The output names a model declares (its `outputs`, the first the default).

    Parameters
    ----------
    model : a model object (compare.engine.models.resolve)

    Returns
    -------
    tuple of str
    """
    return tuple(getattr(model, "outputs", None) or ())


def named(outcome: Outcome, output: str | None, model) -> Outcome:
    """The outcome of one named output (None: the model's first) from a run's outcome.

    Parameters
    ----------
    outcome : Outcome
        As `compare.engine.protocol.evaluate` gives it (every output in `values`).
    output : str or None
    model : a model object

    Returns
    -------
    Outcome
        With `output` the named one's value; a failed outcome if the run gave no such
        output.
    """
    if not outcome.ok or output is None:
        return outcome
    if output not in outcome.values:
        return Outcome.failed(f"the model returned no output {output!r} (it returned "
                              f"{', '.join(map(str, outcome.values))})")
    return dataclasses.replace(outcome, output=outcome.values[output])


def value(model, point: dict, output: str | None = None) -> Outcome:
    """The model's outcome at `point`, guarded (`guard.model_call`: prints to stderr, exits
    and `max_wall_s` a failure) and checked; an exception is a failure with its reason.

    Parameters
    ----------
    model : a model object
    point : dict
        Every parameter's value.
    output : str, optional
        The named output (`--output`); the model's first or only one if None.

    Returns
    -------
    Outcome

    Example
    -------
    >>> value(UserModel.load("quarter_car.ode:model"), {...}).ok   # doctest: +SKIP
    True
    """
    try:
        with guard.model_call(model):
            outcome = evaluate(model, point)
    except (Exception, guard.ModelExited) as exc:  # the model's error is the rung's finding
        return Outcome.failed(f"{type(exc).__name__}: {exc}")
    return named(outcome, output, model)


# -- the sample ---------------------------------------------------------------------------

def sample_points(model, n: int, seed: int = 0, *, bounds: Mapping | None = None,
                  fixed: tuple = (), held: Mapping | None = None) -> list[dict]:
    """The nominal point and `n` points of a Latin hypercube over each parameter's bounds.

    Parameters
    ----------
    model : a model object
        Its `parameters` set the box.
    n : int
        Points besides the nominal one, at most MAX_POINTS.
    seed : int
        The sample's seed.
    bounds : mapping, optional
        name -> (low, high) in percent of nominal (default 50:150).
    fixed : tuple of str
        Parameters held at nominal.
    held : mapping, optional
        name -> value held at every point, the nominal one too (`--set`).

    Returns
    -------
    list of dict

    Example
    -------
    >>> points = sample_points(UserModel.load("quarter_car.ode:model"), 4)  # doctest: +SKIP
    >>> len(points)                                                        # doctest: +SKIP
    5
    """
    from scipy.stats import qmc

    n = check_count("points", n, 0, MAX_POINTS)
    held = dict(held or {})
    bounds = dict(bounds or {})
    names = list(model.parameters)
    for name in [*bounds, *fixed, *held]:
        if name not in names:
            raise ArgumentError("bounds" if name in bounds else "fix" if name in fixed
                                else "set", f"unknown parameter {name!r} of model "
                                f"{model.name!r}; its parameters: {', '.join(names)}")
    for name, (low, high) in bounds.items():
        if not (math.isfinite(low) and math.isfinite(high) and 0 <= low < high):
            raise ArgumentError("bounds", f"{name}={low:g}:{high:g} needs 0 <= LOW < HIGH "
                                "(percent of nominal)")
    nominal = {p: held.get(p, v) for p, v in model.parameters.items()}
    varied = [p for p in names if p not in fixed and p not in held]
    points = [nominal]
    if n > 0 and varied:
        unit = qmc.LatinHypercube(d=len(varied), seed=seed).random(n)
        for row in unit:
            point = dict(nominal)
            for p, u in zip(varied, row):
                low, high = bounds.get(p, SAMPLE_RANGE)
                point[p] = nominal[p] * (low + (high - low) * u) / 100
            points.append(point)
    return points


def describe(point: dict, nominal: dict) -> str:
    """A point as the changes from `nominal` ("the nominal point" if none).

    Parameters
    ----------
    point, nominal : dict

    Returns
    -------
    str
    """
    changed = {p: v for p, v in point.items() if v != nominal.get(p)}
    return "the nominal point" if not changed else ", ".join(
        f"{p} = {v:.6g}" for p, v in changed.items())


# -- the evidence: every model at every point ---------------------------------------------

@dataclass
class Evidence:
    """Every model's outcome at every sampled point, and each pair's difference there.

    Attributes
    ----------
    points : list of dict
        The sampled points, the nominal one first.
    outcomes : dict
        model name -> list of Outcome, one per point.
    differences : dict
        other model's name -> list of (difference, basis, threshold) per point (NaN where a
        run failed); basis "relative" or "absolute".
    """

    points: list
    outcomes: dict
    differences: dict = field(default_factory=dict)

    def rows(self) -> list[dict]:
        """The per-point table (`verify --json` `points`, `verify --csv`): one flat row per
        point, parameters by name, then `output:MODEL`, `difference:MODEL`,
        `basis:MODEL`, `threshold:MODEL` (the last three for each model after the first),
        `reason:MODEL` where a run failed.

        Returns
        -------
        list of dict
        """
        rows = []
        for i, point in enumerate(self.points):
            row = {"point": i, **point}
            for name, outs in self.outcomes.items():
                row[f"output:{name}"] = outs[i].output if outs[i].ok else None
            for name, diffs in self.differences.items():
                d, basis, threshold = diffs[i]
                row[f"difference:{name}"] = None if math.isnan(d) else d
                row[f"basis:{name}"] = basis
                row[f"threshold:{name}"] = threshold
            for name, outs in self.outcomes.items():
                if not outs[i].ok:
                    row[f"reason:{name}"] = outs[i].reason
            rows.append(row)
        return rows


def gather(models: list, points: list[dict], output: str | None = None) -> Evidence:
    """Each model's guarded run at each point.

    Parameters
    ----------
    models : list
        The reference first.
    points : list of dict
    output : str, optional
        The named output.

    Returns
    -------
    Evidence
    """
    return Evidence(points, {m.name: [value(m, p, output) for p in points] for m in models})


def default_atol(evidence: Evidence, rtol: float) -> float:
    """The absolute tolerance where a reference output is tiny: `rtol` x TINY x the output's
    scale (the largest |output| of any model at any point); 0 when every output is 0.

    Parameters
    ----------
    evidence : Evidence
    rtol : float

    Returns
    -------
    float
    """
    values = [abs(o.output) for outs in evidence.outcomes.values() for o in outs if o.ok]
    return rtol * TINY * max(values, default=0.0)


def rung_agreement(reference, other, evidence: Evidence, rtol: float = AGREEMENT_RTOL,
                   atol: float | None = None) -> Rung:
    """`other` against `reference` at every point: |difference| <= max(rtol |reference|,
    atol), judged relatively where rtol |reference| >= atol and absolutely elsewhere (a
    reference output of zero or tiny against the output's scale).

    Parameters
    ----------
    reference, other : model
    evidence : Evidence
        Both models' outcomes (`gather`); this rung adds `other`'s differences to it.
    rtol : float
    atol : float, optional
        Default `default_atol`.

    Returns
    -------
    Rung
        measured and tolerance of the worst point, in its basis.
    """
    start = time.perf_counter()
    atol = default_atol(evidence, rtol) if atol is None else atol
    a_out, b_out = evidence.outcomes[reference.name], evidence.outcomes[other.name]
    diffs, failed, worst = [], [], None
    for i, (a, b) in enumerate(zip(a_out, b_out)):
        if not (a.ok and b.ok):
            failed.append((i, a.reason if not a.ok else b.reason))
            diffs.append((math.nan, "", math.nan))
            continue
        gap = abs(b.output - a.output)
        relative = rtol * abs(a.output) >= atol and a.output != 0
        entry = (gap / abs(a.output), "relative", rtol) if relative else (gap, "absolute", atol)
        diffs.append(entry)
        score = entry[0] / entry[2] if entry[2] > 0 else (math.inf if entry[0] > 0 else 0.0)
        if worst is None or score > worst[0]:
            worst = (score, i, entry)
    evidence.differences[other.name] = diffs
    nominal = evidence.points[0]
    if failed:
        i, reason = failed[0]
        return Rung("agreement", math.nan, rtol, False,
                    f"{len(failed)} of {len(diffs)} points failed; first at "
                    f"{describe(evidence.points[i], nominal)}: {reason}",
                    wall_s=time.perf_counter() - start)
    _, i, (measured, basis, tolerance) = worst
    absolute = sum(d[1] == "absolute" for d in diffs)
    how = (f"judged relatively (rtol {rtol:g})" if not absolute else
           f"judged absolutely against atol {atol:.3g} at {absolute} point(s) where the "
           f"reference's output is below atol/rtol, relatively (rtol {rtol:g}) elsewhere")
    return Rung("agreement", measured, tolerance, measured <= tolerance,
                f"{other.name} against {reference.name} at {len(diffs)} points (nominal and "
                f"a Latin hypercube); {how}; worst ({basis}) at "
                f"{describe(evidence.points[i], nominal)}", wall_s=time.perf_counter() - start)


def worst_point(evidence: Evidence) -> int:
    """The index of the point with the largest difference over its threshold (0 if none).

    Parameters
    ----------
    evidence : Evidence

    Returns
    -------
    int
    """
    best, where = -1.0, 0
    for diffs in evidence.differences.values():
        for i, (d, _, threshold) in enumerate(diffs):
            score = d / threshold if threshold and threshold > 0 else d
            if not math.isnan(score) and score > best:
                best, where = score, i
    return where


# -- series --------------------------------------------------------------------------------

def declares_series(model) -> bool:
    """Whether the model declares `response(point) -> (t, y)`.

    Parameters
    ----------
    model : UserModel or object

    Returns
    -------
    bool
    """
    return callable(getattr(_target(model), "response", None))


def series(model, point: dict):
    """The model's time series at `point`: ((t, y), "") or (None, the reason it has none).

    Parameters
    ----------
    model : UserModel
    point : dict

    Returns
    -------
    tuple
    """
    try:
        with guard.model_call(model):
            t, y = _target(model).response(dict(point))
        t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    except (Exception, guard.ModelExited) as exc:
        return None, f"{model.name}'s response raised or returned no (t, y): " \
                     f"{type(exc).__name__}: {exc}"
    if t.ndim != 1 or t.shape != y.shape or t.size < 2:
        return None, (f"{model.name}'s response gave shapes {t.shape} and {y.shape}, not two "
                      "equal 1-D arrays of two or more samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        bad = int(np.sum(~np.isfinite(y)) + np.sum(~np.isfinite(t)))
        return None, f"{model.name}'s series has {bad} non-finite (NaN or infinite) samples"
    return (t, y), ""


def rung_series(reference, other, points: list[dict], rtol: float = SERIES_RTOL) -> Rung:
    """Where both models declare a series (`declares_series`): the largest difference of
    the two series at any sample, over `points`, relative to the reference's peak |y|.
    A series that cannot be had, or is not finite, fails the rung with its reason.

    Parameters
    ----------
    reference, other : model
    points : list of dict
    rtol : float

    Returns
    -------
    Rung
    """
    start = time.perf_counter()
    worst, where = -1.0, None
    for point in points:
        where_now = describe(point, points[0])
        (a, why_a), (b, why_b) = series(reference, point), series(other, point)
        problem = why_a or why_b
        if not problem and (a[0].shape != b[0].shape or not np.allclose(a[0], b[0])):
            problem = "the two series are not on the same time grid"
        if problem:
            return Rung("series", math.nan, rtol, False, f"at {where_now}: {problem}",
                        wall_s=time.perf_counter() - start)
        peak = float(np.max(np.abs(a[1]))) or 1.0
        d = float(np.max(np.abs(b[1] - a[1]))) / peak
        if d > worst:
            worst, where = d, point
    return Rung("series", worst, rtol, worst <= rtol,
                f"{other.name} against {reference.name}: largest |difference| of the series "
                f"over the reference's peak, at {len(points)} points; worst at "
                f"{describe(where, points[0])}", wall_s=time.perf_counter() - start)


def finite_number(x) -> bool:
    """Whether `x` is a finite real number (not a bool)."""
    return isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x)
