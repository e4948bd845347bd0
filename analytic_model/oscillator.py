"""A one-degree-of-freedom power-law oscillator: the stiff integrator's test system.

    m x'' = -k sgn(x)|x|**s - c sgn(x')|x'|**d      state y = [x, x']

with the same force law (and linear core) as the truck's connectors. Its
special cases have closed-form truths the truck has not: with c = 0 the period
of the conservative oscillator (through the Beta function), with s = 1 and
d = 0 the Coulomb-friction decay of 2 F/k per half cycle.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .equations import power_law, power_law_slope

# Layout of the packed parameter vector.
O_K, O_S, O_C, O_D, O_M, O_CORE = range(6)


def pack(k: float, s: float, c: float, d: float, m: float = 1.0, core: float = 0.0) -> np.ndarray:
    return np.array([k, s, c, d, m, core], dtype=np.float64)


@njit(cache=True)
def rhs_into(t, y, q, dy):
    dy[0] = y[1]
    dy[1] = -(power_law(q[O_K], q[O_S], y[0], q[O_CORE])
              + power_law(q[O_C], q[O_D], y[1], q[O_CORE])) / q[O_M]


@njit(cache=True)
def jacobian_into(t, y, q, J):
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = -power_law_slope(q[O_K], q[O_S], y[0], q[O_CORE]) / q[O_M]
    J[1, 1] = -power_law_slope(q[O_C], q[O_D], y[1], q[O_CORE]) / q[O_M]

