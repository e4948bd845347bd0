"""The engine: studies on either truck model or both, their indices, agreement and reports.

The Python API (see compare.api): simulate, verification_ladder, OAT, StudyResult.
Loaded on first use, so that `python -m compare` can install its signal handling
before the models (numba, Exudyn) are imported.
"""

__all__ = ["OAT", "StudyResult", "parameters", "simulate", "verification_ladder"]


def __getattr__(name):
    if name in __all__:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'compare' has no attribute {name!r}")
