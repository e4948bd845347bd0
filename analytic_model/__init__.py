"""The reference model: the paper's hand-written ODE of the fire-truck half vehicle."""

from .parameters import NAMES, ParameterSet, available_sets, named_set, nominal
from .response import OutputGrid, Response, SolverStats
from .simulate import Settings, simulate

__all__ = ["NAMES", "ParameterSet", "available_sets", "named_set", "nominal", "OutputGrid",
           "Response", "SolverStats", "Settings", "simulate"]
