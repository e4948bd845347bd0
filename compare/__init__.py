"""The engine: studies on either truck model, both, or a model of yours; their indices,
agreement and reports.

The Python API (see compare.api): simulate, verification_ladder, OAT, StudyResult; the
global methods Morris, Sobol and GlobalResult; Outcome for a model that reports its
own status (compare.models).
"""

from .api import (OAT, GlobalResult, Morris, Sobol, StudyResult, parameters, simulate,
                  verification_ladder)
from .models import Outcome

__all__ = ["OAT", "GlobalResult", "Morris", "Outcome", "Sobol", "StudyResult", "parameters",
           "simulate", "verification_ladder"]
