r"""The pendulum on a cart: its parameters, units, record and outputs, in one place.

A cart of mass M slides on a horizontal line (x, + right), held by a nonlinear
spring-damper to the ground; a rigid pendulum (mass m, centre of mass at distance l from
the pivot, inertia J about its centre of mass) swings on a pivot on the cart (phi, + counter-
clockwise, 0 hanging down)::

    ground |--/\/\/-[ cart M ]---> x            spring-damper  F = k x + k3 x**3 + c x'
                        o  pivot
                         \  phi
                          \
                           *  centre of mass m, J, at l from the pivot

The force law (written out in each model, not shared): the spring-damper pulls the cart
back with F = k x + k3 x**3 + c x' (a hardening cubic spring, a linear damper); gravity g
acts on the pendulum (the cart's weight only loads its rail). The equations of motion are
each model's own: the ODE writes Lagrange's equations in the minimal coordinates (x, phi);
the multibody model has two rigid bodies in redundant coordinates held by joints.

Start: at rest, the spring relaxed (x = 0), the pendulum at phi = phi0.

Outputs, on a fixed sample grid (0 to T_END every DT): the RMS of the cart position x
(the default), the RMS of the angle phi, and the angle at the end of the record.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

G = 9.81  # m/s^2, on the pendulum

# name: (nominal value, unit, meaning). A bench-top mechanism: a slender 1 m rod
# (J = m L^2 / 12 about its centre, l = L / 2) on a 2 kg cart; the cubic spring adds about
# 40 % to the linear one's force at the cart's largest excursion (|x| about 0.08 m).
PARAMETERS = {
    "M": (2.0, "kg", "cart mass"),
    "m": (1.0, "kg", "pendulum mass"),
    "l": (0.5, "m", "pivot to the pendulum's centre of mass"),
    "J": (1.0 / 12.0, "kg m^2", "pendulum inertia about its centre of mass"),
    "k": (200.0, "N/m", "spring stiffness (linear part)"),
    "k3": (5000.0, "N/m^3", "spring stiffness (cubic part)"),
    "c": (0.5, "N s/m", "damper coefficient"),
    "phi0": (0.5, "rad", "initial pendulum angle (from hanging down)"),
}

NOMINAL = {name: value for name, (value, _, _) in PARAMETERS.items()}
UNITS = {name: unit for name, (_, unit, _) in PARAMETERS.items()}
# output name -> unit; the first is the default (the plain call's float)
OUTPUTS = {"rms_x": "m", "rms_phi": "rad", "phi_end": "rad"}
OUTPUT = next(iter(OUTPUTS))

# The record: samples every DT from 0 to T_END inclusive (501 samples).
T_END = 5.0  # s
DT = 0.01  # s

POSITIVE = ("M", "m", "l", "J")  # must be > 0
NON_NEGATIVE = ("k", "k3", "c")  # may be 0 (k = k3 = 0: no spring; c = 0: no damping)


def full_point(point: Mapping[str, float]) -> dict[str, float]:
    """The nominal parameters with `point`'s values put in, checked.

    Parameters
    ----------
    point : mapping
        Parameter name -> value; any subset of `NOMINAL`'s names (missing ones nominal).

    Returns
    -------
    dict
        All eight parameters as floats.

    Raises
    ------
    ValueError
        For an unknown name, a value that is not a finite number, or one out of its range
        (M, m, l, J > 0; k, k3, c >= 0; |phi0| < pi).

    Example
    -------
    >>> full_point({"phi0": 0.1})["phi0"], full_point({})["M"]
    (0.1, 2.0)
    """
    unknown = set(point) - set(NOMINAL)
    if unknown:
        raise ValueError(f"unknown parameter(s) {sorted(unknown)}; the pendulum on a cart has "
                         f"{', '.join(NOMINAL)}")
    p = dict(NOMINAL)
    for name, value in point.items():
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"parameter {name!r} = {value!r} is not a finite number") from None
        if not math.isfinite(x):
            raise ValueError(f"parameter {name!r} = {value!r} is not a finite number")
        p[name] = x
    for name in POSITIVE:
        if not p[name] > 0.0:
            raise ValueError(f"parameter {name!r} = {p[name]!r} must be > 0")
    for name in NON_NEGATIVE:
        if not p[name] >= 0.0:
            raise ValueError(f"parameter {name!r} = {p[name]!r} must be >= 0")
    if not abs(p["phi0"]) < math.pi:
        raise ValueError(f"parameter 'phi0' = {p['phi0']!r} must be in (-pi, pi) rad")
    return p


def spring_force(x, v, p: Mapping[str, float]):
    """The spring-damper's force on the cart's coordinate, F = k x + k3 x**3 + c v (N).

    The one law both models are built on, here for the tests and the energy balance; each
    model writes it again in its own terms (the ODE as numpy, the MBS as an Exudyn symbolic
    user function).

    Parameters
    ----------
    x, v : float or ndarray
        Cart position (m) and velocity (m/s).
    p : mapping
        Parameters with k, k3, c.

    Returns
    -------
    float or ndarray
        F (N), pulling the cart back towards x = 0 (the cart feels -F).

    Example
    -------
    >>> spring_force(0.1, 0.0, {"k": 200.0, "k3": 5000.0, "c": 0.5})
    25.0
    """
    return p["k"] * x + p["k3"] * x ** 3 + p["c"] * v


def spring_energy(x, p: Mapping[str, float]):
    """The spring's potential energy k x**2 / 2 + k3 x**4 / 4 (J).

    Parameters
    ----------
    x : float or ndarray
        Cart position (m).
    p : mapping
        Parameters with k, k3.

    Returns
    -------
    float or ndarray
        The energy stored in the spring.

    Example
    -------
    >>> round(spring_energy(0.1, {"k": 200.0, "k3": 5000.0}), 12)
    1.125
    """
    return 0.5 * p["k"] * x ** 2 + 0.25 * p["k3"] * x ** 4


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

    Raises
    ------
    ValueError
        When t_end is not a whole number of dt.

    Example
    -------
    >>> output_grid(1.0, 0.25)
    array([0.  , 0.25, 0.5 , 0.75, 1.  ])
    """
    n = int(round(t_end / dt))
    if n < 1 or abs(n * dt - t_end) > 1e-9 * t_end:
        raise ValueError(f"t_end = {t_end!r} s is not a whole number of dt = {dt!r} s")
    return dt * np.arange(n + 1)


def steps_per_sample(h: float, dt: float, where: str) -> int:
    """The whole number of steps h in one sample interval dt (ValueError if it is not one).

    Parameters
    ----------
    h, dt : float
        Step and sample interval (s).
    where : str
        The integrator, for the message.

    Returns
    -------
    int
        dt / h.

    Example
    -------
    >>> steps_per_sample(2.5e-3, 0.01, "RK45")
    4
    """
    n = round(dt / h) if h > 0 else 0
    if n < 1 or abs(n * h - dt) > 1e-9 * dt:
        raise ValueError(f"{where}: step h = {h!r} s must divide the sample interval "
                         f"dt = {dt!r} s")
    return n


def outputs_of(t: np.ndarray, x: np.ndarray, phi: np.ndarray) -> dict[str, float]:
    """The named outputs of a record: RMS of x, RMS of phi, phi at the last sample.

    Parameters
    ----------
    t : ndarray
        Sample times (s).
    x, phi : ndarray
        Cart position (m) and pendulum angle (rad) at them.

    Returns
    -------
    dict
        `OUTPUTS`' names -> floats.

    Example
    -------
    >>> outputs_of(np.array([0.0, 1.0]), np.array([3.0, 4.0]), np.array([0.0, 0.5]))
    {'rms_x': 3.5355339059327378, 'rms_phi': 0.3535533905932738, 'phi_end': 0.5}
    """
    return {"rms_x": float(np.sqrt(np.mean(x ** 2))),
            "rms_phi": float(np.sqrt(np.mean(phi ** 2))),
            "phi_end": float(phi[-1])}


class ModelProtocol:
    """What both pendulum-cart models say of themselves, the engine's model protocol: the
    parameters with their nominal values and units, the outputs' names and units (the
    first the default), and the calls that give them from the model's own `motion`
    (t, x, phi on the output grid). Each model writes its own `motion`; the physics is not
    shared. A subclass is a dataclass with a fixed step `h` (s), which `refine` divides, and
    sets `formal_order`, its integrator's order of accuracy in h.

    Example
    -------
    >>> from pendulum_cart.ode import model
    >>> model.output, model.outputs["rms_phi"], model.parameters["phi0"]
    ('rms_x', 'rad', 0.5)
    """

    output = OUTPUT
    output_unit = OUTPUTS[OUTPUT]

    @property
    def parameters(self) -> dict[str, float]:
        """Parameter name -> nominal value (a fresh copy)."""
        return dict(NOMINAL)

    @property
    def units(self) -> dict[str, str]:
        """Parameter name -> unit (a fresh copy)."""
        return dict(UNITS)

    @property
    def outputs(self) -> dict[str, str]:
        """Output name -> unit, the default (`output`) first (a fresh copy)."""
        return dict(OUTPUTS)

    def outputs_at(self, point) -> dict[str, float]:
        """Every named output at `point`, from one run.

        Parameters
        ----------
        point : mapping
            Parameter name -> value (missing ones nominal).

        Returns
        -------
        dict
            `outputs`' names -> floats.

        Example
        -------
        >>> from pendulum_cart.ode import model
        >>> sorted(model.outputs_at({}))
        ['phi_end', 'rms_phi', 'rms_x']
        """
        return outputs_of(*self.motion(point))

    def __call__(self, point) -> dict[str, float]:
        """Every declared output at `point` (the model protocol's call for several outputs:
        a mapping of named floats, `outputs`' names; the first, rms_x, the default).

        Parameters
        ----------
        point : mapping
            Parameter name -> value (missing ones nominal).

        Returns
        -------
        dict
            rms_x (m), rms_phi (rad), phi_end (rad).

        Example
        -------
        >>> from pendulum_cart.ode import model
        >>> 0.0 < model({})["rms_x"] < 0.1
        True
        """
        return self.outputs_at(point)

    def response(self, point) -> tuple[np.ndarray, np.ndarray]:
        """The cart position x(t) on the output grid (the default output's series).

        Parameters
        ----------
        point : mapping
            Parameter name -> value (missing ones nominal).

        Returns
        -------
        (t, x) : tuple of ndarray
            Sample times (s) and x (m) at them.

        Example
        -------
        >>> from pendulum_cart.ode import model
        >>> t, x = model.response({})
        >>> t.size, float(x[0])
        (501, 0.0)
        """
        t, x, _ = self.motion(point)
        return t, x

    def refine(self, r: float):
        """This model with its step r times finer (h / r), for the order of accuracy.

        Parameters
        ----------
        r : float
            The refinement ratio (1, 2, 4, ...); h / r must divide the sample interval.

        Returns
        -------
        A new model object of the same class (this one is unchanged).

        Raises
        ------
        ValueError
            When r is not a finite number > 0.

        Example
        -------
        >>> from pendulum_cart.ode import model
        >>> model.refine(2).h == model.h / 2
        True
        """
        if isinstance(r, bool) or not isinstance(r, numbers.Real) or not math.isfinite(r) \
                or r <= 0:
            raise ValueError(f"refine: r = {r!r} must be a finite number > 0")
        return replace(self, h=self.h / float(r))
