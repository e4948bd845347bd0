"""The engine: studies on either truck model, both, or a model of yours; their indices,
agreement and reports.

The Python API (see compare.api): simulate, verification_ladder, OAT, StudyResult; the
global methods Morris, Sobol, FAST, Delta, PAWN and GlobalResult (open_result reads
either kind of store); from compare.models, Truck (a truck with
options of its own) and Outcome (for a model that reports its own status). Loaded on first use, so that `python -m compare` can install
its signal handling before the models (numba, Exudyn) are imported.
"""

__all__ = ["OAT", "Delta", "FAST", "GlobalResult", "Morris", "Outcome", "PAWN", "Sobol",
           "StudyResult", "Truck", "open_result", "parameters", "simulate",
           "verification_ladder"]


def __getattr__(name):
    if name in ("Outcome", "Truck"):
        from compare.engine import models

        return getattr(models, name)
    if name in __all__:
        from compare import api

        return getattr(api, name)
    raise AttributeError(f"module 'compare' has no attribute {name!r}")
