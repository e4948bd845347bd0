"""The models a study runs: objects with a small protocol, whatever they compute.

A model has

- `name`: its name in the results table;
- `parameters`: a mapping parameter name -> nominal value (the point a study
  varies from);
- a call `model(point) -> float`: the output at `point`, a dict of parameter
  values (the engine always passes every parameter).

A model may also offer `evaluate(point) -> Outcome`, which reports what a bare
float cannot: a failed run with its reason, an error estimate, solver counts, a
result whose accuracy check fell short ("uncertain"). The engine uses it where it
exists (`evaluate` below); a model that raises, returns something that is not a
finite number, or an `evaluate` that returns anything but an Outcome with a finite
output, gives a failed run with the reason, never a number.

The two trucks are `Truck("analytic" | "mbs", ...)`, wrapping the model
packages (each provides `Settings`, a frozen dataclass, and `simulate(params,
settings) -> Response`; imports are lazy so that the analytic model never loads
Exudyn). `TRUCKS` is the one place their names live. Each truck owns its
settings: an option belongs to the models whose Settings have a field of that
name (`rtol` is the analytic integrator's tolerance, the MBS has none), and a
plan of several models hands each model only its own.

A user's model is `UserModel.load("MODULE:NAME")` (NAME in the importable
MODULE has `parameters` and is called with a dict of values, returning a float)
or `UserModel.wrap(obj)` for an object at hand. It travels to pool and Dask
workers as its "MODULE:NAME" string; they import it.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field

from firetruck_core import Scenario
from firetruck_core.constants import TRUCK_MODELS
from firetruck_core.parameters import ParameterSet, nominal, validate_value
from firetruck_core.response import STATUSES, WITH_RESULT, Response

from compare.store.tables import METRIC_COLUMNS

from firetruck_core.jsonio import jsonable

# name -> (package, the kinematics it offers (the first is its default), the distributions
# beyond the engine's whose versions its results depend on)
TRUCKS = {"analytic": ("analytic_model", TRUCK_MODELS["analytic"], ()),
          "mbs": ("mbs_model", TRUCK_MODELS["mbs"], ("exudyn",))}
MODELS = tuple(TRUCKS)
PACKAGE = {m: pkg for m, (pkg, _, _) in TRUCKS.items()}
KINEMATICS = {m: kin for m, (_, kin, _) in TRUCKS.items()}
DISTRIBUTIONS = {m: dists for m, (_, _, dists) in TRUCKS.items()}
# Options that say what is simulated (not how), the fields of the Scenario both trucks'
# Settings build on: in a plan of several models each must take them, or the models would
# answer different questions.
MODEL_DEFINING = tuple(f.name for f in dataclasses.fields(Scenario))


def package(model: str):
    if model not in PACKAGE:
        raise ValueError(f"unknown model {model!r}; choose from {', '.join(MODELS)}")
    return importlib.import_module(PACKAGE[model])


def _fields(model: str) -> frozenset[str]:
    return frozenset(f.name for f in dataclasses.fields(package(model).Settings))


def option_names(model: str) -> frozenset[str]:
    """The settings options `model` takes (its Settings' fields, kinematics aside)."""
    return _fields(model) - {"kinematics"}


def own_options(model: str, options: dict) -> dict:
    """The part of `options` that belongs to `model` (None values left out: defaults)."""
    names = option_names(model)
    return {k: v for k, v in options.items() if k in names and v is not None}


def options_from_python(options) -> dict:
    """Settings options as a Python caller gives them: a road may be its text ("sine",
    "iso8608:C", "csv:FILE"), read as the command line reads `--road`.

    Parameters
    ----------
    options : mapping
        Settings options.

    Returns
    -------
    dict
        The options, a road as a RoadSpec.

    Example
    -------
    >>> options_from_python({"road": "iso8608:C"})["road"].text()
    'iso8608:C'
    """
    from firetruck_core.road import parse_road

    options = dict(options)
    if isinstance(options.get("road"), str):
        options["road"] = parse_road(options["road"])
    return options


def make_settings(model: str, kinematics: str | None = None, **options):
    """The model's Settings with the given options (None values are left at their defaults).

    Strict: an option the model does not take is an error naming it.
    """
    allowed = KINEMATICS[model] if model in KINEMATICS else ()
    kinematics = kinematics or (allowed[0] if allowed else None)
    if kinematics not in allowed:
        raise ValueError(f"kinematics {kinematics!r} is not available for model {model!r}; "
                         f"allowed: {', '.join(allowed)}")
    pkg = package(model)
    options = {k: v for k, v in options.items() if v is not None}
    foreign = sorted(set(options) - option_names(model))
    if foreign:
        owners = {o: [m for m in MODELS if o in option_names(m)] for o in foreign}
        raise ValueError("; ".join(
            f"option {o!r} is not an option of model {model!r}"
            + (f" (it belongs to {', '.join(owners[o])})" if owners[o] else "")
            for o in foreign))
    if "kinematics" in _fields(model):  # a model with one kinematics has no such field
        options["kinematics"] = kinematics
    return pkg.Settings(**options)


def simulate(model: str, params, settings):
    """One run of truck `model` with its Settings (a firetruck_core.Response)."""
    return package(model).simulate(params, settings)


def modes(model: str, params, gravity: bool) -> dict:
    """The modes of truck `model` linearised at rest (its package's `modes` module).

    Parameters
    ----------
    model : {"analytic", "mbs"}
        The truck.
    params : ParameterSet
        The point.
    gravity : bool
        About the static equilibrium under gravity (True) or zero deflection (False: the
        linear limit, spring exponents 1).

    Returns
    -------
    dict
        frequencies_hz, damping_ratios, shapes (over x_m, phi, x_f, x_r), names,
        linearisation, and the model's own extras.

    Example
    -------
    >>> modes("analytic", None, True)["names"][0]   # doctest: +SKIP
    'body pitch'
    """
    package(model)  # a known model, or the one-line error
    return importlib.import_module(f"{PACKAGE[model]}.modes").modes(params, gravity=gravity)


@functools.lru_cache(maxsize=None)
def _settings(model: str, kinematics: str, options: tuple):
    """Once per process and model (a worker builds each truck's Settings once)."""
    return make_settings(model, kinematics, **dict(options))


# -- what one run gives ------------------------------------------------------------------

@dataclass(frozen=True)
class Outcome:
    """One run's result: the output (None when failed), and what the model says about it.

    A model of yours may return one from `evaluate(point)` (or from its call) to report
    what a bare float cannot: a failure with its reason, an error estimate, solver counts.

    Parameters
    ----------
    output : float or None
        The model's output (None when failed).
    status : {"ok", "uncertain", "failed"}
        "uncertain": a result whose accuracy check did not reach the accuracy asked for
        (it needs its `error_estimate`); "failed": no result (with its `reason`).
    reason : str
        Why it failed, or why it is uncertain.
    error_estimate : float, optional
        The output's estimated relative error.
    steps, function_evaluations : int, optional
        Solver counts.
    metrics : mapping
        A truck's metrics beside its RMS.

    Example
    -------
    >>> Outcome(0.42, error_estimate=1e-7).ok, Outcome.failed("no convergence").ok
    (True, False)
    """

    output: float | None
    status: str = "ok"  # "ok", "uncertain" or "failed"
    reason: str = ""
    error_estimate: float | None = None
    steps: int | None = None
    function_evaluations: int | None = None
    # A truck's metrics beside its RMS (firetruck_core.metrics.METRICS): the store records
    # them for the trucks only.
    metrics: Mapping[str, float] = field(default_factory=dict, hash=False)

    @property
    def ok(self) -> bool:
        """Whether the run has a result (status "ok" or "uncertain")."""
        return self.status in WITH_RESULT

    @property
    def uncertain(self) -> bool:
        """Whether the result is uncertain (its accuracy check short of the accuracy)."""
        return self.status == "uncertain"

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
    def of_response(cls, r) -> "Outcome":
        """A `firetruck_core.Response` (a model's labelled time series) as an outcome: its
        RMS, status, reason, error estimate, counts and metrics.

        Parameters
        ----------
        r : firetruck_core.Response

        Returns
        -------
        Outcome
        """
        return cls(r.rms if r.ok else None, r.status, r.reason, r.error_estimate,
                   r.stats.steps, r.stats.function_evaluations, dict(r.metrics) if r.ok else {})

    @classmethod
    def of_value(cls, value) -> "Outcome":
        """A bare model's return value: ok if it is a finite real number (a Response or an
        Outcome is taken as it is).

        Parameters
        ----------
        value : object
            What the model's call returned.

        Returns
        -------
        Outcome
        """
        if isinstance(value, Outcome):
            return value
        if isinstance(value, Response):
            return cls.of_response(value)
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return cls.failed(f"the model returned {type(value).__name__} {value!r:.60}, "
                              "not a number")
        if not math.isfinite(value):
            return cls.failed(f"the model returned {float(value)!r}, not a finite number")
        return cls(float(value))


def evaluate(model, point: Mapping[str, float]) -> Outcome:
    """`model`'s outcome at `point` (its `evaluate` if it has one, else its call), checked:
    whatever is not a valid result is a failed outcome saying why (`checked`)."""
    if hasattr(model, "evaluate"):
        return checked(model.evaluate(point), truck=isinstance(model, Truck))
    return Outcome.of_value(model(dict(point)))


def stored_estimate(e) -> float | None:
    """A run's relative error estimate as the store keeps it and every surface shows it: a
    finite number >= 0, else None (none given, or -1.0, NaN, a string: no estimate).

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


def checked(outcome, truck: bool = False) -> Outcome:
    """What an `evaluate` returned, as an Outcome the store can hold: anything else, a
    status other than STATUSES, a result whose output is not a finite number (a truck's:
    >= 0, with every metric finite and >= 0), or an uncertain one without an error
    estimate becomes a failed outcome whose reason says which."""
    if isinstance(outcome, Response):  # a model's labelled time series: its RMS and status
        outcome = Outcome.of_response(outcome)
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
    problem = _result_problem(outcome, truck)
    if problem:
        return Outcome(None, "failed", problem, None, **counts)
    metrics = {c: float(outcome.metrics[c]) for c in METRIC_COLUMNS} if truck else {}
    return Outcome(float(outcome.output), status, str(outcome.reason), outcome.error_estimate,
                   metrics=metrics, **counts)


def _result_problem(outcome: Outcome, truck: bool) -> str | None:
    """Why an ok or uncertain outcome is not a result the store can hold (None: it is)."""
    y = outcome.output
    if not _finite(y):
        return (f"the model returned status {outcome.status} with the output "
                f"{y!r:.60}, not a finite number")
    if truck and y < 0:
        return f"the model returned a negative RMS {y!r}"
    if truck:
        metrics = outcome.metrics if isinstance(outcome.metrics, Mapping) else {}
        for c in METRIC_COLUMNS:
            x = metrics.get(c)
            if not (_finite(x) and x >= 0):
                return f"the run's metric {c} is {x!r}, not a finite number >= 0"
    e = outcome.error_estimate
    if outcome.status == "uncertain" and not (_finite(e) and e >= 0):
        return (f"the model returned status uncertain without an error estimate (got "
                f"{e!r:.40})")
    return None


class RunFailed(RuntimeError):
    """A truck's run failed (called as a bare model, it has no number to return)."""


# -- the trucks --------------------------------------------------------------------------

@dataclass(frozen=True)
class Truck:
    """One of the two truck models with its base parameter set, kinematics and options.

    Small and picklable (a task carries it to the workers); the Settings are built once
    per process.

    Parameters
    ----------
    name : {"analytic", "mbs"}
        The truck.
    base : ParameterSet or mapping, optional
        Its base parameter set (nominal unless given): `parameters`.
    kinematics : str, optional
        "small-angle" or "exact" (the analytic model's); the model's default if None.
    options : mapping
        Fields of the model's Settings (``{"gravity": True}``).

    Example
    -------
    >>> truck = Truck("analytic", kinematics="exact", options={"gravity": True})
    >>> round(truck({"v": 40.0}), 3)   # doctest: +SKIP
    """

    name: str
    base: ParameterSet | Mapping[str, float] | tuple | None = None
    kinematics: str | None = None
    options: Mapping[str, object] | tuple = ()

    def __post_init__(self):
        if self.name not in TRUCKS:
            raise ValueError(f"unknown model {self.name!r}; choose from {', '.join(MODELS)} "
                             "or give MODULE:NAME")
        base = nominal() if self.base is None else self.base
        if not isinstance(base, ParameterSet):
            base = ParameterSet(dict(base))  # validated
        # Stored as tuples: a ParameterSet does not pickle, and a tuple hashes.
        object.__setattr__(self, "base", tuple(base.to_dict().items()))
        object.__setattr__(self, "kinematics", self.kinematics or KINEMATICS[self.name][0])
        options = dict(self.options)
        object.__setattr__(self, "options", tuple(sorted(
            (k, v) for k, v in options.items() if v is not None)))
        self.settings()  # bad kinematics or options fail here, naming them

    @property
    def parameters(self) -> dict[str, float]:
        """The base parameter set, name -> value."""
        return dict(self.base)

    def settings(self):
        """The model's Settings with this truck's kinematics and options.

        Returns
        -------
        analytic_model.Settings or mbs_model.Settings
        """
        return _settings(self.name, self.kinematics, self.options)

    def validate(self, name: str, value) -> float:
        """A parameter's value checked against its allowed range.

        Returns
        -------
        float
            `value`; ValueError naming the parameter and its range otherwise.
        """
        return validate_value(name, value)

    def simulate(self, point: Mapping[str, float] | None = None):
        """The full run at `point` (parameters not in it stay at the base value).

        Returns
        -------
        firetruck_core.Response
        """
        params = ParameterSet({**dict(self.base), **dict(point or {})})
        return simulate(self.name, params, self.settings())

    def evaluate(self, point: Mapping[str, float]) -> Outcome:
        """The run at `point` as an outcome (an uncertain run says why).

        Returns
        -------
        Outcome
        """
        r = self.simulate(point)
        outcome = Outcome.of_response(r)
        if r.uncertain and not r.reason:
            asked = getattr(self.settings(), "accuracy", None)
            outcome = dataclasses.replace(outcome, reason=(
                f"accuracy check not passed: error estimate {r.error_estimate!r}"
                + (f", accuracy asked for {asked!r}" if asked is not None else "")))
        return outcome

    @property
    def thread_safe(self) -> bool:
        """Whether two runs may go at once in threads of one process (the MBS re-parameterises
        one Exudyn system per process: no)."""
        return self.name != "mbs"

    def __call__(self, point: Mapping[str, float]) -> float:
        """The RMS of the body acceleration (an uncertain run's too: its value, whose error
        estimate is above the accuracy asked for); RunFailed (with the reason) if the run
        failed."""
        outcome = self.evaluate(point)
        if not outcome.ok:
            raise RunFailed(outcome.reason)
        return outcome.output

    def record(self) -> dict:
        """The settings in the provenance (what makes two runs the same run).

        Returns
        -------
        dict
        """
        s = self.settings()
        solver = s.solver_record() if hasattr(s, "solver_record") else jsonable(s)
        return jsonable({"kinematics": self.kinematics, **solver})

    @property
    def max_wall_s(self) -> float | None:
        return getattr(self.settings(), "max_wall_s", None)
