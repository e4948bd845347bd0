"""The engine: studies on either truck model, both, or models of yours; their indices,
agreement and reports.

The Python API is `compare.api` (its names are here): `simulate`, `run_models`, `modes`,
`ladder` and `verification_ladder`; the studies `OAT`, `Morris`, `Sobol`, `FAST`, `Delta`,
`PAWN` and their results `StudyResult`, `GlobalResult` (`open_result`, `write_report`,
`compare_stores`); `Model` (the protocol every model follows, the trucks included: see
docs/models.md), `Truck` (a truck with options of its own) and `Outcome` (for a model that
reports its own status and several outputs). Loaded on first use, so that `python -m compare` can install
its signal handling before the models (numba, Exudyn) are imported.
"""

__version__ = "0.1.0"

__all__ = ["Delta", "FAST", "GlobalResult", "Ladder", "Model", "Morris", "OAT", "Outcome",
           "PAWN", "Sobol", "StudyResult", "Truck", "compare_stores", "ladder", "modes",
           "open_result", "parameters", "run_models", "simulate", "verification_ladder",
           "write_report"]


def __getattr__(name):
    if name in __all__:
        from compare import api

        return getattr(api, name)
    raise AttributeError(f"module 'compare' has no attribute {name!r}")
