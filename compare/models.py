"""The models the tool can run, behind one interface: simulate(params, settings) -> Response.

The sweep engine and the CLI know nothing model-specific beyond this module:
each model package provides `Settings` (a frozen dataclass whose fields include
`gravity`, `rear_road`, `rms_t_start`, `grid`) and `simulate(params, settings)`.
Imports are lazy so that the analytic model never loads Exudyn.

Each model owns its settings: an option belongs to the models whose Settings
have a field of that name (`rtol` is the analytic integrator's tolerance, the
MBS has none), and a plan of several models hands each model only its own.
"""

from __future__ import annotations

import dataclasses
import importlib

MODELS = ("analytic", "mbs")
# Options that say what is simulated (not how): in a plan of several models each must
# take them, or the models would answer different questions.
MODEL_DEFINING = ("gravity", "rear_road", "road", "rms_t_start", "grid")
PACKAGE = {"analytic": "analytic_model", "mbs": "mbs_model"}
# Kinematics each model offers; the first is its default.
KINEMATICS = {"analytic": ("small-angle", "exact"), "mbs": ("exact",)}


def package(model: str):
    if model not in PACKAGE:
        raise ValueError(f"unknown model {model!r}; choose from {', '.join(MODELS)}")
    return importlib.import_module(PACKAGE[model])


def option_names(model: str) -> frozenset[str]:
    """The settings options `model` takes (its Settings' fields, kinematics aside)."""
    return frozenset(f.name for f in dataclasses.fields(package(model).Settings)) - {"kinematics"}


def own_options(model: str, options: dict) -> dict:
    """The part of `options` that belongs to `model` (None values left out: defaults)."""
    names = option_names(model)
    return {k: v for k, v in options.items() if k in names and v is not None}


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
    if model == "analytic":
        options["kinematics"] = kinematics
    return pkg.Settings(**options)


def simulate(model: str, params, settings):
    return package(model).simulate(params, settings)
