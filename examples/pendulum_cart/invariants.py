"""What the true motion keeps: the energy (without damping) and the joints.

Written from the physics, not from either model's equations: the energy is T + V of the
bodies, the joints' residuals are where the pivot and the rail put the bodies. A model
whose equations of motion are wrong (a sign, an inertia) loses or gains energy; a DAE
solver shows here how far its solution has drifted off the joints.

Energy, zero at rest hanging down with the spring relaxed:

    E = T + m g l (1 - cos phi) + k x**2 / 2 + k3 x**4 / 4

with T in minimal coordinates (the ODE's state) or summed over the bodies' redundant
coordinates (the multibody record: each body's m v**2 / 2 + J omega**2 / 2, the
pendulum's height from its centre of mass).
"""

from __future__ import annotations

import numpy as np

from .system import G, full_point, spring_energy


def energy_minimal(y: np.ndarray, point) -> np.ndarray:
    """The energy of states y = (x, phi, x', phi') in minimal coordinates (J).

    Parameters
    ----------
    y : ndarray, shape (4,) or (4, n)
        The ODE's states.
    point : mapping
        Parameter name -> value (missing ones nominal).

    Returns
    -------
    ndarray
        E at each state.

    Example
    -------
    >>> round(float(energy_minimal(np.array([0.0, 0.5, 0.0, 0.0]), {})), 6)  # m g l (1 - cos 0.5)
    0.600458
    """
    p = full_point(point)
    x, phi, dx, dphi = y
    M, m, l, J = p["M"], p["m"], p["l"], p["J"]
    # the centre of mass moves at (x' + l cos(phi) phi', l sin(phi) phi')
    T = (0.5 * M * dx ** 2 + 0.5 * m * ((dx + l * np.cos(phi) * dphi) ** 2
                                        + (l * np.sin(phi) * dphi) ** 2)
         + 0.5 * J * dphi ** 2)
    return T + m * G * l * (1.0 - np.cos(phi)) + spring_energy(x, p)


def energy_redundant(record, point, cart_inertia: float) -> np.ndarray:
    """The energy of a multibody record, body by body (J).

    Parameters
    ----------
    record : pendulum_cart.mbs.Record
        The bodies' coordinates and velocities (cart: x, y, theta; pendulum: centre of mass
        x, y, and phi).
    point : mapping
        Parameter name -> value (missing ones nominal).
    cart_inertia : float
        The cart body's inertia (kg m^2; its rotation should stay 0).

    Returns
    -------
    ndarray
        E at each sample.

    Example
    -------
    >>> from pendulum_cart.mbs import CART_INERTIA, model
    >>> E = energy_redundant(model.record({"c": 0.0}), {"c": 0.0}, CART_INERTIA)
    >>> bool(abs(E[-1] / E[0] - 1.0) < 1e-5)  # undamped: conserved, to the step's error
    True
    """
    p = full_point(point)
    vc, vp = record.cart_t, record.pendulum_t
    T = (0.5 * p["M"] * (vc[:, 0] ** 2 + vc[:, 1] ** 2) + 0.5 * cart_inertia * vc[:, 2] ** 2
         + 0.5 * p["m"] * (vp[:, 0] ** 2 + vp[:, 1] ** 2) + 0.5 * p["J"] * vp[:, 2] ** 2)
    height = record.pendulum[:, 1] + p["l"]  # of the centre of mass above its lowest point
    return T + p["m"] * G * height + spring_energy(record.cart[:, 0], p)


def pivot_offsets(record, l: float) -> tuple[np.ndarray, np.ndarray]:
    """At each sample: how far the pendulum's pivot point is from the cart (m), and how
    far apart their velocities are (m/s).

    Parameters
    ----------
    record : pendulum_cart.mbs.Record
        The bodies' coordinates and velocities.
    l : float
        Pivot to the pendulum's centre of mass (m).

    Returns
    -------
    (position, velocity) : tuple of ndarray, shape (n,)
        |pivot - cart| and |pivot' - cart'|.

    Example
    -------
    >>> from pendulum_cart.mbs import model
    >>> position, velocity = pivot_offsets(model.record({}), l=0.5)
    >>> position.shape, bool(position.max() < 1e-6)  # index 2: the pivot drifts, slightly
    ((501,), True)
    """
    c, ct, q, qt = record.cart, record.cart_t, record.pendulum, record.pendulum_t
    phi, dphi = q[:, 2], qt[:, 2]
    # the pivot is at (0, l) in the pendulum's frame: centre of mass + l (-sin phi, cos phi)
    pivot = np.column_stack([q[:, 0] - l * np.sin(phi), q[:, 1] + l * np.cos(phi)])
    pivot_t = np.column_stack([qt[:, 0] - l * np.cos(phi) * dphi,
                               qt[:, 1] - l * np.sin(phi) * dphi])
    return np.hypot(*(pivot - c[:, :2]).T), np.hypot(*(pivot_t - ct[:, :2]).T)


def joint_residuals(record, l: float) -> dict[str, float]:
    """How far a multibody record is off its joints, the largest over the record.

    Parameters
    ----------
    record : pendulum_cart.mbs.Record
        The bodies' coordinates and velocities.
    l : float
        Pivot to the pendulum's centre of mass (m).

    Returns
    -------
    dict
        "pivot" (m): distance between the pendulum's pivot point and the cart;
        "pivot_t" (m/s): difference of their velocities; "rail" (m, rad): the cart's
        height and rotation; "rail_t" (m/s, rad/s): their rates.

    Example
    -------
    >>> from pendulum_cart.mbs import model
    >>> joint_residuals(model.record({}), l=0.5)["rail"]  # a linear joint: exact
    0.0
    """
    position, velocity = pivot_offsets(record, l)
    return {"pivot": float(np.max(position)), "pivot_t": float(np.max(velocity)),
            "rail": float(np.max(np.abs(record.cart[:, 1:]))),
            "rail_t": float(np.max(np.abs(record.cart_t[:, 1:])))}
