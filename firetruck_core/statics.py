"""The truck at rest under gravity (the gravity option of both models)."""

from __future__ import annotations

import math

from .constants import G
from .parameters import ParameterSet


def static_forces(p: ParameterSet) -> tuple[float, float, float, float]:
    """Connector forces (F_sf, F_sr, F_tf, F_tr) that carry the weight at rest, level (all < 0).

    The body's weight splits over the axles by the lever rule; each tire also carries
    its axle. Negative = compression (spec: positive deflection = extension).
    """
    F_sf = -p.m * G * p.b / p.L
    F_sr = -p.m * G * p.a / p.L
    return F_sf, F_sr, F_sf - p.m_f * G, F_sr - p.m_r * G


def static_wheel_loads(p: ParameterSet) -> tuple[float, float]:
    """The static wheel loads (W_f, W_r) (N, > 0): what each axle's tire carries at rest.

    W_f = (m b / L + m_f) g, W_r = (m a / L + m_r) g: the body's weight split by the lever
    rule plus the axle's own weight; they sum to the truck's weight (m + m_f + m_r) g. The
    same with or without the gravity option (the weight the tires carry at rest is a
    property of the truck): with it, -W_f and -W_r are the tire forces at rest
    (`static_forces`).

    Parameters
    ----------
    p : ParameterSet

    Returns
    -------
    tuple of float

    Example
    -------
    >>> from firetruck_core import nominal
    >>> [round(w) for w in static_wheel_loads(nominal())]
    [13604, 67328]
    """
    _, _, F_tf, F_tr = static_forces(p)
    return -F_tf, -F_tr


def static_deflections(p: ParameterSet, linear_core: float = 0.0) -> tuple[float, float, float, float]:
    """Deflections (D_sf, D_sr, D_tf, D_tr) of the springs under `static_forces` (all < 0).

    Inverts spring(k, n, D) = k sgn(D) |D|**n; with a linear core of width delta
    (exponents below 1), a force that the core carries is inverted on its line.
    """

    def invert(F, k, n):
        D = math.copysign((abs(F) / k) ** (1.0 / n), F)
        if n < 1.0 and abs(D) < linear_core:
            D = F / (k * linear_core ** (n - 1.0))
        return D

    F_sf, F_sr, F_tf, F_tr = static_forces(p)
    return (invert(F_sf, p.k_fs, p.s_fs), invert(F_sr, p.k_rs, p.s_rs),
            invert(F_tf, p.k_ft, p.s_ft), invert(F_tr, p.k_rt, p.s_rt))
