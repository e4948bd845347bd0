"""The compiled equations' formulas against independent truths (high-precision arithmetic)."""

import mpmath
import numpy as np
import pytest

from analytic_model import equations
from firetruck_core import nominal

EPS = np.finfo(float).eps


@pytest.mark.parametrize("changes", [{}, {"v": 100.0, "lambda": 0.2}, {"v": 0.5, "lambda": 40.0},
                                     {"v": 97.0, "lambda": 13.3}])
def test_sine_road_rear_by_the_angle_difference_identity(changes):
    # Truth: A sin(omega (t - T_d)) and A omega cos(omega (t - T_d)) in 40 digits from the same
    # float64 A, omega, T_d, t. Both the identity and the direct sin/cos start from the
    # rounded phases omega t and omega T_d, so the error bound is round-off of the largest
    # phase: 1e-15 relative to it (about 4 eps).
    p = nominal().replace(changes)
    q = equations.pack(p)
    A, w, T_d = q[equations.P_AMP], q[equations.P_OMEGA], q[equations.P_TD]
    mpmath.mp.dps = 40
    worst = 0.0
    for t in np.random.default_rng(1).uniform(0.0, 200.0, 2000):
        u_f, du_f, u_r, du_r = equations.road(t, q)
        phase = mpmath.mpf(w) * (mpmath.mpf(t) - mpmath.mpf(T_d))
        scale = max(1.0, w * t, w * T_d)
        err_u = abs(u_r - A * mpmath.sin(phase)) / (A * scale)
        err_du = abs(du_r - A * w * mpmath.cos(phase)) / (A * w * scale)
        worst = max(worst, float(err_u), float(err_du))
    assert worst <= 1e-15, worst


def test_rear_road_is_zero_before_the_delay_when_asked():
    q = equations.pack(nominal(), rear_road="zero-before-delay")
    T_d = q[equations.P_TD]
    assert equations.road(0.5 * T_d, q)[2:] == (0.0, 0.0)
    assert equations.road(1.5 * T_d, q)[2] != 0.0
