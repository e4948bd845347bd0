"""The rungs of one model of yours that need nothing of the truck (the pair's rungs are
compare.engine.model_rungs):

  self-convergence  a model that declares `accuracy` and `with_accuracy(a)`: the output
                    moves by no more than its own error estimate (or the ladder's rtol)
                    when the accuracy is tightened tenfold
  determinism       the same point gives the same output, bit for bit, in a fresh process
                    (a model importable as MODULE:NAME); the child's result comes back on
                    a pipe of its own, which the model's prints cannot reach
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

from firetruck_core.files import read_text

from compare.engine.model_rungs import _target, describe, finite_number, value
from compare.engine.rungs import Rung
from compare.engine.user_models import UserModel

SELF_RTOL = 1e-6  # relative, for a model that gives no error estimate of its own
MAX_REFERENCE_BYTES = 1 << 20
DETERMINISM_WALL_S = 600.0  # s, the fresh process's budget beyond the model's own


def declares_accuracy(model) -> bool:
    """Whether the model declares either accuracy member (then self-convergence applies).

    Parameters
    ----------
    model : UserModel or object

    Returns
    -------
    bool
    """
    target = _target(model)
    return getattr(target, "accuracy", None) is not None or hasattr(target, "with_accuracy")


def rung_self_convergence(model, point: dict, rtol: float | None = None) -> Rung:
    """The output at `point` with the accuracy tightened tenfold (a model that declares
    `accuracy` and `with_accuracy`); what the model does wrong on the way is a failed rung.

    Parameters
    ----------
    model : UserModel
    point : dict
    rtol : float, optional
        The tolerance (`--tol self-convergence=`); default the run's own error estimate,
        else SELF_RTOL.

    Returns
    -------
    Rung
    """
    start = time.perf_counter()
    target = _target(model)
    accuracy = getattr(target, "accuracy", None)

    def failed(why: str) -> Rung:
        return Rung("self-convergence", math.nan, rtol or SELF_RTOL, False,
                    f"{model.name}: {why}", wall_s=time.perf_counter() - start)

    if not finite_number(accuracy) or accuracy <= 0:
        return failed(f"its accuracy is {accuracy!r:.40}, not a finite number > 0")
    if not callable(getattr(target, "with_accuracy", None)):
        return failed("it declares an accuracy but no with_accuracy(a) method")
    try:
        tighter = UserModel.wrap(target.with_accuracy(accuracy / 10), name=model.name)
    except Exception as exc:  # the model's fault: a raise, or not a model returned
        return failed(f"with_accuracy({accuracy / 10:g}) gave no model: "
                      f"{type(exc).__name__}: {exc}")
    base, fine = value(model, point), value(tighter, point)
    if not (base.ok and fine.ok):
        return failed(f"a run failed: {base.reason or fine.reason}")
    moved = abs(fine.output - base.output) / abs(fine.output) if fine.output \
        else abs(base.output)
    if rtol is not None:
        tolerance, source = rtol, "the tolerance set"
    elif base.error_estimate is not None:
        tolerance, source = base.error_estimate, "its own error estimate"
    else:
        tolerance, source = SELF_RTOL, "the ladder's rtol"
    return Rung("self-convergence", moved, tolerance, moved <= tolerance,
                f"{model.name}: accuracy {accuracy:g} -> {accuracy / 10:g} moves the output "
                f"by this much (relative), against {source}", wall_s=time.perf_counter() - start)


# The fresh process: the model's prints go to stderr and its exits are failures (the guard),
# and the result goes to the pipe whose descriptor is argv[3], which the model never sees.
DETERMINISM = """
import json, os, sys
fd = int(sys.argv[3])
from compare.engine.model_rungs import value
from compare.engine.user_models import UserModel
model = UserModel.load(sys.argv[1])
outcome = value(model, json.loads(sys.argv[2]), sys.argv[4] or None)
with os.fdopen(fd, "w") as channel:
    json.dump({"ok": outcome.ok, "output": repr(outcome.output), "reason": outcome.reason},
              channel)
"""


def _fresh_run(model, point: dict, output: str | None) -> tuple[dict | None, str]:
    """The model at `point` in a fresh interpreter: (its result, "") or (None, why not)."""
    # a fresh interpreter that finds modules where this one does (a script's directory, a
    # test folder), so that it imports the same model
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    read_end, write_end = os.pipe()
    try:
        proc = subprocess.Popen(
            [sys.executable, "-c", DETERMINISM, model.ref, json.dumps(point), str(write_end),
             output or ""], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            env=env, pass_fds=(write_end,))
    finally:
        os.close(write_end)
    with os.fdopen(read_end) as channel:
        try:
            _, err = proc.communicate(timeout=DETERMINISM_WALL_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            return None, f"the fresh process took longer than {DETERMINISM_WALL_S:g} s"
        text = channel.read()
    try:
        result = json.loads(text)
    except ValueError:
        last = (err.strip().splitlines() or ["no message"])[-1]
        return None, (f"the fresh process ended (exit code {proc.returncode}) without a "
                      f"result: {last}")
    return result, ""


def rung_determinism(model, point: dict, output: str | None = None) -> Rung:
    """The output at `point` here and in a fresh process, compared bit for bit (a model
    importable by MODULE:NAME: `model.ref`).

    Parameters
    ----------
    model : UserModel
    point : dict
    output : str, optional

    Returns
    -------
    Rung
    """
    start = time.perf_counter()
    here = value(model, point, output)
    there, problem = _fresh_run(model, point, output)
    if there is None:
        return Rung("determinism", math.nan, 0.0, False, problem, criterion="==",
                    wall_s=time.perf_counter() - start)
    same = here.ok and there.get("ok") is True and there.get("output") == repr(here.output)
    try:
        differ = 0.0 if same else abs(float(there["output"]) - here.output)
    except (TypeError, ValueError, KeyError):
        differ = math.nan
    where = describe(point, model.parameters)
    return Rung("determinism", differ, 0.0, same,
                f"{model.name} at {where}: {here.output!r} here"
                + ("" if here.ok else f" (failed: {here.reason})")
                + f", {there.get('output')} in a fresh process"
                + ("" if there.get("ok") else f" (failed: {there.get('reason')})"),
                criterion="==", wall_s=time.perf_counter() - start)


def read_reference(path: str, model, default_tolerance: float | None = None) -> list[dict]:
    """The reference points of a CSV: columns of the model's parameters (others stay
    nominal), `expected` and `tolerance` (absolute, on the output; a row without its own
    takes `default_tolerance`, `--tol reference=`); ValueError naming the file and line.

    Parameters
    ----------
    path : str
    model : UserModel or Truck
    default_tolerance : float, optional

    Returns
    -------
    list of dict
        point, expected, tolerance, line.
    """
    if not path:
        raise ValueError("reference file: give a file name (got an empty one)")
    try:
        text = read_text(path, MAX_REFERENCE_BYTES)
    except ValueError as exc:
        raise ValueError(f"reference file: {exc}") from None
    lines = list(csv.reader(text.splitlines()))
    header = [c.strip() for c in lines[0]] if lines else []
    repeated = [c for i, c in enumerate(header) if c in header[:i]]
    if repeated:
        raise ValueError(f"reference file {path!r}: column {repeated[0]!r} is given twice")
    needed = ("expected",) if default_tolerance is not None else ("expected", "tolerance")
    if len(lines) < 2 or any(c not in header for c in needed):
        raise ValueError(f"reference file {path!r}: needs a header with the columns "
                         f"{', '.join(needed)} and parameter names, and one row per point")
    unknown = [c for c in header if c not in ("expected", "tolerance")
               and c not in model.parameters]
    if unknown:
        raise ValueError(f"reference file {path!r}: column {unknown[0]!r} is not a parameter "
                         f"of model {model.name!r} ({', '.join(model.parameters)})")
    return [_reference_row(path, line, header, cells, model, default_tolerance)
            for line, cells in enumerate(lines[1:], start=2) if cells]


def _reference_row(path, line, header, cells, model, default_tolerance) -> dict:
    if len(cells) != len(header):
        raise ValueError(f"reference file {path!r}, line {line}: {len(cells)} cells for the "
                         f"header's {len(header)} columns")
    try:
        values = {k: float(v) for k, v in zip(header, cells) if v.strip() or k != "tolerance"}
    except ValueError:
        raise ValueError(f"reference file {path!r}, line {line}: every cell must be a "
                         "number") from None
    values.setdefault("tolerance", default_tolerance)
    if values["tolerance"] is None or not all(math.isfinite(v) for v in values.values()) \
            or values["tolerance"] < 0:
        raise ValueError(f"reference file {path!r}, line {line}: numbers must be finite "
                         "and the tolerance >= 0")
    point = {**model.parameters, **{k: v for k, v in values.items()
                                    if k not in ("expected", "tolerance")}}
    return {"point": point, "expected": values["expected"], "tolerance": values["tolerance"],
            "line": line}


def rung_reference(model, references: list[dict], output: str | None = None) -> Rung:
    """The model at each reference point against the expected value: the largest excess of
    |output - expected| over its tolerance (<= 0 passes).

    Parameters
    ----------
    model : UserModel or Truck
    references : list of dict
        `read_reference`'s rows.
    output : str, optional

    Returns
    -------
    Rung
    """
    start = time.perf_counter()
    worst, detail = -math.inf, ""
    for ref in references:
        outcome = value(model, ref["point"], output)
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
