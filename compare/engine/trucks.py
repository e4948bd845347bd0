"""What reaches the trucks' packages (`analytic_model`, `mbs_model`: each provides
`Settings`, a frozen dataclass, and `simulate(params, settings) -> Response`; imported
lazily, so that the analytic model never loads Exudyn): their names, kinematics, options,
Settings, runs and modes.

Part of the registry (compare.engine.models, whose `Truck` model objects use these): with
the trucks' own studies (`compare/studies/`), the only code that names the trucks.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib

from firetruck_core import Scenario
from firetruck_core import outputs as truck_outputs
from firetruck_core.constants import TRUCK_MODELS
from firetruck_core.metrics import METRICS

from compare.errors import ModelError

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
