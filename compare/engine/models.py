"""The registry: the names `analytic` and `mbs` resolve here, and only here, to model
objects (compare.engine.protocol), as a model of yours does to a `UserModel`.

A truck is `Truck("analytic" | "mbs", base, kinematics, options)` (compare.engine.trucks,
part of the registry): its options,
kinematics and road are that object's settings. It answers what the engine asks of any
model (`parameters`, `outputs` with their units: every metric of
firetruck_core.metrics.METRICS, `nonnegative`, `thread_safe`, `max_wall_s`, `validate`,
`default_params`, `groups`, `record`, `accuracy` / `with_accuracy`, `evaluate`), so that
nothing outside the registry (and the trucks' own studies, `compare/studies/`) asks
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

from collections.abc import Mapping, Sequence

from firetruck_core.parameters import ParameterSet, as_parameter_set

from compare.engine.trucks import (DISTRIBUTIONS, KINEMATICS, MODELS, PACKAGE, TRUCKS, Truck,
                                   _check_shared_options, _kinematics_of, make_settings,
                                   modes, given_options, option_names, own_options,
                                   simulate)
from compare.engine.protocol import Model, Outcome, checked  # noqa: F401 (re-exported)
from compare.engine.protocol import evaluate, stored_estimate  # noqa: F401 (re-exported)
from compare.engine.user_models import UserModel
from compare.errors import ModelError, RunFailed  # noqa: F401 (RunFailed re-exported)

__all__ = ["DISTRIBUTIONS", "KINEMATICS", "MODEL_CHOICES", "MODELS", "PACKAGE",
           "STUDY_ACCURACY", "TRUCKS", "Truck", "as_user_model", "make_settings",
           "given_options", "model_names", "modes", "resolve", "resolve_all",
           "simulate"]

# The names a study's models may be given by: each truck, or both.
MODEL_CHOICES = {**{m: (m,) for m in MODELS}, "both": MODELS}
# The relative RMS error a study run needs: an error e per RMS moves an SI by at most about
# 200 e, so 1e-5 moves it by 0.002, fifty times below the smallest set threshold (0.1).
STUDY_ACCURACY = 1e-5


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


def parameter_mismatch(first, other) -> str | None:
    """How `other`'s parameters differ from `first`'s, in words (None: the same names).

    Parameters
    ----------
    first, other : model objects

    Returns
    -------
    str or None
    """
    lacks = [p for p in first.parameters if p not in other.parameters]
    extra = [p for p in other.parameters if p not in first.parameters]
    if lacks:
        return f"model {other.name!r} lacks parameter {lacks[0]!r} of {first.name!r}"
    if extra:
        return f"model {other.name!r} has parameter {extra[0]!r}, which {first.name!r} lacks"
    return None


def _same_parameters(users) -> None:
    for u in users[1:]:
        which = parameter_mismatch(users[0], u)
        if which:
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
