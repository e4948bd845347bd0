"""The road under the wheels: a profile z(s) over distance, driven at speed v.

The front wheel is at s = v t, the rear one on the same profile at s = v t - L, so
the wheelbase delay T_d = L / v follows from the geometry. The spec's road is the
sine z(s) = A sin(2 pi s / lambda); in time, u_f(t) = A sin(omega t) with
omega = 2 pi v / lambda and u_r(t) = u_f(t - T_d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .constants import REAR_ROAD
from .parameters import ParameterSet


@dataclass(frozen=True)
class SineRoad:
    """z(s) = A sin(2 pi s / lambda), the spec's road (section 4)."""

    A: float  # m
    wavelength: float  # m

    def elevation(self, s):
        return self.A * np.sin(2.0 * math.pi * np.asarray(s) / self.wavelength)

    def slope(self, s):
        """dz/ds."""
        k = 2.0 * math.pi / self.wavelength
        return self.A * k * np.cos(k * np.asarray(s))


@dataclass(frozen=True)
class Drive:
    """The truck driving over a road: what the two tires see as functions of time."""

    road: SineRoad
    speed: float  # m/s
    wheelbase: float  # m
    rear_road: str = "as-written"

    def __post_init__(self):
        if self.rear_road not in REAR_ROAD:
            raise ValueError(f"rear_road {self.rear_road!r} is not one of {', '.join(REAR_ROAD)}")

    @classmethod
    def of(cls, p: ParameterSet, rear_road: str = "as-written") -> "Drive":
        """The spec's sine road at the parameter set's A, lambda, v and wheelbase."""
        return cls(SineRoad(p.A, p["lambda"]), p.v_ms, p.L, rear_road)

    @property
    def omega(self) -> float:
        """Angular frequency of the sine road in time, 2 pi v / lambda (rad/s)."""
        return 2.0 * math.pi * self.speed / self.road.wavelength

    @property
    def delay(self) -> float:
        """T_d = L / v: the rear wheel reaches a point of the road this much later (s)."""
        return self.wheelbase / self.speed

    def front(self, t):
        """(u_f, u_f') at times t."""
        s = self.speed * np.asarray(t, dtype=float)
        return self.road.elevation(s), self.speed * self.road.slope(s)

    def rear(self, t):
        """(u_r, u_r') at times t; zero before T_d with rear_road = "zero-before-delay"."""
        t = np.asarray(t, dtype=float)
        s = self.speed * t - self.wheelbase
        u, du = self.road.elevation(s), self.speed * self.road.slope(s)
        if self.rear_road == "zero-before-delay":
            on = t >= self.delay
            u, du = np.where(on, u, 0.0), np.where(on, du, 0.0)
        return u, du
