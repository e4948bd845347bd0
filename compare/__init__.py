"""The engine: studies on either truck model or both, their indices, agreement and reports.

The Python API (see compare.api): simulate, verification_ladder, OAT, StudyResult.
"""

from .api import OAT, StudyResult, parameters, simulate, verification_ladder

__all__ = ["OAT", "StudyResult", "parameters", "simulate", "verification_ladder"]
