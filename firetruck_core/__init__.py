"""What both truck models and the engine share: parameters, road, grid, scenario, response,
metrics.

Depends on neither model nor on the engine.
"""

from .constants import G, KINEMATICS, REAR_ROAD
from .metrics import rms, rms_of
from .parameters import NAMES, ParameterSet, available_sets, named_set, nominal
from .response import STATE_NAMES, AccuracyCheck, OutputGrid, Response, SolverStats, failed
from .road import Drive, SineRoad
from .scenario import Scenario
from .statics import static_deflections, static_forces

__all__ = ["G", "KINEMATICS", "REAR_ROAD", "rms", "rms_of", "NAMES", "ParameterSet",
           "available_sets", "named_set", "nominal", "STATE_NAMES", "AccuracyCheck",
           "OutputGrid", "Response", "SolverStats", "failed", "Drive", "SineRoad", "Scenario", "static_deflections",
           "static_forces"]
