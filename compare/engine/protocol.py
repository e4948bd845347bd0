"""The model protocol: what the engine knows of a model, whatever it computes.

A model is any object with

- `parameters`: a mapping parameter name -> nominal value (the point a study varies
  from), and
- a call `model(point)`: its output(s) at `point`, a dict of every parameter's value. It
  returns a float (its one output), a mapping of named floats (several outputs), an
  `Outcome`, or a `firetruck_core.Response`.

Optional members the engine reads where they exist (`Model`'s docstring lists them):
`name`, `units`, `outputs`, `accuracy` / `with_accuracy`, `evaluate`, `response`,
`max_wall_s`, `formal_order` / `refine`. The two trucks (`compare.engine.models.Truck`)
are models in exactly this sense; a model of yours is wrapped once, at the edge
(`compare.engine.user_models.UserModel`), into an object answering the same members.

`evaluate(model, point)` is the engine's one way to run a model: it never raises for a
run that fails, and never lets through a result that is not one (`checked`).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from firetruck_core.response import STATUSES, WITH_RESULT, Response

__all__ = ["DEFAULT_OUTPUT", "Model", "Outcome", "checked", "evaluate", "output_names"]

DEFAULT_OUTPUT = "output"  # the name of the one output of a model that declares none


@runtime_checkable
class Model(Protocol):
    """A model the engine can study: `parameters` and a call.

    Attributes
    ----------
    parameters : mapping
        Required: parameter name -> nominal value.
    __call__(point: dict)
        Required: a float, a mapping output name -> float, an `Outcome` or a
        `firetruck_core.Response`.

    Optional members, read where present:

    - ``name`` (str): its name in the results (default: its ``MODULE:NAME``);
    - ``units``: mapping parameter -> unit (for reports and figures);
    - ``outputs``: mapping output name -> unit, in order; the first is the default
      output (without it: one output, ``"output"``);
    - ``accuracy`` (float) and ``with_accuracy(a)`` (the same model at accuracy `a`);
    - ``evaluate(point) -> Outcome``: a run that reports its own status, error
      estimate, counts;
    - ``response(point)``: the output's time series (the verification ladder's series
      rung);
    - ``max_wall_s`` (float): the wall budget of one run, s;
    - ``formal_order`` (float) and ``refine(r)`` (the same model r times finer): the
      verification ladder's order rung.

    Example
    -------
    >>> class Square:
    ...     parameters = {"x": 2.0}
    ...     outputs = {"y": "m²"}
    ...     def __call__(self, point):
    ...         return {"y": point["x"] ** 2}
    >>> isinstance(Square(), Model)
    True
    """

    parameters: Mapping[str, float]

    def __call__(self, point: dict):
        ...


def output_names(outputs) -> tuple[str, ...]:
    """The names of a model's declared outputs (a mapping name -> unit), in order."""
    return tuple(outputs)


@dataclass(frozen=True)
class Outcome:
    """One run's result: its outputs (none when failed), and what the model says about it.

    Parameters
    ----------
    output : float or None
        The default output (the model's first; None when failed).
    status : {"ok", "uncertain", "failed"}
        "uncertain": a result whose accuracy check did not reach the accuracy asked for
        (it needs its `error_estimate`); "failed": no result (with its `reason`).
    reason : str
        Why it failed, or why it is uncertain.
    error_estimate : float, optional
        The default output's estimated relative error.
    steps, function_evaluations : int, optional
        Solver counts.
    values : mapping
        Every output by name (the default output among them); a model of one output
        may leave it empty.

    Example
    -------
    >>> Outcome(0.42, error_estimate=1e-7).ok, Outcome.failed("no convergence").ok
    (True, False)
    >>> Outcome.of_value({"angle": 0.1, "energy": 2.0}, ("angle", "energy")).output
    0.1
    """

    output: float | None
    status: str = "ok"  # "ok", "uncertain" or "failed"
    reason: str = ""
    error_estimate: float | None = None
    steps: int | None = None
    function_evaluations: int | None = None
    values: Mapping[str, float] = field(default_factory=dict, hash=False)

    @property
    def ok(self) -> bool:
        """Whether the run has a result (status "ok" or "uncertain")."""
        return self.status in WITH_RESULT

    @property
    def uncertain(self) -> bool:
        """Whether the result is uncertain (its accuracy check short of the accuracy)."""
        return self.status == "uncertain"

    @property
    def metrics(self) -> Mapping[str, float]:
        """The outputs by name (the name the trucks' metrics had before `values`)."""
        return self.values

    @classmethod
    def failed(cls, reason: str) -> "Outcome":
        """A failed run with its reason.

        Parameters
        ----------
        reason : str

        Returns
        -------
        Outcome
        """
        return cls(None, "failed", reason)

    @classmethod
    def of_response(cls, r, outputs=("rms",)) -> "Outcome":
        """A `firetruck_core.Response` as an outcome: its metrics named in `outputs` (the
        first the default output), status, reason, error estimate, counts.

        Parameters
        ----------
        r : firetruck_core.Response
        outputs : sequence of str
            The outputs to take from ``r.metrics`` (``"rms"`` is ``r.rms``).

        Returns
        -------
        Outcome
        """
        if not r.ok:
            return cls(None, r.status, r.reason, r.error_estimate, r.stats.steps,
                       r.stats.function_evaluations)
        # A model of yours returning a Response without naming its outputs: its RMS.
        values = {name: (r.rms if name == "rms" or (i == 0 and name not in r.metrics)
                         else r.metrics.get(name)) for i, name in enumerate(outputs)}
        return cls(values[outputs[0]], r.status, r.reason, r.error_estimate, r.stats.steps,
                   r.stats.function_evaluations, values)

    @classmethod
    def of_value(cls, value, outputs=(DEFAULT_OUTPUT,)) -> "Outcome":
        """What a model's call returned, as an outcome: a finite real number (its one
        output), a mapping of the declared `outputs` to finite numbers, an Outcome, or a
        Response; anything else is a failed outcome saying why.

        Parameters
        ----------
        value : object
            What the model's call returned.
        outputs : sequence of str
            The model's declared outputs (the first is the default).

        Returns
        -------
        Outcome
        """
        if isinstance(value, Outcome):
            return value
        if isinstance(value, Response):
            return cls.of_response(value, tuple(outputs))
        if isinstance(value, Mapping):
            return _of_mapping(value, tuple(outputs))
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return cls.failed(f"the model returned {type(value).__name__} {value!r:.60}, "
                              "not a number")
        if not math.isfinite(value):
            return cls.failed(f"the model returned {float(value)!r}, not a finite number")
        if len(outputs) > 1:
            return cls.failed(f"the model returned one number, and it declares "
                              f"{len(outputs)} outputs ({', '.join(outputs)}): return a "
                              "mapping of them")
        return cls(float(value), values={outputs[0]: float(value)})


def _of_mapping(value: Mapping, outputs: tuple[str, ...]) -> Outcome:
    missing = [o for o in outputs if o not in value]
    if missing:
        return Outcome.failed(f"the model returned no {missing[0]!r} (its outputs: "
                              f"{', '.join(outputs)})")
    extra = [k for k in value if k not in outputs]
    if extra:
        return Outcome.failed(f"the model returned {str(extra[0])!r:.40}, which is not one "
                              f"of its declared outputs ({', '.join(outputs)})")
    values = {}
    for name in outputs:
        x = value[name]
        if not _finite(x):
            return Outcome.failed(f"the model returned {name} = {x!r:.60}, not a finite "
                                  "number")
        values[name] = float(x)
    return Outcome(values[outputs[0]], values=values)


def evaluate(model, point: Mapping[str, float]) -> Outcome:
    """`model`'s outcome at `point` (its `evaluate` if it has one, else its call), checked
    (`checked`): whatever is not a valid result is a failed outcome saying why.

    Parameters
    ----------
    model : object
        A model of the engine (a truck, or a model of yours as `UserModel` wraps it).
    point : mapping
        Every parameter's value.

    Returns
    -------
    Outcome
    """
    outputs = tuple(getattr(model, "outputs", None) or (DEFAULT_OUTPUT,))
    if hasattr(model, "evaluate"):
        got = model.evaluate(dict(point))
        if not isinstance(got, (Outcome, Response)):
            return Outcome.failed(f"evaluate() returned {type(got).__name__} {got!r:.60}, "
                                  "not an Outcome")
    else:
        got = model(dict(point))
    return checked(Outcome.of_value(got, outputs), outputs,
                   getattr(model, "nonnegative", ()))


def stored_estimate(e) -> float | None:
    """A run's relative error estimate as the store keeps it and every surface shows it: a
    finite number >= 0, else None (none given, or -1.0, NaN, a string: no estimate).

    Parameters
    ----------
    e : object
        What the model gave as its error estimate.

    Returns
    -------
    float or None

    Example
    -------
    >>> stored_estimate(1e-7), stored_estimate(-1.0), stored_estimate(None)
    (1e-07, None, None)
    """
    try:
        e = None if e is None or isinstance(e, bool) else float(e)
    except (TypeError, ValueError):
        return None
    return e if e is not None and math.isfinite(e) and e >= 0 else None


def _finite(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x)


def _count(x) -> int | None:
    """A solver count as a whole number >= 0 (None if it is none)."""
    if isinstance(x, numbers.Integral) and not isinstance(x, bool) and x >= 0:
        return int(x)
    if _finite(x) and x >= 0 and float(x).is_integer():
        return int(x)
    return None


def checked(outcome, outputs=(DEFAULT_OUTPUT,), nonnegative=()) -> Outcome:
    """An outcome as the store can hold it: a status of STATUSES; a result (ok, uncertain)
    with every declared output a finite number (those in `nonnegative` >= 0); an uncertain
    one with its error estimate. Anything else becomes a failed outcome saying which.

    Parameters
    ----------
    outcome : Outcome or Response
        What the model gave.
    outputs : sequence of str
        Its declared outputs (the first the default).
    nonnegative : collection of str
        The outputs that are never negative (the trucks' all).

    Returns
    -------
    Outcome
    """
    outputs = tuple(outputs)
    if isinstance(outcome, Response):
        outcome = Outcome.of_response(outcome, outputs)
    if not isinstance(outcome, Outcome):
        return Outcome.failed(f"evaluate() returned {type(outcome).__name__} "
                              f"{outcome!r:.60}, not an Outcome")
    status = outcome.status
    if status not in STATUSES:
        return Outcome.failed(f"evaluate() returned status {status!r:.40}; expected one of "
                              f"{', '.join(STATUSES)}")
    counts = dict(steps=_count(outcome.steps),
                  function_evaluations=_count(outcome.function_evaluations))
    if status == "failed":
        reason = " ".join(str(outcome.reason).split()) or "the model reported a failure " \
                                                         "without a reason"
        return Outcome(None, "failed", reason, outcome.error_estimate, **counts)
    values = dict(outcome.values) if isinstance(outcome.values, Mapping) else {}
    values.setdefault(outputs[0], outcome.output)
    problem = _result_problem(outcome, values, outputs, frozenset(nonnegative))
    if problem:
        return Outcome(None, "failed", problem, None, **counts)
    values = {o: float(values[o]) for o in outputs}
    return Outcome(values[outputs[0]], status, str(outcome.reason), outcome.error_estimate,
                   values=values, **counts)


def _result_problem(outcome: Outcome, values: dict, outputs, nonnegative) -> str | None:
    """Why an ok or uncertain outcome is not a result the store can hold (None: it is)."""
    for o in outputs:
        y = values.get(o)
        if not _finite(y):
            what = "the output" if len(outputs) == 1 else f"the output {o}"
            return (f"the model returned status {outcome.status} with {what} "
                    f"{y!r:.60}, not a finite number")
        if o in nonnegative and y < 0:
            return f"the model returned a negative {o} {y!r}"
    e = outcome.error_estimate
    if outcome.status == "uncertain" and not (_finite(e) and e >= 0):
        return (f"the model returned status uncertain without an error estimate (got "
                f"{e!r:.40})")
    return None
