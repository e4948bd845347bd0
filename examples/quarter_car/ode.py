"""The quarter car as a hand-written ODE (2 DOF), solved with scipy's DOP853.

State y = (z_s, z_u, z_s', z_u'), from rest at zero deflection (all zero) at t = 0:

    D = z_s - z_u,  D' = z_s' - z_u'
    F_s = k_s sgn(D) |D|**s + c_s sgn(D') |D'|**d
    F_t = k_t (z_u - z(t)),  z(t) = A sin(2 pi v t / lambda)
    z_s'' = -F_s / m_s          (- g with gravity)
    z_u'' = (F_s - F_t) / m_u   (- g with gravity)

With gravity the masses start at the unloaded position too and settle onto the
springs: `rms_t_start` leaves the settling out of the RMS.

The module-level `model` is the protocol object: ``model(point)`` is the RMS of z_s''.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import solve_ivp

from .system import DT, G, T_END, ModelProtocol, full_point, output_grid, road


class SolveFailed(RuntimeError):
    """The integration failed (the message says why)."""


def forces(t, z_s, z_u, v_s, v_u, p):
    """The suspension force F_s and the tire force F_t (N), scalars or arrays alike.

    Parameters
    ----------
    t : float or ndarray
        Time (s).
    z_s, z_u, v_s, v_u : float or ndarray
        Heights (m) and vertical velocities (m/s) of the sprung and unsprung mass.
    p : dict
        All parameters (`system.full_point`).

    Returns
    -------
    (F_s, F_t) : tuple
        F_s > 0 pushes the masses apart; F_t > 0 pushes the wheel up.

    Example
    -------
    >>> from quarter_car.system import full_point
    >>> F_s, F_t = forces(0.0, 0.01, 0.0, 0.0, 0.0, full_point({"s": 1.0}))
    >>> float(F_s), float(F_t)  # a 1 cm extension of the linear spring k_s = 40000 N/m
    (400.0, 0.0)
    """
    D, dD = z_s - z_u, v_s - v_u
    F_s = (p["k_s"] * np.sign(D) * np.abs(D) ** p["s"]
           + p["c_s"] * np.sign(dD) * np.abs(dD) ** p["d"])
    F_t = p["k_t"] * (z_u - road(t, p))
    return F_s, F_t


def rhs(t, y, p, g):
    """dy/dt of the state y = (z_s, z_u, z_s', z_u') (works on y of shape (4,) or (4, n)).

    Parameters
    ----------
    t : float or ndarray
        Time (s).
    y : ndarray
        The state.
    p : dict
        All parameters.
    g : float
        Gravity (m/s^2), 0 without it.

    Returns
    -------
    ndarray
        (z_s', z_u', z_s'', z_u'').

    Example
    -------
    >>> from quarter_car.system import full_point
    >>> rhs(0.0, np.array([0.01, 0.0, 0.0, 0.0]), full_point({"s": 1.0}), 0.0)
    array([ 0.        ,  0.        , -1.        ,  8.88888889])
    """
    z_s, z_u, v_s, v_u = y
    F_s, F_t = forces(t, z_s, z_u, v_s, v_u, p)
    return np.array([v_s, v_u, -F_s / p["m_s"] - g, (F_s - F_t) / p["m_u"] - g])


@dataclass(frozen=True)
class QuarterCarODE(ModelProtocol):
    """The quarter car's ODE behind the model protocol.

    Parameters
    ----------
    rtol : float
        DOP853's relative tolerance (its absolute tolerance is rtol * 1e-2, in m and m/s);
        this is the model's `accuracy`.
    t_end, dt : float
        The record: samples every dt from 0 to t_end (s).
    rms_t_start : float
        The RMS leaves out the samples before it (s); 0 = the whole record.
    gravity : bool
        Weights on both masses (they start unloaded and settle).
    max_evaluations : int
        The run fails (SolveFailed) after this many right-hand-side evaluations (the nominal
        point takes about 40 000): exponents far below 1 make the force laws' slope infinite
        at zero deflection, and DOP853 would crawl for minutes.

    Example
    -------
    >>> from quarter_car.ode import model
    >>> round(model({}), 6)  # the RMS of z_s'' at the nominal point, m/s^2
    0.54981
    """

    rtol: float = 1e-10
    t_end: float = T_END
    dt: float = DT
    rms_t_start: float = 0.0
    gravity: bool = False
    max_evaluations: int = 1_000_000

    @property
    def accuracy(self) -> float:
        """The accuracy setting: DOP853's relative tolerance."""
        return self.rtol

    def with_accuracy(self, accuracy: float) -> "QuarterCarODE":
        """This model with relative tolerance `accuracy`.

        Parameters
        ----------
        accuracy : float
            The new rtol.

        Returns
        -------
        QuarterCarODE
            A new model object (this one is unchanged).

        Example
        -------
        >>> model.with_accuracy(1e-12).rtol
        1e-12
        """
        return replace(self, rtol=float(accuracy))

    def response(self, point) -> tuple[np.ndarray, np.ndarray]:
        """The sprung-mass acceleration z_s'' on the output grid.

        Parameters
        ----------
        point : mapping
            Parameter name -> value (missing ones nominal).

        Returns
        -------
        (t, a_s) : tuple of ndarray
            Sample times (s) and z_s'' (m/s^2) at them.

        Raises
        ------
        SolveFailed
            When the solver gives up or the result is not finite.

        Example
        -------
        >>> t, a_s = model.response({})
        >>> t.size
        1001
        """
        p = full_point(point)
        g = G if self.gravity else 0.0
        t = output_grid(self.t_end, self.dt)
        evaluations = 0

        def f(t, y):
            nonlocal evaluations
            evaluations += 1
            if evaluations > self.max_evaluations:
                raise SolveFailed(f"DOP853 rtol={self.rtol:g}: more than "
                                  f"{self.max_evaluations} evaluations before t = {t:.6g} s")
            return rhs(t, y, p, g)

        sol = solve_ivp(f, (0.0, t[-1]), np.zeros(4), method="DOP853", t_eval=t,
                        rtol=self.rtol, atol=1e-2 * self.rtol)
        if sol.status != 0:
            raise SolveFailed(f"DOP853 rtol={self.rtol:g}: {sol.message}")
        a_s = rhs(sol.t, sol.y, p, g)[2]
        if not np.all(np.isfinite(a_s)):
            raise SolveFailed(f"DOP853 rtol={self.rtol:g}: non-finite acceleration")
        return sol.t, a_s


model = QuarterCarODE()
