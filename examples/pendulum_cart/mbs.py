"""The pendulum on a cart as an Exudyn multibody system: redundant coordinates and joints.

Where the ODE has two generalised coordinates, this model has six, three per rigid body,
and four algebraic equations (the joints) that hold them together: a DAE of index 3,
which Exudyn's implicit solver integrates with its Lagrange multipliers (the joints'
forces) as unknowns beside the coordinates. Items, built step by step in `build`::

    cart        NodeRigidBody2D (x_c, y_c, theta_c) + ObjectRigidBody2D(M, CART_INERTIA)
    pendulum    NodeRigidBody2D (x_p, y_p, phi) at its centre of mass
                + ObjectRigidBody2D(m, J about the centre of mass)
    rail        ObjectJointPrismatic2D ground -> cart: y_c = 0 and theta_c = 0 (2 equations)
    pivot       ObjectJointRevolute2D cart -> pendulum point (0, l) in the pendulum's frame:
                the pivot on the pendulum is where the cart is (2 equations)
    spring      ObjectConnectorCoordinateSpringDamper, ground coordinate -> x_c, its force
                from a symbolic `springForceUserFunction`: k x + k3 x**3 + c x'
    gravity     LoadMassProportional (0, -g) on the pendulum (the cart's weight would
                only load the rail: left out)

The force law is written here, not imported from the ODE or `system` (two independent
implementations of the same law). It is a symbolic user function (`exudyn.symbolic`,
evaluated in C++) reading named values (`esym.Real`) that each run sets with
`SetValue`; masses, inertias, the pivot's place and the start are item parameters. One
SystemContainer serves every run of the process (fresh ones per run leak memory with
symbolic user functions).

Time integration (`solver_settings`), fixed step h, the order 2 in h either way:

- "index2" (default): Newmark's trapezoidal rule (beta = 1/4, gamma = 1/2) on the joints
  differentiated once (the velocity constraints hold, the positions drift at O(h**2)):
  what `exudyn.solver.SolveDynamic` sets up for `TrapezoidalIndex2`. (The C++ solver
  given that solver type alone runs whatever the settings' generalizedAlpha flags say:
  by default generalized-alpha on index 3 at rho_inf = 0.9.)
- "index3": generalized-alpha on the index-3 DAE with `spectral_radius` rho_inf: the
  joints hold to Newton's tolerance at every step. Undamped (rho_inf = 1) the velocities
  run off the velocity constraints after some seconds while the positions still converge
  at order 2 (docs/verify-your-model.md, section 6, has the numbers); rho_inf < 1 damps
  that out.

The outputs (x = x_c, phi = the pendulum's rotation coordinate) are read by node sensors
on the output grid (h divides the sample interval).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import exudyn as exu
import numpy as np
from exudyn.advancedUtilities import CreateSymbolicUserFunction
from exudyn.itemInterface import (LoadMassProportional, MarkerBodyMass, MarkerBodyPosition,
                                  MarkerBodyRigid, MarkerNodeCoordinate, NodePointGround,
                                  NodeRigidBody2D, ObjectConnectorCoordinateSpringDamper,
                                  ObjectGround, ObjectJointPrismatic2D, ObjectJointRevolute2D,
                                  ObjectRigidBody2D, SensorNode)

from .system import DT, G, T_END, ModelProtocol, full_point, output_grid, steps_per_sample

esym = exu.symbolic
exu.config.printToConsole = False  # solver messages would otherwise reach the user's stdout

CART_INERTIA = 0.1  # kg m^2; any value > 0: the rail locks the cart's rotation
LAW_NAMES = ("k", "k3", "c")  # the values the spring-damper's law reads
FORMULATIONS = ("index2", "index3")
NEWTON_RTOL = 1e-10  # Newton's relative tolerance: far below the step's error at any h used


class SolveFailed(RuntimeError):
    """Exudyn failed or returned a non-finite result (the message says why)."""


@dataclass
class Built:
    """An assembled Exudyn system of the pendulum on a cart, and its items' indices.

    Attributes
    ----------
    SC, mbs : exudyn.SystemContainer, exudyn.MainSystem
        The container and the system in it.
    values : dict
        `LAW_NAMES` -> the `esym.Real` the spring-damper's law reads (`SetValue` changes it).
    items : dict
        Name -> index: nodes "cart", "pendulum"; bodies "cart_body", "pendulum_body"; the
        pendulum's pivot marker "pivot"; the joints "rail", "revolute"; "spring"; sensors
        "s_cart", "s_cart_t", "s_pendulum", "s_pendulum_t" (coordinates and velocities).
    law : exudyn.symbolic.UserFunction
        The spring-damper's symbolic law (kept here: its expression tree must outlive the
        system).

    Example
    -------
    >>> b = build()
    >>> b.law.Evaluate(b.mbs, 0.0, 0, 0.1, 0.0, 0.0, 0.0, 0.0)  # the law at x = 0.1 m, N
    25.0
    """

    SC: object
    mbs: object
    values: dict
    items: dict = field(default_factory=dict)
    law: object = None


def _add_bodies(b: Built) -> None:
    """Step 1: the ground and the two rigid bodies (three coordinates each)."""
    mbs, items = b.mbs, b.items
    items["ground"] = mbs.AddObject(ObjectGround())
    items["cart"] = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0.0, 0.0, 0.0]))
    items["cart_body"] = mbs.AddObject(ObjectRigidBody2D(nodeNumber=items["cart"], mass=1.0,
                                                         inertia=CART_INERTIA))
    # the pendulum's node sits at its centre of mass; hanging down it is l below the pivot
    items["pendulum"] = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0.0, -1.0, 0.0]))
    items["pendulum_body"] = mbs.AddObject(ObjectRigidBody2D(nodeNumber=items["pendulum"],
                                                             mass=1.0, inertia=1.0))


def _add_joints(b: Built) -> None:
    """Step 2: the rail (prismatic joint, ground -> cart) and the pivot (revolute joint,
    cart -> the pendulum's point l above its centre of mass, in its own frame)."""
    mbs, items = b.mbs, b.items
    on_ground = mbs.AddMarker(MarkerBodyRigid(bodyNumber=items["ground"]))
    on_cart = mbs.AddMarker(MarkerBodyRigid(bodyNumber=items["cart_body"]))
    items["rail"] = mbs.AddObject(ObjectJointPrismatic2D(
        markerNumbers=[on_ground, on_cart], axisMarker0=[1.0, 0.0, 0.0],
        normalMarker1=[0.0, 1.0, 0.0], constrainRotation=True))
    cart_point = mbs.AddMarker(MarkerBodyPosition(bodyNumber=items["cart_body"]))
    items["pivot"] = mbs.AddMarker(MarkerBodyPosition(bodyNumber=items["pendulum_body"],
                                                      localPosition=[0.0, 1.0, 0.0]))
    items["revolute"] = mbs.AddObject(ObjectJointRevolute2D(
        markerNumbers=[cart_point, items["pivot"]]))


def _add_spring_damper(b: Built) -> None:
    """Step 3: the nonlinear spring-damper on the cart's x, a symbolic user function.

    A coordinate spring-damper's displacement is q(marker 1) - q(marker 0) = x_c - 0 and
    its velocity x_c'; the law's force F pulls marker 1 back (the cart feels -F)."""
    mbs, items, P = b.mbs, b.items, b.values

    def law(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        x, v = displacement, velocity
        return P["k"] * x + P["k3"] * x ** 3 + P["c"] * v

    b.law = CreateSymbolicUserFunction(mbs, law, "springForceUserFunction",
                                       itemTypeName="ObjectConnectorCoordinateSpringDamper")
    ground_x = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()),
                                                  coordinate=0))
    cart_x = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=items["cart"], coordinate=0))
    items["spring"] = mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
        markerNumbers=[ground_x, cart_x], springForceUserFunction=b.law))


def _add_gravity_and_sensors(b: Built) -> None:
    """Step 4: the pendulum's weight (m g, down) and the sensors that record both bodies'
    coordinates and velocities in memory."""
    mbs, items = b.mbs, b.items
    mass = mbs.AddMarker(MarkerBodyMass(bodyNumber=items["pendulum_body"]))
    mbs.AddLoad(LoadMassProportional(markerNumber=mass, loadVector=[0.0, -G, 0.0]))
    kinds = {"": exu.OutputVariableType.Coordinates, "_t": exu.OutputVariableType.Coordinates_t}
    for body in ("cart", "pendulum"):
        for suffix, kind in kinds.items():
            items[f"s_{body}{suffix}"] = mbs.AddSensor(SensorNode(
                nodeNumber=items[body], outputVariableType=kind, storeInternal=True,
                writeToFile=False))


def set_parameters(b: Built, p: dict, inertia: float) -> None:
    """Re-parameterise in place (no rebuild): masses, inertia, the pivot's place, the
    start (at rest, x = 0, phi = phi0) and the law's values; then assemble.

    Parameters
    ----------
    b : Built
        A built system.
    p : dict
        All parameters (`system.full_point`).
    inertia : float
        The pendulum body's inertia about its centre of mass (kg m^2): p["J"] for the
        real model.

    Example
    -------
    See `build`.
    """
    mbs, items = b.mbs, b.items
    l, phi0 = p["l"], p["phi0"]
    mbs.SetObjectParameter(items["cart_body"], "mass", p["M"])
    mbs.SetObjectParameter(items["pendulum_body"], "mass", p["m"])
    mbs.SetObjectParameter(items["pendulum_body"], "inertia", inertia)
    mbs.SetMarkerParameter(items["pivot"], "localPosition", [0.0, l, 0.0])
    mbs.SetNodeParameter(items["pendulum"], "referenceCoordinates", [0.0, -l, 0.0])
    # displacement from hanging: the centre of mass at (l sin phi0, -l cos phi0), turned phi0
    mbs.SetNodeParameter(items["pendulum"], "initialCoordinates",
                         [l * np.sin(phi0), l * (1.0 - np.cos(phi0)), phi0])
    for name in LAW_NAMES:
        b.values[name].SetValue(p[name])
    mbs.Assemble()


def build(point=None) -> Built:
    """The pendulum on a cart in Exudyn, step by step (for a notebook to show).

    The steps, each a function of this module (read them in order): `_add_bodies` (ground,
    cart and pendulum: NodeRigidBody2D + ObjectRigidBody2D), `_add_joints` (the prismatic
    rail and the revolute pivot), `_add_spring_damper` (the symbolic user-function law on
    the cart's coordinate), `_add_gravity_and_sensors`; then `set_parameters` puts the
    point's values in and assembles.

    Parameters
    ----------
    point : mapping, optional
        Parameter name -> value (missing ones nominal).

    Returns
    -------
    Built
        The assembled system, ready for `integrate` (or `mbs.SolveDynamic`).

    Example
    -------
    >>> b = build({"phi0": 0.3})
    >>> b.mbs.systemData.ODE2Size(), b.mbs.systemData.AEsize()  # 2 bodies x 3; 2 joints x 2
    (6, 4)
    """
    SC = exu.SystemContainer()
    b = Built(SC, SC.AddSystem(), {name: esym.Real(name, 0.0) for name in LAW_NAMES})
    _add_bodies(b)
    _add_joints(b)
    _add_spring_damper(b)
    _add_gravity_and_sensors(b)
    p = full_point(point or {})
    set_parameters(b, p, p["J"])
    return b


def solver_settings(h: float, t_end: float, dt: float, formulation: str = "index2",
                    spectral_radius: float = 1.0):
    """Exudyn's implicit solver at fixed step h, sensors every dt, nothing to files.

    Parameters
    ----------
    h : float
        The step (s), a divisor of dt.
    t_end, dt : float
        The record (s).
    formulation : {"index2", "index3"}
        Newmark's trapezoidal rule on the index-2 DAE, or generalized-alpha on index 3.
    spectral_radius : float
        rho_inf of generalized-alpha ("index3" only), in [0, 1].

    Returns
    -------
    exudyn.SimulationSettings

    Example
    -------
    >>> int(solver_settings(1e-3, 1.0, 0.01).timeIntegration.numberOfSteps)
    1000
    """
    label = f"{formulation} h={h:g}"
    if formulation not in FORMULATIONS:
        raise ValueError(f"formulation {formulation!r}: choose from {', '.join(FORMULATIONS)}")
    if not 0.0 <= spectral_radius <= 1.0:
        raise ValueError(f"spectral_radius = {spectral_radius!r} must be in [0, 1]")
    n = steps_per_sample(h, dt, label) * (output_grid(t_end, dt).size - 1)
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.solverType = exu.DynamicSolverType.GeneralizedAlpha
    ti.endTime, ti.numberOfSteps = float(t_end), n
    ti.adaptiveStep = ti.automaticStepSize = False
    ti.verboseMode = 0
    ga = ti.generalizedAlpha
    ga.useNewmark = ga.useIndex2Constraints = formulation == "index2"
    ga.newmarkBeta, ga.newmarkGamma = 0.25, 0.5
    ga.spectralRadius = spectral_radius
    ti.newton.relativeTolerance = NEWTON_RTOL
    ti.newton.absoluteTolerance = 1e-2 * NEWTON_RTOL
    ss.solution.file.write = False
    ss.solution.sensors.active = True
    ss.solution.sensors.writePeriod = dt
    ss.show.computationTime = ss.show.statistics = ss.show.globalTimers = False
    return ss


@dataclass(frozen=True)
class Record:
    """One run's states on the output grid, in the system's redundant coordinates.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times (s).
    cart, cart_t : ndarray, shape (n, 3)
        The cart's (x, y, theta) and their rates.
    pendulum, pendulum_t : ndarray, shape (n, 3)
        The pendulum's centre of mass (x, y) and angle phi (absolute), and their rates.

    Example
    -------
    >>> record = model.record({})
    >>> record.pendulum[0].round(6).tolist()  # at phi0 = 0.5 rad: (l sin, -l cos, phi0)
    [0.239713, -0.438791, 0.5]
    """

    t: np.ndarray
    cart: np.ndarray
    cart_t: np.ndarray
    pendulum: np.ndarray
    pendulum_t: np.ndarray


def integrate(b: Built, ss, l: float) -> Record:
    """Solve the assembled system and read its sensors (the pendulum's reference added).

    Parameters
    ----------
    b : Built
        A system after `set_parameters`.
    ss : exudyn.SimulationSettings
        From `solver_settings`.
    l : float
        The pendulum's reference height is -l (m).

    Returns
    -------
    Record

    Raises
    ------
    SolveFailed
        When the solver fails, or the record is not finite or off the grid.

    Example
    -------
    >>> b = build()
    >>> integrate(b, solver_settings(1e-3, 1.0, 0.01), l=0.5).t.size
    101
    """
    ti = ss.timeIntegration
    label = (f"Exudyn {'index2' if ti.generalizedAlpha.useIndex2Constraints else 'index3'} "
             f"h={ti.endTime / ti.numberOfSteps:g}")
    solver = exu.MainSolverImplicitSecondOrder()
    try:
        success = solver.SolveSystem(b.mbs, ss)
    except Exception as exc:  # exudyn.SolverError and friends: a reason, not a traceback
        raise SolveFailed(f"{label}: {type(exc).__name__}: {exc}") from None
    if not success:
        raise SolveFailed(f"{label} stopped at t = {solver.it.currentTime:.6g} s: "
                          f"{solver.GetErrorString().strip() or 'no message'}")
    data = {k: b.mbs.GetSensorStoredData(b.items[f"s_{k}"])
            for k in ("cart", "cart_t", "pendulum", "pendulum_t")}
    t = data["cart"][:, 0]
    grid = output_grid(ti.endTime, ss.solution.sensors.writePeriod)
    if t.size != grid.size or not np.allclose(t, grid, rtol=0.0, atol=1e-9):
        raise SolveFailed(f"{label}: {t.size} sensor samples, not on the {grid.size}-sample "
                          "output grid")
    states = {k: v[:, 1:].copy() for k, v in data.items()}
    states["pendulum"][:, 1] -= l  # coordinates are displacements from (0, -l, 0)
    if not all(np.all(np.isfinite(v)) for v in states.values()):
        raise SolveFailed(f"{label}: non-finite state")
    return Record(grid, **states)


_SYSTEM: Built | None = None


def shared_system() -> Built:
    """This process's one pendulum-cart system, built on first use.

    Returns
    -------
    Built
        The same object at every call (not thread-safe: one run at a time per process).

    Example
    -------
    >>> shared_system() is shared_system()
    True
    """
    global _SYSTEM
    if _SYSTEM is None:
        _SYSTEM = build()
    return _SYSTEM


@dataclass(frozen=True)
class PendulumCartMBS(ModelProtocol):
    """The pendulum on a cart's multibody model behind the model protocol.

    Plain fields only (the Exudyn system is the process's `shared_system`), so the object
    pickles for process-pool and Dask workers. It declares no `accuracy`: the ladder's
    self-convergence rung (a tenfold finer step moving the output by less than 1e-6) asks
    more than a second-order method gives at a practical step; `formal_order` and `refine`
    are how its convergence is checked.

    Parameters
    ----------
    h : float
        The fixed step (s), a divisor of dt; what `refine(r)` divides by r.
    t_end, dt : float
        The record: samples every dt from 0 to t_end (s).
    formulation : {"index2", "index3"}
        See the module: Newmark trapezoidal on index 2, or generalized-alpha on index 3.
    spectral_radius : float
        Generalized-alpha's rho_inf ("index3" only).

    Attributes
    ----------
    formal_order : float
        2: the trapezoidal rule and generalized-alpha are second order in h.

    Example
    -------
    >>> from pendulum_cart.mbs import model
    >>> round(model({})["rms_x"], 5)  # the RMS of the cart position at the nominal point, m
    0.01856
    """

    h: float = 1e-3
    t_end: float = T_END
    dt: float = DT
    formulation: str = "index2"
    spectral_radius: float = 1.0

    formal_order = 2.0

    def inertia(self, p: dict) -> float:
        """The pendulum body's inertia about its centre of mass, as Exudyn gets it: J.

        Parameters
        ----------
        p : dict
            All parameters.

        Returns
        -------
        float
            kg m^2.

        Example
        -------
        >>> model.inertia({"J": 0.1, "m": 1.0, "l": 0.5})
        0.1
        """
        return p["J"]

    def record(self, point) -> Record:
        """Every body's coordinates and velocities on the output grid.

        Parameters
        ----------
        point : mapping
            Parameter name -> value (missing ones nominal).

        Returns
        -------
        Record

        Raises
        ------
        SolveFailed
            When Exudyn fails or the result is not finite.

        Example
        -------
        >>> model.record({}).pendulum.shape
        (501, 3)
        """
        p = full_point(point)
        ss = solver_settings(self.h, self.t_end, self.dt, self.formulation,
                             self.spectral_radius)
        b = shared_system()
        set_parameters(b, p, self.inertia(p))
        return integrate(b, ss, p["l"])

    def motion(self, point) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, x, phi) on the output grid: the cart's x and the pendulum's angle.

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
        r = self.record(point)
        return r.t, r.cart[:, 0], r.pendulum[:, 2]


model = PendulumCartMBS()
