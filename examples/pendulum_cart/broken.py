"""Deliberately wrong models: the slips a verification ladder must catch.

- `centrifugal_sign`: the ODE with the centrifugal term's sign flipped in the cart's
  equation, (M + m) x'' + m l cos(phi) phi'' = -m l sin(phi) phi'**2 - F: the commonest
  slip in deriving Lagrange's equations by hand (a sign lost in d/dt of cos(phi) phi').
- `inertia_about_pivot`: the MBS with the pendulum body given its inertia about the pivot,
  J + m l**2, where Exudyn's ObjectRigidBody2D wants it about the centre of mass (its
  reference point): the commonest slip in building a rigid body.

Each has the real model's parameters, outputs and settings, so it looks right from
outside; only its motion is off.

    >>> from pendulum_cart.broken import inertia_about_pivot
    >>> inertia_about_pivot.inertia({"J": 0.1, "m": 1.0, "l": 0.5})
    0.35
"""

from __future__ import annotations

import numpy as np

from .mbs import PendulumCartMBS
from .ode import PendulumCartODE
from .system import G


class CentrifugalSign(PendulumCartODE):
    """`PendulumCartODE` with the centrifugal term's sign flipped (a planted bug).

    Parameters
    ----------
    As `pendulum_cart.ode.PendulumCartODE` (h, t_end, dt).

    Example
    -------
    >>> from pendulum_cart.system import full_point
    >>> swinging = np.array([0.0, np.pi / 2, 0.0, 1.0])  # horizontal, at 1 rad/s
    >>> round(float(CentrifugalSign().accelerations(swinging, full_point({}))[0]), 6)
    -0.166667

    (the real model: +0.166667, the cart thrown outward).
    """

    def accelerations(self, y, p):
        """(x'', phi'') from the equations with the wrong sign.

        Parameters
        ----------
        y : ndarray
            The state (x, phi, x', phi').
        p : dict
            All parameters.

        Returns
        -------
        (ddx, ddphi) : tuple

        Example
        -------
        See the class.
        """
        x, phi, dx, dphi = y
        M, m, l, J = p["M"], p["m"], p["l"], p["J"]
        a11, a22, a12 = M + m, J + m * l ** 2, m * l * np.cos(phi)
        b1 = -m * l * np.sin(phi) * dphi ** 2 - (p["k"] * x + p["k3"] * x ** 3 + p["c"] * dx)
        b2 = -m * G * l * np.sin(phi)
        det = a11 * a22 - a12 ** 2
        return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det


class InertiaAboutPivot(PendulumCartMBS):
    """`PendulumCartMBS` with the pendulum's inertia about the pivot (a planted bug).

    Parameters
    ----------
    As `pendulum_cart.mbs.PendulumCartMBS` (h, t_end, dt, formulation, spectral_radius).

    Example
    -------
    >>> InertiaAboutPivot().inertia({"J": 0.1, "m": 1.0, "l": 0.5})
    0.35
    """

    def inertia(self, p: dict) -> float:
        """J + m l**2: the inertia about the pivot, given where Exudyn wants the one about
        the centre of mass.

        Parameters
        ----------
        p : dict
            All parameters.

        Returns
        -------
        float
            kg m^2 (wrong).

        Example
        -------
        See the class.
        """
        return p["J"] + p["m"] * p["l"] ** 2


centrifugal_sign = CentrifugalSign()
inertia_about_pivot = InertiaAboutPivot()
