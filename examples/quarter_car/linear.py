"""The linear limit (s = d = 1) in closed form: the steady state on the sine road.

With both exponents 1 the quarter car is the linear system

    M x'' + C x' + K x = (0, k_t z(t)),   x = (z_s, z_u),  z(t) = A sin(omega t)

    M = [[m_s, 0], [0, m_u]]
    C = [[c_s, -c_s], [-c_s, c_s]]
    K = [[k_s, -k_s], [-k_s, k_s + k_t]]

and its steady state is x(t) = Im(X e^{i omega t}) with the complex amplitudes

    (K - omega**2 M + i omega C) X = (0, k_t A)     (a 2x2 complex solve).

The sprung-mass acceleration is a_s(t) = Im(-omega**2 X_s e^{i omega t}), its RMS
omega**2 |X_s| / sqrt(2). Gravity only shifts a linear system's equilibrium, so the
steady-state acceleration is the same with it or without.
"""

from __future__ import annotations

import math

import numpy as np

from .system import full_point, road_frequency

LINEAR = {"s": 1.0, "d": 1.0}  # the exponents of the linear limit


def amplitudes(point) -> np.ndarray:
    """The complex amplitudes X = (X_s, X_u) (m) of the steady state on the sine road.

    Parameters
    ----------
    point : mapping
        Parameter name -> value (missing ones nominal); must hold s = d = 1.

    Returns
    -------
    ndarray of complex, shape (2,)
        z_s(t) = Im(X_s e^{i omega t}), z_u(t) = Im(X_u e^{i omega t}).

    Raises
    ------
    ValueError
        When s or d is not 1 (the closed form is the linear limit only).

    Example
    -------
    >>> np.round(abs(amplitudes(LINEAR)), 6)  # |X_s|, |X_u| at the nominal point, m
    array([0.024305, 0.012556])
    """
    p = full_point(point)
    if p["s"] != 1.0 or p["d"] != 1.0:
        raise ValueError(f"the closed form is the linear limit s = d = 1; got s = {p['s']!r}, "
                         f"d = {p['d']!r}")
    w = road_frequency(p)
    M = np.diag([p["m_s"], p["m_u"]])
    C = p["c_s"] * np.array([[1.0, -1.0], [-1.0, 1.0]])
    K = np.array([[p["k_s"], -p["k_s"]], [-p["k_s"], p["k_s"] + p["k_t"]]])
    F = np.array([0.0, p["k_t"] * p["A"]])
    return np.linalg.solve(K - w ** 2 * M + 1j * w * C, F)


def steady_acceleration(point, t) -> np.ndarray:
    """The steady-state sprung-mass acceleration a_s(t) = Im(-omega**2 X_s e^{i omega t}).

    Parameters
    ----------
    point : mapping
        Parameter name -> value (missing ones nominal); must hold s = d = 1.
    t : float or ndarray
        Time (s).

    Returns
    -------
    ndarray
        a_s (m/s^2) at t.

    Example
    -------
    >>> a = steady_acceleration(LINEAR, np.linspace(0.0, 1.0, 5))
    >>> a.shape
    (5,)
    """
    w = road_frequency(full_point(point))
    X_s = amplitudes(point)[0]
    return np.imag(-w ** 2 * X_s * np.exp(1j * w * np.asarray(t, dtype=float)))


def steady_rms(point) -> float:
    """The RMS of the steady-state sprung-mass acceleration, omega**2 |X_s| / sqrt(2) (m/s^2).

    The RMS over whole periods (or an infinitely long record); a finite record of
    samples differs from it by the leftover part-period: for those compare with
    ``system.rms(t, steady_acceleration(point, t), t_start)``.

    Parameters
    ----------
    point : mapping
        Parameter name -> value (missing ones nominal); must hold s = d = 1.

    Returns
    -------
    float
        The RMS.

    Example
    -------
    >>> round(steady_rms(LINEAR), 6)  # the nominal point with s = d = 1, m/s^2
    1.526574
    """
    w = road_frequency(full_point(point))
    return float(w ** 2 * abs(amplitudes(point)[0]) / math.sqrt(2.0))
