"""What reaches the trucks' packages (`analytic_model`, `mbs_model`: each provides
`Settings`, a frozen dataclass, and `simulate(params, settings) -> Response`; imported
lazily, so that the analytic model never loads Exudyn): their names, kinematics, options,
Settings, runs and modes.

Part of the registry (compare.engine.models resolves the names to the `Truck` model objects
defined here): with the trucks' own studies (`compare/studies/`), the only code that names
the trucks.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
from collections.abc import Mapping
from dataclasses import dataclass

from firetruck_core import Scenario
from firetruck_core import outputs as truck_outputs
from firetruck_core.constants import TRUCK_MODELS
from firetruck_core.jsonio import jsonable
from firetruck_core.metrics import METRICS
from firetruck_core.parameters import GROUPS, NAMES, SPEC_BY_NAME, ParameterSet, \
    as_parameter_set, nominal, validate_value
from firetruck_core.road import Drive

from compare.engine.protocol import Outcome
from compare.errors import ArgumentError, ModelError, RunFailed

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
SINE_ROAD_PARAMS = ("A", "lambda")  # parameters of the sine road, meaningless on any other


def truck_outputs_of() -> dict[str, str]:
    """The trucks' outputs: every metric of METRICS, name -> unit (firetruck_core.outputs;
    a metric without its line there has no unit, "", which tests/test_protocol.py
    refuses)."""
    return {m: truck_outputs.OUTPUTS.get(m, ("", ""))[0] for m in METRICS}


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
    """The part of `options` (given_options') that belongs to `model`."""
    names = option_names(model)
    return {k: v for k, v in options.items() if k in names}


def given_options(options) -> dict:
    """Settings options as a caller gives them (the command line's, a Python caller's) made
    clean: the one place an option not given (None) is left out, for the model's default,
    and a road given as its text ("sine", "iso8608:C", "csv:FILE") is read as `--road`
    reads it. The registry applies it where models are resolved (`models.resolve`,
    `models.resolve_all`); everything after receives clean options.

    Parameters
    ----------
    options : mapping
        Settings options, None for one not given.

    Returns
    -------
    dict
        The options given, a road as a RoadSpec.

    Example
    -------
    >>> given_options({"road": "iso8608:C", "accuracy": None})["road"].text()
    'iso8608:C'
    """
    from firetruck_core.road import parse_road

    options = {k: v for k, v in dict(options).items() if v is not None}
    if isinstance(options.get("road"), str):
        options["road"] = parse_road(options["road"])
    return options


def make_settings(model: str, kinematics: str | None = None, **options):
    """The model's Settings with the given options (clean, as `given_options` makes them;
    a `Truck` is the one path from an option as given to the Settings).

    Strict: an option the model does not take is an error naming it.
    """
    allowed = KINEMATICS[model] if model in KINEMATICS else ()
    kinematics = kinematics or (allowed[0] if allowed else None)
    if kinematics not in allowed:
        raise ValueError(f"kinematics {kinematics!r} is not available for model {model!r}; "
                         f"allowed: {', '.join(allowed)}")
    pkg = package(model)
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


# -- the trucks --------------------------------------------------------------------------


def _kinematics_of(model: str, kinematics: str | None, n_models: int) -> str:
    """The study's kinematics where the truck offers it (always, for a one-model study: the
    truck's own error names it), else the truck's default."""
    offered = KINEMATICS[model]
    if kinematics and (kinematics in offered or n_models == 1):
        return kinematics
    return offered[0]


def _check_shared_options(names, kinematics, options) -> None:
    """An option goes to the trucks it belongs to; one that belongs to none of the study's,
    or that changes what is simulated and one of them lacks, is an error."""
    for option in options:
        takers = [m for m in names if option in option_names(m)]
        if not takers:
            raise ModelError(f"option {option!r} is not an option of any model of the plan "
                             f"({', '.join(names)})")
        if option in MODEL_DEFINING and len(takers) < len(names):
            raise ModelError(f"option {option!r} changes what is simulated, and model "
                             f"{', '.join(m for m in names if m not in takers)} does not "
                             "offer it")
    if kinematics and not any(kinematics in KINEMATICS[m] for m in names):
        raise ModelError(f"kinematics {kinematics!r} is not available for any model of the "
                         f"plan ({', '.join(names)})")


# -- the truck as a model object ------------------------------------------------------

@dataclass(frozen=True)
class Truck:
    """One of the two truck models with its base parameter set, kinematics and options: a
    model of the protocol (compare.engine.protocol.Model) whose outputs are every metric of
    firetruck_core.metrics.METRICS.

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
    >>> list(truck.outputs)[:2]
    ['rms', 'rms_wk']
    """

    name: str
    base: ParameterSet | Mapping[str, float] | tuple | None = None
    kinematics: str | None = None
    options: Mapping[str, object] | tuple = ()

    def __post_init__(self):
        if self.name not in TRUCKS:
            raise ModelError(f"unknown model {self.name!r}; choose from {', '.join(MODELS)} "
                             "or give MODULE:NAME")
        base = nominal() if self.base is None else self.base
        if not isinstance(base, ParameterSet):
            base = ParameterSet(dict(base))  # validated
        # Normalised once here (a frozen dataclass's own fields, set before first use):
        # stored as tuples, since a ParameterSet does not pickle, and a tuple hashes.
        object.__setattr__(self, "base", tuple(base.to_dict().items()))
        object.__setattr__(self, "kinematics", self.kinematics or KINEMATICS[self.name][0])
        # The options arrive clean (given_options, where the registry resolves a model):
        # an option left as None would be a Settings field set to nothing.
        options = dict(self.options)
        unset = [k for k, v in options.items() if v is None]
        if unset:
            raise ModelError(f"option {unset[0]!r} of model {self.name!r} is None: leave it "
                             "out for the model's default (compare.engine.models.resolve "
                             "does)")
        object.__setattr__(self, "options", tuple(sorted(options.items())))
        self.settings()  # bad kinematics or options fail here, naming them

    # -- what the engine asks of every model ----------------------------------------------

    @property
    def parameters(self) -> dict[str, float]:
        """The base parameter set, name -> value."""
        return dict(self.base)

    @property
    def outputs(self) -> dict[str, str]:
        """Every metric of METRICS, name -> unit; the first (the spec's RMS) is the
        default."""
        return truck_outputs_of()

    @property
    def nonnegative(self) -> tuple[str, ...]:
        """The outputs that are never negative: all of a truck's."""
        return tuple(self.outputs)

    @property
    def units(self) -> dict[str, str]:
        """The parameters' units (the spec's)."""
        return {n: SPEC_BY_NAME[n].unit for n in NAMES}

    @property
    def thread_safe(self) -> bool:
        """Whether two runs may go at once in threads of one process (the MBS re-parameterises
        one Exudyn system per process: no)."""
        return self.name != "mbs"

    @property
    def max_wall_s(self) -> float | None:
        return getattr(self.settings(), "max_wall_s", None)

    # The truck's solver stops itself at its max_wall_s (the engine sets no alarm).
    stops_itself = True

    @property
    def distributions(self) -> tuple[str, ...]:
        """The distributions beyond the engine's whose versions its results depend on."""
        return DISTRIBUTIONS[self.name]

    @property
    def groups(self) -> dict[str, tuple[str, ...]]:
        """The trucks' natural groups of parameters (`gsa --groups truck`)."""
        return dict(GROUPS)

    @property
    def accuracy(self) -> float | None:
        """The accuracy it runs at (its Settings')."""
        return getattr(self.settings(), "accuracy", None)

    def with_accuracy(self, accuracy: float) -> "Truck":
        """The same truck at `accuracy`.

        Returns
        -------
        Truck
        """
        return Truck(self.name, self.base, self.kinematics,
                     {**dict(self.options), "accuracy": accuracy})

    def default_params(self) -> tuple[str, ...]:
        """The parameters a study varies unless told.

        Returns
        -------
        tuple of str
            All 23 in Table 2 order; without A and lambda on a road that is not the sine
            (they mean nothing there).
        """
        road = self.settings().road if hasattr(self.settings(), "road") else None
        if road is None or road.uses_sine_parameters:
            return NAMES
        return tuple(n for n in NAMES if n not in SINE_ROAD_PARAMS)

    def check_params(self, params) -> None:
        """Check the parameters a study varies against this truck's settings.

        Returns
        -------
        None
            ArgumentError (params) for one that means nothing here (A and lambda on a road
            that is not the sine).
        """
        road = getattr(self.settings(), "road", None)
        if road is not None and not road.uses_sine_parameters:
            for name in SINE_ROAD_PARAMS:
                if name in params:
                    raise ArgumentError("params", f"parameter {name!r} belongs to the sine "
                                                  f"road and means nothing on road "
                                                  f"{road.text()!r}; leave it out")

    def check_points(self, points) -> None:
        """Check, before any run, that this truck's road covers a run at each point.

        A road profile (a CSV file, an ISO 8608 profile) shorter than a run drives (its
        speed and wheelbase) would fail every such run, so the study is refused at once.

        Parameters
        ----------
        points : iterable of (str, mapping)
            (run id, parameter values) of the runs to come.

        Returns
        -------
        None
            ArgumentError (road) naming the first run that needs more road.
        """
        settings = self.settings()
        if settings.road.uses_sine_parameters:  # the sine is defined everywhere
            return
        seen = set()
        for run_id, point in points:
            p = ParameterSet({**dict(self.base), **dict(point)})
            key = (p.v, p.a, p.b)
            if key in seen:
                continue
            seen.add(key)
            try:
                Drive.of(p, settings.rear_road, settings.road.road(p)).check_covers(
                    settings.grid.t_end)
            except ValueError as exc:
                raise ArgumentError("road", f"{settings.road.text()}: {exc}; the first run "
                                            f"that needs more is {self.name} {run_id}") from None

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

    def parameter_set_record(self, base) -> dict:
        """The store's record of the base point.

        Returns
        -------
        dict
            The set's name, citation and values.
        """
        base = as_parameter_set(base if base is not None else dict(self.base))
        return {"name": base.name, "citation": base.citation, "values": base.to_dict()}

    def simulate(self, point: Mapping[str, float] | None = None):
        """The full run at `point` (parameters not in it stay at the base value).

        Returns
        -------
        firetruck_core.Response
        """
        params = ParameterSet({**dict(self.base), **dict(point or {})})
        return simulate(self.name, params, self.settings())

    def response(self, point: Mapping[str, float] | None = None):
        """The run's labelled time series at `point`.

        Returns
        -------
        firetruck_core.Response
        """
        return self.simulate(point)

    def evaluate(self, point: Mapping[str, float]) -> Outcome:
        """The run at `point` as an outcome: every output, an uncertain run saying why.

        Returns
        -------
        Outcome
        """
        r = self.simulate(point)
        outcome = Outcome.of_response(r, tuple(self.outputs))
        if r.uncertain and not r.reason:
            asked = self.accuracy
            outcome = dataclasses.replace(outcome, reason=(
                f"accuracy check not passed: error estimate {r.error_estimate!r}"
                + (f", accuracy asked for {asked!r}" if asked is not None else "")))
        return outcome

    def __call__(self, point: Mapping[str, float]) -> dict[str, float]:
        """Every output at `point` (an uncertain run's too: its values, whose error
        estimate is above the accuracy asked for); RunFailed (with the reason) if the run
        failed."""
        outcome = self.evaluate(point)
        if not outcome.ok:
            raise RunFailed(outcome.reason)
        return dict(outcome.values)

    def record(self) -> dict:
        """The settings in the provenance (what makes two runs the same run), and what the
        store reads of the model: `truck_parameters`, its parameter set is the trucks' 23
        (the store validates it so, and the paper applies to it).

        Returns
        -------
        dict
        """
        s = self.settings()
        solver = s.solver_record() if hasattr(s, "solver_record") else jsonable(s)
        return jsonable({"kinematics": self.kinematics, **solver, "truck_parameters": True})
