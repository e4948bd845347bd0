"""The fire truck as an Exudyn multibody system: same interface and Response as analytic_model."""

from .simulate import KINEMATICS, REFERENCE, Settings, simulate, truck

__all__ = ["KINEMATICS", "REFERENCE", "Settings", "simulate", "truck"]
