"""teaching.md's section 1: each term of the spec's equations against the Exudyn item that
produces it."""

from __future__ import annotations

from compare.engine import trucks

MAPPING = [
    # (term of the spec's equations, Exudyn item that produces it)
    ("`m * x_m''`, `J * phi''` (superstructure inertia)",
     "`NodeRigidBody2D` + `ObjectRigidBody2D(mass=m, inertia=J)`; its coordinates "
     "(x, y, phi): y is `x_m`"),
    ("`m_f * x_f''` (front axle inertia)",
     "`Node1D` + `ObjectMass1D(mass=m_f)` at x = -a, `referenceRotation` turns its "
     "coordinate vertical: `x_f`"),
    ("`m_r * x_r''` (rear axle inertia)", "`Node1D` + `ObjectMass1D(mass=m_r)` at x = +b: `x_r`"),
    ("`D_sf = x_m - x_f - a*phi`",
     "`ObjectConnectorCartesianSpringDamper` from the front axle's `MarkerBodyPosition` to "
     "a body `MarkerBodyPosition` at local x = -a: the y component of its displacement is "
     "`x_m - a*sin(phi) - x_f` (exact kinematics)"),
    ("`D_sr = x_m - x_r + b*phi`", "the same connector type to a body marker at local x = +b: "
     "`x_m + b*sin(phi) - x_r`"),
    ("`dD_sf/dt`, `dD_sr/dt`", "the connector's `velocity` argument (y component): "
     "`x_m' - a*cos(phi)*phi' - x_f'`"),
    ("`spring(k_fs, s_fs, D_sf) + damper(c_fs, d_fs, dD_sf/dt)` = `F_sf` (and `F_sr`)",
     "the connector's `springForceUserFunction` (an `exudyn.symbolic` expression, "
     "evaluated in C++), returning `[0, F_sf, 0]`"),
    ("`-F_sf - F_sr` on `m * x_m''`; `+F_sf` on `m_f * x_f''`",
     "none written by hand: Exudyn applies the connector force to both markers, "
     "equal and opposite"),
    ("`a*F_sf - b*F_sr` on `J * phi''`",
     "none written by hand: the body marker's position Jacobian turns the vertical force "
     "at local x = -a into the moment `a*cos(phi)*F_sf`"),
    ("`D_tf = x_f - u_f(t)`, `dD_tf/dt = x_f' - u_f'(t)`",
     "`ObjectConnectorCoordinateSpringDamper` from a ground coordinate "
     "(`MarkerNodeCoordinate` of a `NodePointGround`) to the axle coordinate; "
     "the road `u_f(t) = A sin(omega t)` is subtracted inside its user function"),
    ("`F_tf = spring(k_ft, s_ft, D_tf) + c_ft * dD_tf/dt` (and `F_tr`)",
     "that connector's `springForceUserFunction`"),
    ("`u_r(t) = A sin(omega (t - T_d))`", "the rear tire's user function with "
     "`T_d = L / v` as a named symbolic value"),
    ("`-F_tf` on `m_f * x_f''`", "the coordinate connector's force on the axle coordinate"),
    ("the ODE solve (DOP853, adaptive, dense output on the grid)",
     "`MainSolverExplicit` with RK44 at a fixed step h dividing 0.01 s, run at h and 2h "
     "(step-halving accuracy check)"),
]


def _output_row() -> tuple[str, str]:
    """How the MBS produces x_m'' with its current default settings (read when generated)."""
    if getattr(trucks.package("mbs").Settings(), "end_of_step_accelerations", True):
        item = ("`SensorNode(Coordinates_tt)` of the body node, with "
                "`computeEndOfStepAccelerations` (from the state at the sample)")
    else:
        item = ("`SensorObject(Force)` of the two suspension connectors at each sample, then "
                "`x_m'' = (-F_sf - F_sr) / m` in `mbs_model` (the body's equation, by hand: one "
                "right-hand-side evaluation per step less than the acceleration sensor)")
    return "output `x_m''` every 0.01 s", item
