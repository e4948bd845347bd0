"""Energy balance of the reference model: road work = kinetic + stored + dissipated.

An independent check of the equations of motion: the dissipated energy and the
road's work are integrated alongside the state, and the balance

    E(t) - E(0) + W_diss(t) - W_road(t) = 0

must hold to solver tolerance, whatever the parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import equations, stiff
from firetruck_core import ParameterSet


@dataclass
class EnergyBalance:
    time: np.ndarray
    mechanical: np.ndarray  # kinetic + stored + gravity, J
    dissipated: np.ndarray  # J
    road_work: np.ndarray  # J

    @property
    def residual(self) -> np.ndarray:
        return self.mechanical - self.mechanical[0] + self.dissipated - self.road_work

    @property
    def relative_residual(self) -> float:
        """max |residual| relative to the largest energy flow in the record."""
        scale = max(np.max(np.abs(self.road_work)), np.max(np.abs(self.dissipated)))
        return float(np.max(np.abs(self.residual)) / scale)


def energy_balance(params: ParameterSet, kinematics: str = "small-angle", gravity: bool = False,
                   t_end: float = 10.0, rtol: float = 1e-11, atol: float = 1e-14,
                   linear_core: float = 0.0, integrator: str = "DOP853") -> EnergyBalance:
    """The balance along a solve by scipy's DOP853 or by the stiff path's compiled Radau."""
    q = equations.pack(params, kinematics, gravity, linear_core=linear_core)
    t = np.linspace(0.0, t_end, int(round(t_end / 0.01)) + 1)
    if integrator == "DOP853":
        sol = solve_ivp(lambda ti, z: equations.energy_rhs(ti, z, q), (0.0, t_end), np.zeros(10),
                        method="DOP853", t_eval=t, rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"energy-balance solve failed: {sol.message}")
        Z = sol.y.T
    elif integrator == "Radau":
        Z, _, _, reason = stiff.integrate(stiff.TRUCK_ENERGY, q, t, np.zeros(10), rtol, atol,
                                          max_steps=10**8, max_wall_s=600.0)
        if reason:
            raise RuntimeError(f"energy-balance solve failed: {reason}")
    else:
        raise ValueError(f"integrator {integrator!r} is not one of DOP853, Radau")
    mech = np.array([equations.mechanical_energy(ti, zi[:8], q) for ti, zi in zip(t, Z)])
    return EnergyBalance(time=t, mechanical=mech, dissipated=Z[:, 8], road_work=Z[:, 9])
