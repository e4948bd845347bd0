"""The registry: the names `analytic` and `mbs` resolve here, and only here, to model
objects (compare.engine.protocol), as a model of yours does to a `UserModel`.

A truck is `Truck("analytic" | "mbs", base, kinematics, options)`: its options,
kinematics and road are that object's settings. It answers what the engine asks of any
model (`parameters`, `outputs` with their units: every metric of
firetruck_core.metrics.METRICS, `nonnegative`, `thread_safe`, `max_wall_s`, `validate`,
`default_params`, `groups`, `record`, `accuracy` / `with_accuracy`, `evaluate`), so that
nothing outside this module (and the trucks' own studies, `compare/studies/`) asks
whether a model is a truck. The model packages provide `Settings`, a frozen dataclass,
and `simulate(params, settings) -> Response`; imports are lazy so that the analytic model
never loads Exudyn.

`resolve(spec, ...)` turns one model as given (a truck name, "MODULE:NAME", a model
object) into its model object; `resolve_all(specs, base, kinematics, options)` the models
of a study, with each truck taking its own options (an option belongs to the models whose
Settings have a field of that name: `rtol` is the analytic integrator's tolerance, the
MBS has none), and the study's base point. Models are resolved once, at the edge; the
rest of the engine receives the objects.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from firetruck_core.jsonio import jsonable
from firetruck_core.road import Drive
from firetruck_core.parameters import GROUPS, NAMES, SPEC_BY_NAME, ParameterSet, \
    as_parameter_set, nominal, validate_value

from compare.engine.trucks import (DISTRIBUTIONS, KINEMATICS, MODEL_DEFINING, MODELS,
                                   PACKAGE, SINE_ROAD_PARAMS, TRUCKS, _check_shared_options,
                                   _kinematics_of, _settings, make_settings, modes,
                                   given_options, option_names, own_options, simulate,
                                   truck_outputs_of)
from compare.engine.protocol import Model, Outcome, checked  # noqa: F401 (re-exported)
from compare.engine.protocol import evaluate, stored_estimate  # noqa: F401 (re-exported)
from compare.engine.user_models import UserModel
from compare.errors import ArgumentError, ModelError, RunFailed

__all__ = ["DISTRIBUTIONS", "KINEMATICS", "MODEL_CHOICES", "MODELS", "PACKAGE",
           "STUDY_ACCURACY", "TRUCKS", "Truck", "as_user_model", "make_settings",
           "given_options", "model_names", "modes", "resolve", "resolve_all",
           "simulate"]

# The names a study's models may be given by: each truck, or both.
MODEL_CHOICES = {**{m: (m,) for m in MODELS}, "both": MODELS}
# The relative RMS error a study run needs: an error e per RMS moves an SI by at most about
# 200 e, so 1e-5 moves it by 0.002, fifty times below the smallest set threshold (0.1).
STUDY_ACCURACY = 1e-5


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


# -- resolving models, once, at the edge -----------------------------------------------

def model_names(spec) -> tuple:
    """A study's models from 'analytic', 'mbs', 'both', 'MODULE:NAME', a comma-separated
    list of those ('analytic,mypkg.ode:model'; the first is the reference), or a sequence
    of names and model objects (one object alone is one model).

    Parameters
    ----------
    spec : str, model object or sequence
        The models as given.

    Returns
    -------
    tuple
        Truck names, "MODULE:NAME" strings and model objects, in order.

    Example
    -------
    >>> model_names("both,tests.m:f")
    ('analytic', 'mbs', 'tests.m:f')
    """
    if isinstance(spec, str):
        parts = [s.strip() for s in spec.split(",")]
        if len(parts) > 1:
            if not all(parts):
                raise ModelError(f"model {spec!r}: an empty name in the list")
            return tuple(m for part in parts for m in model_names(part))
        if spec in MODEL_CHOICES:
            return MODEL_CHOICES[spec]
        if ":" not in spec:
            raise ModelError(f"model {spec!r}: choose from {', '.join(MODEL_CHOICES)} or give "
                             "MODULE:NAME (or a comma-separated list of those)")
        return (spec,)
    if isinstance(spec, Sequence):
        return tuple(spec)
    return (spec,)


def registered(specs) -> bool:
    """Whether every model of `specs` is one this registry names (the trucks): they take a
    parameter set (a file of the 23 parameters), kinematics and Settings options.

    Parameters
    ----------
    specs : str, model object or sequence
        As `model_names` takes them.

    Returns
    -------
    bool
    """
    return all(isinstance(m, Truck) or (isinstance(m, str) and m in TRUCKS)
               for m in model_names(specs))


def outputs_of(spec) -> dict[str, str]:
    """The outputs the model `spec` declares (name -> unit; the first the default).

    Example
    -------
    >>> list(outputs_of("analytic"))[0]
    'rms'
    """
    return dict(resolve(spec).outputs)


def resolve(spec, base=None, kinematics: str | None = None, options: dict | None = None):
    """A model object from a truck name, "MODULE:NAME", or an object (a model, or a callable
    with `parameters`). `base`, `kinematics`, `options` are a truck's.

    Parameters
    ----------
    spec : str or object
    base, kinematics, options
        A truck's base point, kinematics and Settings options.

    Returns
    -------
    Truck or UserModel
    """
    if isinstance(spec, (Truck, UserModel)):
        return spec
    if isinstance(spec, str) and spec in TRUCKS:
        return Truck(spec, base, kinematics, given_options(options or {}))
    if isinstance(spec, str):
        if ":" not in spec:
            raise ModelError(f"unknown model {spec!r}; choose from {', '.join(MODELS)} "
                             "or give MODULE:NAME")
        return UserModel.load(spec)
    return UserModel.wrap(spec)


def as_user_model(model) -> UserModel:
    """Any model behind the user-model wrapper (a Truck is wrapped by its name)."""
    return model if isinstance(model, UserModel) else UserModel._of(model, model.name, None)


def with_study_accuracy(specs, options: dict) -> dict:
    """`options` with accuracy = STUDY_ACCURACY unless given, where every model is a truck
    that takes it (a study's default; a single run keeps the model's own)."""
    if options.get("accuracy") is None and all(
            isinstance(m, str) and m in TRUCKS and "accuracy" in option_names(m)
            for m in specs):
        return {**options, "accuracy": STUDY_ACCURACY}
    return options


def resolve_all(specs, base=None, kinematics: str | None = None,
                options: Mapping | None = None, study: bool = False) -> tuple[tuple, object]:
    """The models of a study as objects, and the study's base point.

    Parameters
    ----------
    specs : str, model object or sequence
        As `model_names` takes them.
    base : ParameterSet, mapping or None
        The trucks' base set (or changes over nominal); a model of yours' changes over its
        nominal values.
    kinematics : str, optional
        The trucks' kinematics (each truck takes it where it offers it).
    options : mapping, optional
        The trucks' Settings options (each truck its own; a road may be its text).
    study : bool
        A study's models: `accuracy` defaults to STUDY_ACCURACY.

    Returns
    -------
    (tuple, ParameterSet or dict)
        The model objects (distinct names, the reference first) and the base point.

    Example
    -------
    >>> objects, base = resolve_all("both")
    >>> [m.name for m in objects], base.name   # doctest: +SKIP
    (['analytic', 'mbs'], 'nominal')
    """
    specs = model_names(specs)
    if not specs:
        raise ModelError("a study needs one or more models")
    options = given_options(options or {})
    if study:
        options = with_study_accuracy(specs, options)
    named = [s for s in specs if isinstance(s, str) and s in TRUCKS]
    if len(named) == len(specs) or any(isinstance(s, Truck) for s in specs):
        return _trucks(specs, base, kinematics, options)
    users = [resolve(s) for s in specs]
    if not all(isinstance(u, UserModel) for u in users):
        raise ModelError(f"models {', '.join(str(getattr(u, 'name', u)) for u in users)}: a "
                         "model of yours shares a study only with models of the same "
                         "parameters, not with the trucks")
    _distinct(users)
    _same_parameters(users)
    if kinematics or options:
        given = ", ".join(["kinematics"] * bool(kinematics) + sorted(options))
        raise ModelError(f"model {users[0].name!r} takes no {given}: kinematics and model "
                         f"options are the trucks' ({', '.join(MODELS)})")
    return tuple(users), users[0].base_point(base)


def _distinct(objects) -> None:
    names = [o.name for o in objects]
    for n in names:
        if names.count(n) > 1:
            raise ModelError(f"model {n!r} is given twice; need distinct models")


def _same_parameters(users) -> None:
    parameters = users[0].parameters
    for u in users[1:]:
        lacks = [p for p in parameters if p not in u.parameters]
        extra = [p for p in u.parameters if p not in parameters]
        if lacks or extra:
            which = (f"model {u.name!r} lacks parameter {lacks[0]!r} of {users[0].name!r}"
                     if lacks else f"model {u.name!r} has parameter {extra[0]!r}, which "
                     f"{users[0].name!r} lacks")
            raise ModelError(f"{which}: the models of one study must have the same "
                             "parameters")


def _trucks(specs, base, kinematics, options) -> tuple[tuple, ParameterSet]:
    """The trucks of a study: those given by name take the study's base, kinematics (where
    they offer it) and their own options; a Truck object keeps its own."""
    given = [s for s in specs if isinstance(s, Truck)]
    others = [s for s in specs if not isinstance(s, (Truck, str))]
    if others or any(isinstance(s, str) and s not in TRUCKS for s in specs):
        raise ModelError(f"models {', '.join(str(getattr(s, 'name', s)) for s in specs)}: a "
                         "model of yours shares a study only with models of the same "
                         "parameters, not with the trucks")
    base = as_parameter_set(base) if base is not None or not given \
        else ParameterSet(given[0].parameters)
    for truck in given:
        if truck.parameters != base.to_dict():
            raise ModelError(f"model {truck.name!r} has another base parameter set than the "
                             "study's: give all trucks of a study the same base")
    names = [s.name if isinstance(s, Truck) else s for s in specs]
    if len(names) > 1:
        _check_shared_options(names, kinematics, options)
    objects = tuple(s if isinstance(s, Truck) else
                    Truck(s, base, _kinematics_of(s, kinematics, len(names)),
                          options if len(names) == 1 else own_options(s, options))
                    for s in specs)
    _distinct(objects)
    return objects, base
