"""The pendulum on a cart in minimal coordinates: Lagrange's equations, integrated with scipy.

Generalised coordinates q = (x, phi): the cart's position and the pendulum's angle. The
pendulum's centre of mass is at (x + l sin phi, -l cos phi), so

    T = (M + m) x'**2 / 2 + m l cos(phi) x' phi' + (J + m l**2) phi'**2 / 2
    V = -m g l cos(phi) + k x**2 / 2 + k3 x**4 / 4,   damping: the force -c x' on x

and Lagrange's equations d/dt dT/dq' - dT/dq + dV/dq = Q give

    (M + m) x''     + m l cos(phi) phi'' = m l sin(phi) phi'**2 - (k x + k3 x**3 + c x')
    m l cos(phi) x'' + (J + m l**2) phi'' = -m g l sin(phi)

(the first right-hand term is the centrifugal force of the swinging pendulum on the cart),
solved for (x'', phi'') as a 2x2 linear system at every evaluation. State
y = (x, phi, x', phi'), from rest at x = 0, phi = phi0.

Integrator: scipy's RK45 (Dormand-Prince 5(4), stepping with the fifth-order formula) at a
fixed step h: `first_step = max_step = h` and tolerances so loose that the error control
accepts every step. A fixed step gives the model a discretisation to refine (`refine(r)`:
h / r) and a formal order of accuracy, 5; an adaptive step would give neither. h divides
the sample interval, so the samples (read from RK45's dense output) fall on step ends.

The module-level `model` is the protocol object: ``model(point)`` gives its three outputs by name
(the RMS of x in m first).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import solve_ivp

from .system import DT, G, T_END, ModelProtocol, full_point, output_grid, steps_per_sample

LOOSE = 1e10  # RK45's rtol and atol: no step is ever rejected, so every step is h


class SolveFailed(RuntimeError):
    """The integration failed or gave a non-finite state (the message says why)."""


def fixed_step_rk45(f, y0, t_eval: np.ndarray, h: float):
    """scipy's RK45 at the fixed step h from t_eval[0] to t_eval[-1], sampled at t_eval.

    Every step is h (the last may be a sliver of rounding): the first step is h, no step is
    longer, and the tolerances `LOOSE` accept every step, so the error control never
    shortens one.

    Parameters
    ----------
    f : callable
        f(t, y) -> dy/dt.
    y0 : ndarray
        The state at t_eval[0].
    t_eval : ndarray
        The sample times (s).
    h : float
        The step (s).

    Returns
    -------
    scipy.integrate.OdeResult
        As `scipy.integrate.solve_ivp` returns it.

    Example
    -------
    >>> sol = fixed_step_rk45(lambda t, y: -y, np.array([1.0]), np.array([0.0, 1.0]), 0.125)
    >>> sol.nfev  # 8 steps of 6 stages, and the first evaluation
    49
    """
    return solve_ivp(f, (t_eval[0], t_eval[-1]), y0, method="RK45", t_eval=t_eval,
                     first_step=h, max_step=h, rtol=LOOSE, atol=LOOSE)


def accelerations(x, phi, dx, dphi, p):
    """(x'', phi'') from Lagrange's equations (scalars or arrays alike).

    Parameters
    ----------
    x, phi, dx, dphi : float or ndarray
        Cart position (m), pendulum angle (rad) and their rates.
    p : dict
        All parameters (`system.full_point`).

    Returns
    -------
    (ddx, ddphi) : tuple
        The cart's acceleration (m/s^2) and the pendulum's angular acceleration (rad/s^2).

    Example
    -------
    >>> from pendulum_cart.system import full_point
    >>> p = full_point({})
    >>> ddx, ddphi = accelerations(0.0, 0.0, 0.0, 0.0, p)  # at rest, hanging: equilibrium
    >>> bool(ddx == 0.0 and ddphi == 0.0)
    True
    """
    M, m, l, J = p["M"], p["m"], p["l"], p["J"]
    a11, a22 = M + m, J + m * l ** 2
    a12 = m * l * np.cos(phi)
    b1 = m * l * np.sin(phi) * dphi ** 2 - (p["k"] * x + p["k3"] * x ** 3 + p["c"] * dx)
    b2 = -m * G * l * np.sin(phi)
    det = a11 * a22 - a12 ** 2  # > 0: the mass matrix is positive definite (J > 0)
    return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det


@dataclass(frozen=True)
class PendulumCartODE(ModelProtocol):
    """The pendulum on a cart as Lagrange's equations behind the model protocol.

    Parameters
    ----------
    h : float
        RK45's fixed step (s), a divisor of dt (default: one step per sample); the model's
        `accuracy`, and what `refine(r)` divides by r.
    t_end, dt : float
        The record: samples every dt from 0 to t_end (s).

    Attributes
    ----------
    formal_order : float
        5, the order of RK45's fifth-order formula at a fixed step.

    Example
    -------
    >>> from pendulum_cart.ode import model
    >>> round(model({})["rms_x"], 5)  # the RMS of the cart position at the nominal point, m
    0.01856
    """

    h: float = 1e-2
    t_end: float = T_END
    dt: float = DT

    formal_order = 5.0

    @property
    def accuracy(self) -> float:
        """The accuracy setting: RK45's fixed step h (s)."""
        return self.h

    def with_accuracy(self, accuracy: float) -> "PendulumCartODE":
        """This model with step h = `accuracy` (s), a divisor of the sample interval.

        Parameters
        ----------
        accuracy : float
            The new step (s).

        Returns
        -------
        PendulumCartODE
            A new model object (this one is unchanged).

        Example
        -------
        >>> model.with_accuracy(1e-3).h
        0.001
        """
        return replace(self, h=float(accuracy))

    def accelerations(self, y, p):
        """(x'', phi'') at state y = (x, phi, x', phi'): the module's `accelerations`.

        Parameters
        ----------
        y : ndarray
            The state (shape (4,) or (4, n)).
        p : dict
            All parameters.

        Returns
        -------
        (ddx, ddphi) : tuple

        Example
        -------
        >>> from pendulum_cart.system import full_point
        >>> swinging = np.array([0.0, np.pi / 2, 0.0, 1.0])  # horizontal, at 1 rad/s
        >>> round(float(model.accelerations(swinging, full_point({}))[0]), 6)  # thrown outward
        0.166667
        """
        return accelerations(*y, p)

    def solve(self, point) -> tuple[np.ndarray, np.ndarray]:
        """The state on the output grid.

        Parameters
        ----------
        point : mapping
            Parameter name -> value (missing ones nominal).

        Returns
        -------
        (t, y) : tuple of ndarray
            Sample times (s), shape (n,), and the states (x, phi, x', phi'), shape (4, n).

        Raises
        ------
        SolveFailed
            When scipy reports a failure or the state is not finite.

        Example
        -------
        >>> t, y = model.solve({})
        >>> y.shape
        (4, 501)
        """
        p = full_point(point)
        t = output_grid(self.t_end, self.dt)
        steps_per_sample(self.h, self.dt, f"RK45 h={self.h:g}")

        def f(_, y):
            return np.array([y[2], y[3], *self.accelerations(y, p)])

        y0 = np.array([0.0, p["phi0"], 0.0, 0.0])
        sol = fixed_step_rk45(f, y0, t, self.h)
        if sol.status != 0:
            raise SolveFailed(f"RK45 h={self.h:g}: {sol.message}")
        if not np.all(np.isfinite(sol.y)):
            raise SolveFailed(f"RK45 h={self.h:g}: non-finite state")
        return sol.t, sol.y

    def motion(self, point) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, x, phi) on the output grid.

        Parameters
        ----------
        point : mapping
            Parameter name -> value (missing ones nominal).

        Returns
        -------
        (t, x, phi) : tuple of ndarray
            Sample times (s), cart position (m), pendulum angle (rad).

        Example
        -------
        >>> t, x, phi = model.motion({})
        >>> float(phi[0])
        0.5
        """
        t, y = self.solve(point)
        return t, y[0], y[1]


model = PendulumCartODE()
