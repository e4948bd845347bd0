"""The models the tool can run, behind one interface: simulate(params, settings) -> Response.

The sweep engine and the CLI know nothing model-specific beyond this module:
each model package provides `Settings` (a frozen dataclass whose fields include
`gravity`, `rear_road`, `rms_t_start`, `grid`) and `simulate(params, settings)`.
Imports are lazy so that the analytic model never loads Exudyn.
"""

from __future__ import annotations

import importlib

MODELS = ("analytic", "mbs")
PACKAGE = {"analytic": "analytic_model", "mbs": "mbs_model"}
# Kinematics each model offers; the first is its default.
KINEMATICS = {"analytic": ("small-angle", "exact"), "mbs": ("exact",)}


def package(model: str):
    if model not in PACKAGE:
        raise ValueError(f"unknown model {model!r}; choose from {', '.join(MODELS)}")
    return importlib.import_module(PACKAGE[model])


def make_settings(model: str, kinematics: str | None = None, **options):
    """The model's Settings with the given options (None values are left at their defaults)."""
    allowed = KINEMATICS[model] if model in KINEMATICS else ()
    kinematics = kinematics or (allowed[0] if allowed else None)
    if kinematics not in allowed:
        raise ValueError(f"kinematics {kinematics!r} is not available for model {model!r}; "
                         f"allowed: {', '.join(allowed)}")
    pkg = package(model)
    options = {k: v for k, v in options.items() if v is not None}
    if model == "analytic":
        options["kinematics"] = kinematics
    try:
        return pkg.Settings(**options)
    except TypeError as exc:  # an option this model does not have
        raise ValueError(f"model {model!r}: {exc}") from None


def simulate(model: str, params, settings):
    return package(model).simulate(params, settings)
