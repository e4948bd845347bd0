"""The small-amplitude limit in closed form: the two frequencies of the linearised mechanism.

About the rest state (x = 0, phi = 0, at rest) the equations of motion linearise to

    A q'' + K q = 0,   q = (x, phi),
    A = [[M + m, m l], [m l, J + m l**2]],   K = [[k, 0], [0, m g l]]

(no damping: c = 0; the cubic spring term k3 x**3 and the centrifugal term are of third
and second order and drop out). Its frequencies are the roots of det(K - omega**2 A) = 0,
a quadratic in omega**2:

    det(A) omega**4 - (A_11 m g l + A_22 k) omega**2 + k m g l = 0.

`frequencies_of` reads the frequencies off a record instead, by Prony's method (a linear
recurrence fitted to the samples), so a simulation can be checked against the formula.
"""

from __future__ import annotations

import math

import numpy as np

from .system import G, full_point


def matrices(point) -> tuple[np.ndarray, np.ndarray]:
    """The linearised mass and stiffness matrices (A, K) about the rest state.

    Parameters
    ----------
    point : mapping
        Parameter name -> value (missing ones nominal).

    Returns
    -------
    (A, K) : tuple of ndarray, shape (2, 2)
        In the coordinates (x, phi): A in kg, kg m, kg m^2; K in N/m and N m/rad.

    Example
    -------
    >>> A, K = matrices({})
    >>> A.tolist(), K.tolist()
    ([[3.0, 0.5], [0.5, 0.3333333333333333]], [[200.0, 0.0], [0.0, 4.905]])
    """
    p = full_point(point)
    M, m, l, J = p["M"], p["m"], p["l"], p["J"]
    A = np.array([[M + m, m * l], [m * l, J + m * l ** 2]])
    K = np.diag([p["k"], m * G * l])
    return A, K


def frequencies(point) -> tuple[float, float]:
    """The two angular frequencies (rad/s) of small oscillations, lower first.

    Parameters
    ----------
    point : mapping
        Parameter name -> value (missing ones nominal; c and k3 do not enter).

    Returns
    -------
    (omega_1, omega_2) : tuple of float

    Example
    -------
    >>> [round(w, 6) for w in frequencies({})]  # rad/s at the nominal point
    [3.716527, 9.731203]
    """
    A, K = matrices(point)
    a = float(np.linalg.det(A))
    b = A[0, 0] * K[1, 1] + A[1, 1] * K[0, 0]
    c = K[0, 0] * K[1, 1]
    root = math.sqrt(b * b - 4.0 * a * c)  # >= 0: A and K symmetric, A positive definite
    # the smaller root in the cancellation-free form 2c / (b + root)
    return math.sqrt(2.0 * c / (b + root)), math.sqrt((b + root) / (2.0 * a))


def frequencies_of(dt: float, *series: np.ndarray, n: int = 2) -> np.ndarray:
    """The `n` angular frequencies in undamped samples, by Prony's method.

    A sum of n undamped cosines obeys one linear recurrence of order 2 n, whose
    characteristic roots are exp(+-i omega_j dt); the recurrence is fitted to all the
    series at once by least squares and the frequencies read off its roots.

    Parameters
    ----------
    dt : float
        Sample interval (s).
    *series : ndarray
        Records of the same motion (e.g. x and phi), sampled every dt.
    n : int
        The number of frequencies.

    Returns
    -------
    ndarray, shape (n,)
        The frequencies in rad/s, lower first.

    Example
    -------
    >>> t = 0.01 * np.arange(500)
    >>> frequencies_of(0.01, np.cos(2.0 * t) + 0.3 * np.cos(7.0 * t)).round(9).tolist()
    [2.0, 7.0]
    """
    order = 2 * n
    rows, rhs = [], []
    for s in series:
        s = np.asarray(s, dtype=float) / np.max(np.abs(s))
        rows.append(np.column_stack([s[j:s.size - order + j] for j in range(order)]))
        rhs.append(-s[order:])
    coefficients = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    roots = np.roots(np.concatenate([[1.0], coefficients[::-1]]))
    upper = roots[np.imag(roots) > 0]  # one of each conjugate pair
    return np.sort(np.abs(np.angle(upper)) / dt)
