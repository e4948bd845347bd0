"""The quarter car: its parameters, units, road and output, in one place.

Two masses on a line, vertical motion only, heights measured up from the unloaded
position (springs relaxed at zero)::

    sprung mass m_s        z_s
        |  suspension: spring k_s (exponent s) + damper c_s (exponent d)
    unsprung mass m_u      z_u
        |  tire: linear spring k_t
    road                   z(t) = A sin(2 pi v t / lambda)

The force laws (written out in each model, not shared: the ODE and the multibody model
implement them independently; only this table and the road are common)::

    D = z_s - z_u                                   suspension extension
    F_s = k_s sgn(D) |D|**s + c_s sgn(D') |D'|**d   suspension force, pushes the masses apart
    F_t = k_t (z_u - z(t))                          tire force (bilateral: never lifts off)

    m_s z_s'' = -F_s            (- m_s g with gravity)
    m_u z_u'' =  F_s - F_t      (- m_u g with gravity)

Output: the RMS of the sprung-mass acceleration z_s'' on a fixed sample grid.
Coefficients keep their SI numbers whatever the exponent (k_s in N/m**s, c_s in
N/(m/s)**d), as in the truck's model (docs/model.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

G = 9.81  # m/s^2, used only with the gravity option

# name: (nominal value, unit, meaning). A passenger car's front corner; the exponents
# above 1 (a progressive spring and damper) keep both laws' slopes finite at zero, so the
# explicit solvers have no stiff point (exponents below 1 make the slope infinite there).
PARAMETERS = {
    "m_s": (400.0, "kg", "sprung mass (a quarter of the body)"),
    "m_u": (45.0, "kg", "unsprung mass (wheel, hub, brake)"),
    "k_s": (40000.0, "N/m^s", "suspension spring coefficient"),
    "s": (1.2, "-", "suspension spring exponent"),
    "c_s": (2500.0, "N/(m/s)^d", "suspension damper coefficient"),
    "d": (1.3, "-", "suspension damper exponent"),
    "k_t": (200000.0, "N/m", "tire stiffness (linear)"),
    "A": (0.01, "m", "road amplitude"),
    "lambda": (10.0, "m", "road wavelength"),
    "v": (15.0, "m/s", "speed (54 km/h)"),
}

NOMINAL = {name: value for name, (value, _, _) in PARAMETERS.items()}
UNITS = {name: unit for name, (_, unit, _) in PARAMETERS.items()}
OUTPUT = "rms_a_s"
OUTPUT_UNIT = "m/s^2"

# The record: samples every DT from 0 to T_END inclusive (1001 samples).
T_END = 10.0  # s
DT = 0.01  # s

POSITIVE = ("m_s", "m_u", "k_t", "lambda", "s", "d")  # must be > 0
NON_NEGATIVE = ("k_s", "c_s", "A", "v")  # may be 0


def full_point(point: Mapping[str, float]) -> dict[str, float]:
    """The nominal parameters with `point`'s values put in, checked.

    Parameters
    ----------
    point : mapping
        Parameter name -> value; any subset of `NOMINAL`'s names (missing ones nominal).

    Returns
    -------
    dict
        All ten parameters as floats.

    Raises
    ------
    ValueError
        For an unknown name, a value that is not a finite number, or one out of its range.

    Example
    -------
    >>> full_point({"v": 20.0})["v"], full_point({})["m_s"]
    (20.0, 400.0)
    """
    unknown = set(point) - set(NOMINAL)
    if unknown:
        raise ValueError(f"unknown parameter(s) {sorted(unknown)}; the quarter car has "
                         f"{', '.join(NOMINAL)}")
    p = dict(NOMINAL)
    for name, value in point.items():
        x = float(value)
        if not math.isfinite(x):
            raise ValueError(f"parameter {name!r} = {value!r} is not a finite number")
        p[name] = x
    for name in POSITIVE:
        if not p[name] > 0.0:
            raise ValueError(f"parameter {name!r} = {p[name]!r} must be > 0")
    for name in NON_NEGATIVE:
        if not p[name] >= 0.0:
            raise ValueError(f"parameter {name!r} = {p[name]!r} must be >= 0")
    return p


def road_frequency(p: Mapping[str, float]) -> float:
    """The road's angular frequency omega = 2 pi v / lambda (rad/s).

    Parameters
    ----------
    p : mapping
        Parameters with "v" (m/s) and "lambda" (m).

    Returns
    -------
    float
        omega in rad/s.

    Example
    -------
    >>> round(road_frequency({"v": 10.0, "lambda": 10.0}), 6)
    6.283185
    """
    return 2.0 * math.pi * p["v"] / p["lambda"]


def road(t, p: Mapping[str, float]):
    """The road height under the tire, z(t) = A sin(2 pi v t / lambda) (m).

    Parameters
    ----------
    t : float or ndarray
        Time (s).
    p : mapping
        Parameters with "A" (m), "v" (m/s) and "lambda" (m).

    Returns
    -------
    float or ndarray
        z(t) in m.

    Example
    -------
    >>> float(road(0.25, {"A": 0.01, "v": 10.0, "lambda": 10.0}))  # a quarter period: the crest
    0.01
    """
    return p["A"] * np.sin(road_frequency(p) * t)


def output_grid(t_end: float = T_END, dt: float = DT) -> np.ndarray:
    """The sample times 0, dt, 2 dt, ..., t_end (s).

    Parameters
    ----------
    t_end : float
        End of the record (s), a whole number of `dt`.
    dt : float
        Sample interval (s).

    Returns
    -------
    ndarray
        round(t_end / dt) + 1 times.

    Example
    -------
    >>> output_grid(1.0, 0.25)
    array([0.  , 0.25, 0.5 , 0.75, 1.  ])
    """
    n = int(round(t_end / dt))
    if n < 1 or abs(n * dt - t_end) > 1e-9 * t_end:
        raise ValueError(f"t_end = {t_end!r} s is not a whole number of dt = {dt!r} s")
    return dt * np.arange(n + 1)


def rms(t: np.ndarray, a: np.ndarray, t_start: float = 0.0) -> float:
    """The root mean square of the samples a_i at times t_i >= t_start.

    RMS = sqrt(sum(a_i**2) / n) over those n samples (t_start 0: the whole record,
    start-up included).

    Parameters
    ----------
    t : ndarray
        Sample times (s).
    a : ndarray
        Samples (here the sprung-mass acceleration, m/s^2).
    t_start : float
        Samples before it are left out (s).

    Returns
    -------
    float
        The RMS.

    Example
    -------
    >>> rms(np.array([0.0, 1.0, 2.0]), np.array([5.0, 3.0, -4.0]), t_start=1.0)
    3.5355339059327378
    """
    keep = t >= t_start - 1e-9
    if not keep.any():
        raise ValueError(f"no samples at or after t_start = {t_start!r} s")
    return float(np.sqrt(np.mean(a[keep] ** 2)))


class ModelProtocol:
    """What both quarter-car models say of themselves, the engine's model protocol: the
    parameters with their nominal values and units, the output's name and unit, and the
    call that gives the output (the RMS of `response`). Each model writes its own
    `response`; the physics is not shared.
    """

    output = OUTPUT
    output_unit = OUTPUT_UNIT

    @property
    def parameters(self) -> dict[str, float]:
        """Parameter name -> nominal value (a fresh copy)."""
        return dict(NOMINAL)

    @property
    def units(self) -> dict[str, str]:
        """Parameter name -> unit (a fresh copy)."""
        return dict(UNITS)

    def __call__(self, point) -> float:
        """The RMS of z_s'' (m/s^2) from `rms_t_start` to `t_end`.

        Parameters
        ----------
        point : mapping
            Parameter name -> value (missing ones nominal).

        Returns
        -------
        float
            The RMS.

        Example
        -------
        >>> from quarter_car.ode import model
        >>> round(model({"v": 30.0}), 6)
        0.632743
        """
        t, a_s = self.response(point)
        return rms(t, a_s, self.rms_t_start)
