"""A verification ladder for any model or pair: the rungs that need nothing of the truck.

For `python -m compare verify --model A[,B]` with a model of yours (the trucks have their
own five rungs, compare.engine.truck_rungs). Each rung is a `compare.engine.rungs.Rung`:

  agreement         B against A, the reference: at the nominal point and at a seeded Latin
                    hypercube sample across the parameters' ranges (50-150 % of nominal);
                    the worst relative difference and where it is
  series            where both give a time series (`response(point) -> (t, y)`): the
                    largest difference of the series at those points, relative to the
                    reference's peak
  self-convergence  a model that declares `accuracy` and `with_accuracy(a)`: the output
                    moves by no more than its own error estimate (or the ladder's `rtol`)
                    when the accuracy is tightened tenfold
  determinism       the same point gives the same output, bit for bit, in a fresh process
                    (a model importable as MODULE:NAME)
  reference         points a user supplies (a CSV: parameter columns, `expected`,
                    `tolerance`): closed forms and published values
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import time

import numpy as np


from firetruck_core.files import read_text


from compare.engine.models import Outcome, evaluate
from compare.engine.user_models import UserModel
from compare.engine.rungs import Rung

AGREEMENT_RTOL = 1e-4  # relative: a pair that is the same system solved well agrees far better
SELF_RTOL = 1e-6  # relative, for a model that gives no error estimate of its own
SAMPLE_RANGE = (0.5, 1.5)  # x nominal: the sampled points' box
MAX_REFERENCE_BYTES = 1 << 20


def sample_points(model: UserModel, n: int, seed: int = 0) -> list[dict]:
    """`n` points of a Latin hypercube over 50-150 % of each nominal value (a nominal 0
    stays 0), and the nominal point first.

    Parameters
    ----------
    model : UserModel
        Its `parameters` set the box.
    n : int
        Points besides the nominal one.
    seed : int
        The sample's seed.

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

    nominal = dict(model.parameters)
    points = [nominal]
    if n > 0:
        unit = qmc.LatinHypercube(d=len(nominal), seed=seed).random(n)
        low, high = SAMPLE_RANGE
        for row in unit:
            points.append({p: v * (low + (high - low) * u) for (p, v), u in
                           zip(nominal.items(), row)})
    return points


def value(model: UserModel, point: dict) -> Outcome:
    """The model's outcome, checked (`models.evaluate`); an exception is a failure."""
    try:
        return evaluate(model, point)
    except Exception as exc:  # the model's own error is the rung's finding, not a crash
        return Outcome.failed(f"{type(exc).__name__}: {exc}")


def _describe(point: dict, nominal: dict) -> str:
    changed = {p: v for p, v in point.items() if v != nominal[p]}
    return "the nominal point" if not changed else ", ".join(
        f"{p} = {v:.6g}" for p, v in changed.items())


def rung_agreement(reference: UserModel, other: UserModel, points: list[dict],
                   rtol: float = AGREEMENT_RTOL) -> Rung:
    """`other` against `reference` at `points`: the largest relative difference."""
    start = time.perf_counter()
    worst, where, failed = -1.0, None, []
    for point in points:
        a, b = value(reference, point), value(other, point)
        if not (a.ok and b.ok):
            failed.append((point, a.reason if not a.ok else b.reason))
            continue
        d = abs(b.output - a.output) / abs(a.output) if a.output else abs(b.output)
        if d > worst:
            worst, where = d, point
    nominal = reference.parameters
    if failed:
        point, reason = failed[0]
        return Rung("agreement", math.nan, rtol, False,
                    f"{len(failed)} of {len(points)} points failed; first at "
                    f"{_describe(point, nominal)}: {reason}", wall_s=time.perf_counter() - start)
    return Rung("agreement", worst, rtol, worst <= rtol,
                f"{other.name} against {reference.name} at {len(points)} points (nominal and "
                f"a Latin hypercube over 50-150 %); worst at {_describe(where, nominal)}",
                wall_s=time.perf_counter() - start)


# Of the reference's peak |y|. A sample-by-sample difference is far more sensitive than the
# RMS: the quarter car's RK44 MBS at h = 1 ms is off its ODE by 5.6e-4 of the peak where a
# damper exponent below 1 has an infinite slope at zero (its RMS by 8e-8); 2 % of the
# sprung mass moves the series by about 3e-2.
SERIES_RTOL = 1e-3


def _series(model: UserModel, point: dict):
    """The model's time series at `point` ((t, y) from its `response`), or None."""
    response = getattr(model.target, "response", None)
    if response is None:
        return None
    try:
        t, y = response(dict(point))
        return np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    except Exception:  # a failed run: the agreement rung reports it
        return None


def rung_series(reference: UserModel, other: UserModel, points: list[dict],
                rtol: float = SERIES_RTOL) -> Rung | None:
    """Where both models give a time series (`response(point) -> (t, y)`): the largest
    difference of the two series at any sample, over `points`, relative to the reference's
    peak |y|; None if either gives none."""
    if _series(reference, points[0]) is None or _series(other, points[0]) is None:
        return None
    start = time.perf_counter()
    worst, where = -1.0, None
    for point in points:
        a, b = _series(reference, point), _series(other, point)
        if a is None or b is None or a[0].shape != b[0].shape or not np.allclose(a[0], b[0]):
            return Rung("series", math.nan, rtol, False,
                        f"at {_describe(point, reference.parameters)}: a run failed or the two "
                        "series are not on the same time grid",
                        wall_s=time.perf_counter() - start)
        peak = float(np.max(np.abs(a[1]))) or 1.0
        d = float(np.max(np.abs(b[1] - a[1]))) / peak
        if d > worst:
            worst, where = d, point
    return Rung("series", worst, rtol, worst <= rtol,
                f"{other.name} against {reference.name}: largest |difference| of the series "
                f"over the reference's peak, at {len(points)} points; worst at "
                f"{_describe(where, reference.parameters)}", wall_s=time.perf_counter() - start)


def rung_self_convergence(model: UserModel, rtol: float = SELF_RTOL) -> Rung | None:
    """The output at nominal with the accuracy tightened tenfold; None if the model declares
    no accuracy setting."""
    target = model.target
    if getattr(target, "accuracy", None) is None or not hasattr(target, "with_accuracy"):
        return None
    start = time.perf_counter()
    point = dict(model.parameters)
    base = value(model, point)
    tighter = UserModel.wrap(target.with_accuracy(target.accuracy / 10), name=model.name)
    fine = value(tighter, point)
    if not (base.ok and fine.ok):
        return Rung("self-convergence", math.nan, rtol, False,
                    f"a run failed: {base.reason or fine.reason}",
                    wall_s=time.perf_counter() - start)
    moved = abs(fine.output - base.output) / abs(fine.output) if fine.output else abs(base.output)
    tolerance = base.error_estimate if base.error_estimate is not None else rtol
    source = "its own error estimate" if base.error_estimate is not None else "the ladder's rtol"
    return Rung("self-convergence", moved, tolerance, moved <= tolerance,
                f"{model.name}: accuracy {target.accuracy:g} -> {target.accuracy / 10:g} moves "
                f"the output by this much (relative), against {source}",
                wall_s=time.perf_counter() - start)


DETERMINISM = """
import json, sys
from compare.engine.models import evaluate
from compare.engine.user_models import UserModel
model = UserModel.load(sys.argv[1])
outcome = evaluate(model, json.loads(sys.argv[2]))
print(json.dumps({"ok": outcome.ok, "output": repr(outcome.output), "reason": outcome.reason}))
"""


def rung_determinism(model: UserModel) -> Rung | None:
    """The nominal output here and in a fresh process, compared bit for bit; None for a model
    that is not importable by MODULE:NAME (a fresh process cannot find it)."""
    if model.ref is None:
        return None
    start = time.perf_counter()
    point = dict(model.parameters)
    here = value(model, point)
    # a fresh interpreter that finds modules where this one does (a script's directory, a
    # test folder), so that it imports the same model
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    proc = subprocess.run([sys.executable, "-c", DETERMINISM, model.ref, json.dumps(point)],
                          capture_output=True, text=True, timeout=600, env=env)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return Rung("determinism", math.nan, 0.0, False, f"the fresh process failed: {last}",
                    criterion="==", wall_s=time.perf_counter() - start)
    there = json.loads(proc.stdout.strip().splitlines()[-1])
    same = here.ok and there["ok"] and there["output"] == repr(here.output)
    differ = 0.0 if same else (abs(float(there["output"]) - here.output)
                               if here.ok and there["ok"] else math.nan)
    return Rung("determinism", differ, 0.0, same,
                f"{model.name} at nominal: {here.output!r} here, {there['output']} in a fresh "
                "process", criterion="==", wall_s=time.perf_counter() - start)


def read_reference(path: str, model: UserModel) -> list[dict]:
    """The reference points of a CSV: columns of the model's parameters (others stay
    nominal), `expected` and `tolerance` (absolute, on the output); ValueError naming the
    file and line otherwise."""
    try:
        text = read_text(path, MAX_REFERENCE_BYTES)
    except ValueError as exc:
        raise ValueError(f"reference file: {exc}") from None
    rows = list(csv.DictReader(text.splitlines()))
    header = list(rows[0]) if rows else []
    missing = [c for c in ("expected", "tolerance") if c not in header]
    if not rows or missing:
        raise ValueError(f"reference file {path!r}: needs a header with the columns "
                         "expected, tolerance and parameter names, and one row per point")
    unknown = [c for c in header if c not in ("expected", "tolerance")
               and c not in model.parameters]
    if unknown:
        raise ValueError(f"reference file {path!r}: column {unknown[0]!r} is not a parameter "
                         f"of model {model.name!r} ({', '.join(model.parameters)})")
    out = []
    for line, row in enumerate(rows, start=2):
        try:
            values = {k: float(v) for k, v in row.items()}
        except (TypeError, ValueError):
            raise ValueError(f"reference file {path!r}, line {line}: every cell must be a "
                             "number") from None
        if not all(math.isfinite(v) for v in values.values()) or values["tolerance"] < 0:
            raise ValueError(f"reference file {path!r}, line {line}: numbers must be finite "
                             "and the tolerance >= 0")
        point = {**model.parameters, **{k: v for k, v in values.items()
                                        if k not in ("expected", "tolerance")}}
        out.append({"point": point, "expected": values["expected"],
                    "tolerance": values["tolerance"], "line": line})
    return out


def rung_reference(model: UserModel, references: list[dict]) -> Rung:
    """The model at each reference point against the expected value: the largest excess of
    |output - expected| over its tolerance (<= 0 passes)."""
    start = time.perf_counter()
    worst, detail = -math.inf, ""
    for ref in references:
        outcome = value(model, ref["point"])
        if not outcome.ok:
            return Rung("reference", math.nan, 0.0, False,
                        f"line {ref['line']}: the run failed: {outcome.reason}",
                        wall_s=time.perf_counter() - start)
        excess = abs(outcome.output - ref["expected"]) - ref["tolerance"]
        if excess > worst:
            worst = excess
            detail = (f"worst at line {ref['line']}: {outcome.output:.9g} against "
                      f"{ref['expected']:.9g} +- {ref['tolerance']:g}")
    return Rung("reference", worst, 0.0, worst <= 0, f"{model.name}, {len(references)} "
                f"points; {detail}", wall_s=time.perf_counter() - start)


def run_ladder(models: list[UserModel], *, points: int = 8, seed: int = 0,
               reference: str | None = None, agreement_rtol: float = AGREEMENT_RTOL
               ) -> list[Rung]:
    """The rungs that apply to `models` (one model, or a reference and the others).

    Parameters
    ----------
    models : list of UserModel
        The reference first.
    points : int
        Sampled points of the agreement rung besides the nominal one.
    seed : int
        Seed of the sample.
    reference : str, optional
        A CSV of reference points (for every model).
    agreement_rtol : float
        The agreement rung's tolerance (relative).

    Returns
    -------
    list of verify.Rung
        Each rung's name says its model where there are several.

    Example
    -------
    >>> rungs = run_ladder([UserModel.load("quarter_car.ode:model"),
    ...                     UserModel.load("quarter_car.mbs:model")])   # doctest: +SKIP
    """
    rungs = []
    if len(models) > 1:
        sample = sample_points(models[0], points, seed)
        for m in models[1:]:
            rungs.append(rung_agreement(models[0], m, sample, agreement_rtol))
            series = rung_series(models[0], m, sample)
            if series is not None:
                rungs.append(series)
    references = {m.name: read_reference(reference, m) for m in models} if reference else {}
    for m in models:
        for rung in (rung_self_convergence(m), rung_determinism(m)):
            if rung is not None:
                rungs.append(rung)
        if reference:
            rungs.append(rung_reference(m, references[m.name]))
    return rungs


def to_json(models: list[UserModel], rungs: list[Rung], wall_s: float) -> dict:
    """The ladder as `verify --json` prints it for models of yours."""
    from firetruck_core.jsonio import jsonable, null_nonfinite

    return {"models": [m.name for m in models], "passed": all(r.passed for r in rungs),
            "wall_s": wall_s, "rungs": [jsonable(r, null_nonfinite) for r in rungs]}
