"""The engine: studies on either truck model, both, or a model of yours; their indices,
agreement and reports.

The Python API (see compare.api): simulate, verification_ladder, OAT, StudyResult; the
global methods Morris, Sobol and GlobalResult; Outcome for a model that reports its own
status (compare.models). Loaded on first use, so that `python -m compare` can install
its signal handling before the models (numba, Exudyn) are imported.
"""

__all__ = ["OAT", "GlobalResult", "Morris", "Outcome", "Sobol", "StudyResult", "parameters",
           "simulate", "verification_ladder"]


def __getattr__(name):
    if name == "Outcome":
        from .models import Outcome

        return Outcome
    if name in __all__:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'compare' has no attribute {name!r}")
