"""The reference model: the paper's hand-written ODE of the fire-truck half vehicle."""

from .simulate import Settings, simulate

__all__ = ["Settings", "simulate"]
