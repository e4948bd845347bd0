"""The fire truck half vehicle as an Exudyn multibody system, built once and re-parameterised.

Bodies (plane x-y, y up; the truck faces -x):
  superstructure  NodeRigidBody2D + ObjectRigidBody2D(m, J); coordinates (x, y = x_m, phi)
  front axle      Node1D + ObjectMass1D(m_f) at x = -a, its coordinate turned vertical (= x_f)
  rear axle       Node1D + ObjectMass1D(m_r) at x = +b (= x_r)
Connectors (forces are the user functions of `laws`, spec section 2):
  suspensions     ObjectConnectorCartesianSpringDamper, axle -> body marker at local x = -a / +b.
                  A body-fixed marker at local x = -a is at height x_m - a*sin(phi) for a
                  counterclockwise phi, so D_sf = x_m - x_f - a*sin(phi) (exact kinematics,
                  spec sign convention); the force is vertical, its lever arm a*cos(phi).
  tires           ObjectConnectorCoordinateSpringDamper, ground coordinate -> axle coordinate.
                  The road is a prescribed function of time inside the tire's force law
                  (D_tf = x_f - u_f(t), D_tf' = x_f' - u_f'(t)): explicit solvers drop
                  prescribed-coordinate constraints silently, a force law they cannot drop.
                  The sine road is u = A sin(omega t) in the law; a sampled profile
                  (firetruck_core.ProfileRoad) is its spline at s = v t (front), v t - L
                  (rear), read from a window of spline pieces (`road_windows`).
Gravity (option): LoadCoordinate weights on the three vertical coordinates, with every spring
evaluated at its static deflection D0 + D (firetruck_core.static_deflections), so
that the zero state is the static equilibrium, as in the analytic gravity option.

Integrators: `Truck.run` (fixed-step explicit RK) and `Truck.run_implicit` (Exudyn's implicit
trapezoidal rule with Newton, for the stiff cores of dampers with exponents below 1).
"""

from __future__ import annotations

import time

import exudyn as exu
import numpy as np
from exudyn.advancedUtilities import CreateSymbolicUserFunction
from exudyn.itemInterface import (LoadCoordinate, MarkerBodyPosition, MarkerNodeCoordinate,
                                  Node1D, NodePointGround, NodeRigidBody2D,
                                  ObjectConnectorCartesianSpringDamper,
                                  ObjectConnectorCoordinateSpringDamper, ObjectGround,
                                  ObjectMass1D, ObjectRigidBody2D, SensorNode,
                                  SensorObject)

from firetruck_core import G, ParameterSet
from firetruck_core.road import ProfileRoad, SineRoad

from .laws import (LAW_NAMES, POWER_LAWS, PythonOps, SymbolicOps, core_values, force_laws,
                   law_values)
from .road_windows import PIECE, RoadWindows, window_size  # noqa: F401  (its old place)
from .runs import Diverged, SolveFailed

# The names tests import from here, from before the laws and road windows had modules.
_force_laws, _PythonOps = force_laws, PythonOps

esym = exu.symbolic
exu.config.printToConsole = False  # solver messages would otherwise reach the user's stdout

USER_FUNCTIONS = ("symbolic", "python")
METHODS = {"RK44": exu.DynamicSolverType.RK44, "RK67": exu.DynamicSolverType.RK67}
# Node1D coordinate along local x, turned to global y: the axle moves vertically.
VERTICAL = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]


class Truck:
    """One Exudyn system of the truck, built once, re-parameterised in place for every run.

    The model options shape the force laws and items, so a system is built per option set
    (`mbs_model.truck` keeps one per process and option set).

    Parameters
    ----------
    user_functions : str
        "symbolic" (exudyn.symbolic expressions, evaluated in C++) or "python" (the same
        law code as Python callbacks).
    gravity : bool
        With weights on the vertical coordinates and the springs at their static deflection.
    rear_road : str
        "as-written" or "zero-before-delay".
    cores : tuple of str
        The exponents whose laws have the linear core (`set_linear_core`; the others pay
        no test for it).
    window : int
        0 for the sine road, else the tire laws read a sampled profile through windows of
        this many spline pieces (`window_size`, `RoadWindows`).

    Examples
    --------
    >>> from firetruck_core import nominal
    >>> system = Truck("symbolic")
    >>> system.set_parameters(nominal())
    >>> t, states, acc, steps, evaluations, wall = system.run("RK44", 1e-3, 0.1, 0.01)
    >>> t.size, states.shape, steps
    (11, (11, 8), 100)
    """

    def __init__(self, user_functions: str = "symbolic", gravity: bool = False,
                 rear_road: str = "as-written", cores: tuple[str, ...] = (), window: int = 0):
        if user_functions not in USER_FUNCTIONS:
            raise ValueError(f"user_functions {user_functions!r} is not one of "
                             f"{', '.join(USER_FUNCTIONS)}")
        self.user_functions, self.gravity, self.rear_road = user_functions, gravity, rear_road
        unknown = set(cores) - {n for _, n in POWER_LAWS}
        if unknown:
            raise ValueError(f"cores {sorted(unknown)} are not force-law exponents")
        self.cores, self.window = tuple(cores), window
        self.mass = 1.0  # superstructure mass of the current parameters (x_m'' from forces)
        self.SC = exu.SystemContainer()
        self.mbs = self.SC.AddSystem()
        symbolic = user_functions == "symbolic"
        if symbolic:
            self.P = {n: esym.Real(n, 0.0) for n in LAW_NAMES}
            self.P.update({n: [esym.Vector(f"{n}_{j}", [0.0] * PIECE) for j in range(window)]
                           for n in ("road_front", "road_rear") if window})
        else:
            self.P = {n: 0.0 for n in LAW_NAMES}
        laws = force_laws(self.P, SymbolicOps if symbolic else PythonOps, gravity,
                          rear_road == "zero-before-delay", self.cores, window)
        self.roads = RoadWindows(window, self.P, symbolic) if window else None
        # Items in the order they always had: their numbers are the system's layout.
        markers = self._add_bodies()
        self._add_connectors(laws, markers)
        # Gravity: a weight on each vertical coordinate (no load items without it: each costs
        # time in every RK stage).
        self.weights = [self.mbs.AddLoad(LoadCoordinate(markerNumber=markers[m], load=0.0))
                        for m in ("body_y", "front_q", "rear_q")] if gravity else []
        self._add_sensors()
        if window:
            self.mbs.SetPreStepUserFunction(self.roads.pre_step)
        self.mbs.Assemble()
        self._solver_settings()

    def _add_bodies(self) -> dict[str, int]:
        """The ground, the superstructure and the two axles with their markers; returns the
        markers the connectors and weights attach to, by name (the body's attachment points
        are self.m_body_front, self.m_body_rear: `set_parameters` moves them)."""
        mbs = self.mbs
        mbs.AddObject(ObjectGround())
        n_ground = mbs.AddNode(NodePointGround())
        self.n_body = mbs.AddNode(NodeRigidBody2D())
        self.o_body = mbs.AddObject(ObjectRigidBody2D(nodeNumber=self.n_body, mass=1.0, inertia=1.0))
        self.n_front = mbs.AddNode(Node1D())
        self.n_rear = mbs.AddNode(Node1D())
        self.o_front = mbs.AddObject(ObjectMass1D(nodeNumber=self.n_front, mass=1.0,
                                                  referenceRotation=VERTICAL))
        self.o_rear = mbs.AddObject(ObjectMass1D(nodeNumber=self.n_rear, mass=1.0,
                                                 referenceRotation=VERTICAL))
        # Suspension attachment points on the body; local x set per run (-a front, +b rear).
        self.m_body_front = mbs.AddMarker(MarkerBodyPosition(bodyNumber=self.o_body))
        self.m_body_rear = mbs.AddMarker(MarkerBodyPosition(bodyNumber=self.o_body))
        m_front = mbs.AddMarker(MarkerBodyPosition(bodyNumber=self.o_front))
        m_rear = mbs.AddMarker(MarkerBodyPosition(bodyNumber=self.o_rear))
        m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
        m_front_q = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=self.n_front, coordinate=0))
        m_rear_q = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=self.n_rear, coordinate=0))
        m_body_y = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=self.n_body, coordinate=1))
        return {"front": m_front, "rear": m_rear, "ground": m_ground, "front_q": m_front_q,
                "rear_q": m_rear_q, "body_y": m_body_y}

    def _add_connectors(self, laws, markers: dict[str, int]) -> None:
        """The two suspensions and two tires with the force laws `laws` (self.connectors)."""
        m = markers
        # Marker order axle -> body: displacement = body point - axle = D_s (extension > 0).
        items = [
            (ObjectConnectorCartesianSpringDamper, [m["front"], self.m_body_front], laws[0]),
            (ObjectConnectorCartesianSpringDamper, [m["rear"], self.m_body_rear], laws[1]),
            (ObjectConnectorCoordinateSpringDamper, [m["ground"], m["front_q"]], laws[2]),
            (ObjectConnectorCoordinateSpringDamper, [m["ground"], m["rear_q"]], laws[3]),
        ]
        self._symbolic = []  # the recorded expression trees must outlive the system
        self.connectors = []
        for cls, markers, law in items:
            if self.user_functions == "symbolic":
                law = CreateSymbolicUserFunction(self.mbs, law, "springForceUserFunction",
                                                 itemTypeName=cls.__name__)
                self._symbolic.append(law)
            self.connectors.append(self.mbs.AddObject(cls(markerNumbers=markers,
                                                          springForceUserFunction=law)))

    def _add_sensors(self) -> None:
        """The sensors a run reads its samples from (`_samples`): self.sensors."""
        mbs = self.mbs

        def sensor(node, kind):
            return mbs.AddSensor(SensorNode(nodeNumber=node, outputVariableType=kind,
                                            storeInternal=True, writeToFile=False))

        V = exu.OutputVariableType
        self.sensors = {
            "body_q": sensor(self.n_body, V.Coordinates),
            "body_v": sensor(self.n_body, V.Coordinates_t),
            "body_a": sensor(self.n_body, V.Coordinates_tt),
            "front_q": sensor(self.n_front, V.Coordinates),
            "front_v": sensor(self.n_front, V.Coordinates_t),
            "rear_q": sensor(self.n_rear, V.Coordinates),
            "rear_v": sensor(self.n_rear, V.Coordinates_t),
            # The suspension forces at each sample, from the user functions at the sample's
            # state: x_m'' = (-F_sf - F_sr + weight) / m without an extra RHS evaluation per step.
            "front_force": mbs.AddSensor(SensorObject(
                objectNumber=self.connectors[0], outputVariableType=V.Force,
                storeInternal=True, writeToFile=False)),
            "rear_force": mbs.AddSensor(SensorObject(
                objectNumber=self.connectors[1], outputVariableType=V.Force,
                storeInternal=True, writeToFile=False)),
        }

    def _solver_settings(self) -> None:
        """The explicit solver and its settings (self.solver, self.settings) and the implicit
        solver's own (self.implicit_settings)."""
        self.settings = ss = exu.SimulationSettings()
        ss.timeIntegration.verboseMode = 0
        ss.timeIntegration.adaptiveStep = False  # fixed-step RK: sensors land on the grid
        ss.timeIntegration.automaticStepSize = False
        ss.solution.file.write = False
        ss.solution.sensors.active = True
        ss.show.computationTime = False
        ss.show.statistics = False
        ss.show.globalTimers = False
        self.solver = exu.MainSolverExplicit()

        # The implicit solver's own settings (the explicit ones stay as they are).
        self.implicit_settings = si = exu.SimulationSettings()
        si.SetDictionary(ss.GetDictionary())
        ti = si.timeIntegration
        ti.solverType = exu.DynamicSolverType.GeneralizedAlpha
        ti.generalizedAlpha.spectralRadius = 1.0  # = the trapezoidal rule (see run_implicit)
        ti.adaptiveStep = True  # halve the step where Newton fails (then grow it back)

    def set_parameters(self, p: ParameterSet, gravity: bool = False,
                       rear_road: str = "as-written",
                       road: SineRoad | ProfileRoad | None = None) -> None:
        """Re-parameterise the existing system in place (no new items, no rebuild).

        The linear core is off (DELTA 0, the spec's laws) until `set_linear_core`.

        Parameters
        ----------
        p : ParameterSet
            The truck's parameters.
        gravity, rear_road : bool, str
            The model options; they must be the ones the system was built for
            (`mbs_model.truck`), else ValueError.
        road : SineRoad, ProfileRoad or None
            The road, of the kind the system was built for (a profile needs `window` > 0);
            None: the parameter set's sine.
        """
        if (gravity, rear_road) != (self.gravity, self.rear_road):
            raise ValueError(f"this system was built for gravity={self.gravity}, "
                             f"rear_road={self.rear_road!r}; got gravity={gravity}, "
                             f"rear_road={rear_road!r}")
        if isinstance(road, ProfileRoad) != bool(self.window):
            raise ValueError(f"this system was built for "
                             f"{'a sampled road profile' if self.window else 'the sine road'}; "
                             f"got {'the sine road' if road is None else road.kind}")
        mbs = self.mbs
        self.mass = p.m
        mbs.SetObjectParameter(self.o_body, "mass", p.m)
        mbs.SetObjectParameter(self.o_body, "inertia", p.J)
        mbs.SetObjectParameter(self.o_front, "mass", p.m_f)
        mbs.SetObjectParameter(self.o_rear, "mass", p.m_r)
        mbs.SetObjectParameter(self.o_front, "referencePosition", [-p.a, 0.0, 0.0])
        mbs.SetObjectParameter(self.o_rear, "referencePosition", [p.b, 0.0, 0.0])
        mbs.SetMarkerParameter(self.m_body_front, "localPosition", [-p.a, 0.0, 0.0])
        mbs.SetMarkerParameter(self.m_body_rear, "localPosition", [p.b, 0.0, 0.0])
        for load, mass in zip(self.weights, (p.m, p.m_f, p.m_r)):
            mbs.SetLoadParameter(load, "load", -mass * G)
        self.params = p
        self._set_values(law_values(p, self.gravity, self.rear_road, road=road))
        if self.window:
            self.roads.set_road(road, p.v_ms, p.L)

    def set_linear_core(self, linear_core: float) -> None:
        """Change the linear core DELTA (m, m/s) of the current parameters in place (no
        rebuild); ValueError if a law with an exponent below 1 has no core in this system."""
        self._check_core(linear_core)
        self._set_values(core_values(self.params, self.gravity, linear_core))

    def _check_core(self, linear_core: float) -> None:
        missing = [n for _, n in POWER_LAWS if self.params[n] < 1.0 and n not in self.cores]
        if linear_core > 0 and missing:
            raise ValueError(f"linear_core = {linear_core:g}: this system's laws of "
                             f"{', '.join(missing)} have no linear core (build it with "
                             f"cores={tuple(missing)!r})")

    def _set_values(self, values: dict[str, float]) -> None:
        for name, value in values.items():
            if self.user_functions == "symbolic":
                self.P[name].SetValue(value)
            else:
                self.P[name] = value

    def run(self, method: str, h: float, t_end: float, dt: float,
            end_of_step_accelerations: bool = False):
        """Integrate from rest with a fixed step; sensors every dt.

        x_m'' at the samples: from the suspension force sensors (default), or from the body
        node's acceleration sensor with Exudyn's end-of-step RHS evaluation (one more per step);
        both are the acceleration at the sample's state and agree to round-off.

        Parameters
        ----------
        method : str
            "RK44" or "RK67" (METHODS).
        h, t_end, dt : float
            The step, which must divide dt, the record's end and the output step (s).
        end_of_step_accelerations : bool
            x_m'' from the acceleration sensor instead of the forces.

        Returns
        -------
        tuple
            (t, states (n, 8), x_m'' (n,), steps, function_evaluations, wall_s).

        Raises
        ------
        SolveFailed
            With the reason (Diverged: a non-finite result, a smaller step may do).
        """
        ss = self.settings
        ss.timeIntegration.solverType = METHODS[method]
        ss.timeIntegration.endTime = t_end
        ss.timeIntegration.numberOfSteps = int(round(t_end / h))
        ss.solution.sensors.writePeriod = dt
        ss.timeIntegration.explicit.computeEndOfStepAccelerations = end_of_step_accelerations
        if self.window:
            self.roads.begin(h)
        start = time.perf_counter()
        try:
            self.mbs.Assemble()  # picks up the changed masses; well under 1 ms
            success = self.solver.SolveSystem(self.mbs, ss)
        except (KeyboardInterrupt, SystemExit) as exc:
            raise KeyboardInterrupt(str(exc)) from exc  # an interrupt, never a failed run
        except Exception as exc:  # exudyn.SolverError and friends: a reason, not a traceback
            # Exudyn wraps an interrupt raised inside its solve (SystemError "returned a
            # result with an exception set", or an error of a Python user function) with the
            # interrupt as its cause: that is still an interrupt.
            if isinstance(exc.__cause__ or exc.__context__, (KeyboardInterrupt, SystemExit)):
                raise KeyboardInterrupt(str(exc.__cause__ or exc.__context__)) from exc
            raise SolveFailed(f"Exudyn {method} h={h:g}: {type(exc).__name__}: "
                              f"{str(exc).strip() or 'no message'}") from None
        wall = time.perf_counter() - start
        steps = int(ss.timeIntegration.numberOfSteps)  # fixed step: all of them, once successful
        if not success:
            raise SolveFailed(f"Exudyn {method} h={h:g} stopped at t = "
                              f"{self.solver.it.currentTime:.6g} s: "
                              f"{self.solver.GetErrorString().strip() or 'no message'}")
        t, states, acc = self._samples(t_end, dt, f"Exudyn {method} h={h:g}",
                                       end_of_step_accelerations)
        evaluations = steps * (self.solver.GetNumberOfStages() + end_of_step_accelerations)
        return t, states, acc, steps, evaluations, wall

    def run_implicit(self, h: float, t_end: float, dt: float, linear_core: float):
        """Integrate from rest with Exudyn's implicit trapezoidal rule and Newton.

        The trapezoidal rule is generalized-alpha with spectral radius 1 (no numerical
        damping: smaller radii made the step error erratic). Modified Newton with the
        numerical Jacobian of the user-function connectors; its difference quotient must
        stay inside the linear core (DELTA down to 1e-8 m/s), so its epsilon is at most
        1e-3 * DELTA * max(1e-4, |q|) (with Exudyn's default Newton failed step after step
        there; the figures: docs/mbs.md, the stiff path). Where Newton fails anyway Exudyn
        halves the step (adaptiveStep) and recovers.

        Parameters
        ----------
        h, t_end, dt : float
            The first step, the record's end and the output step (s).
        linear_core : float
            The DELTA the laws are set to (`set_linear_core`), for Newton's epsilon.

        Returns
        -------
        tuple
            (t, states (n, 8), x_m'' (n,), steps, function_evaluations, wall_s) as `run`,
            function_evaluations = Newton iterations.

        Raises
        ------
        SolveFailed
            With the reason (Diverged for a non-finite result).
        """
        ss = self.implicit_settings
        ti = ss.timeIntegration
        ti.endTime = t_end
        ti.numberOfSteps = int(round(t_end / h))
        ss.solution.sensors.writePeriod = dt
        epsilon = ti.newton.numericalDifferentiation
        epsilon.relativeEpsilon = min(1e-7, 1e-3 * linear_core) if linear_core > 0 else 1e-7
        epsilon.minimumCoordinateSize = 1e-4 if linear_core > 0 else 1e-2
        label = f"Exudyn implicit trapezoidal h={h:g}"
        solver = exu.MainSolverImplicitSecondOrder()  # a fresh one per run: 20 us
        if self.window:
            self.roads.begin(h)
        success, steps, wall = self._solve_intervals(solver, ss, t_end, dt, label)
        if not success:
            raise SolveFailed(f"{label} stopped at t = {solver.it.currentTime:.6g} s: "
                              f"{solver.GetErrorString().strip() or 'no message'}")
        t, states, acc = self._samples(t_end, dt, label, False)
        return t, states, acc, steps, int(solver.it.newtonStepsCount), wall

    def _solve_intervals(self, solver, ss, t_end: float, dt: float, label: str):
        """Solve each output interval to its end (SolveSteps up to k*dt), so the samples land
        on the grid: (success, steps, wall_s). An interrupt propagates; any other exception
        is SolveFailed with the reason."""
        steps = 0
        start = time.perf_counter()
        try:
            self.mbs.Assemble()
            success = solver.InitializeSolver(self.mbs, ss)
            for k in range(1, int(round(t_end / dt)) + 1):
                if not success:
                    break
                solver.it.endTime = k * dt
                success = solver.SolveSteps(self.mbs, ss)
                steps += solver.it.currentStepIndex - 1  # counts from 1 in each call
            solver.FinalizeSolver(self.mbs, ss)
        except Exception as exc:  # exudyn.SolverError and friends: a reason, not a traceback
            interrupt = exc.__cause__ or exc.__context__
            if isinstance(interrupt, (KeyboardInterrupt, SystemExit)):
                # Ctrl-C during a solve arrives as a SystemError caused by the KeyboardInterrupt
                # (measured): an interrupt, not a failed run
                raise interrupt from None
            raise SolveFailed(f"{label}: {type(exc).__name__}: "
                              f"{str(exc).strip() or 'no message'}") from None
        return success, steps, time.perf_counter() - start

    def _samples(self, t_end: float, dt: float, label: str, end_of_step_accelerations: bool):
        """(t, states, x_m'') at the output grid from the sensors; SolveFailed if off the grid.

        A run that ends each output interval exactly on the grid may store one more sample
        a step before a grid time (the implicit solver): only the grid samples are kept."""
        data = {k: self.mbs.GetSensorStoredData(s) for k, s in self.sensors.items()}
        t = data["body_q"][:, 0]
        n_expected = int(round(t_end / dt)) + 1
        on_grid = np.flatnonzero(np.abs(t - np.round(t / dt) * dt) <= 1e-9)
        _, first = np.unique(np.round(t[on_grid] / dt), return_index=True)
        rows = on_grid[first]
        if rows.size != n_expected or not np.allclose(t[rows], np.arange(n_expected) * dt,
                                                      rtol=0, atol=1e-9):
            raise SolveFailed(f"sensor samples are off the output grid ({rows.size} of "
                              f"{t.size} samples on it, expected {n_expected}; {label})")
        data = {k: v[rows] for k, v in data.items()}
        t = data["body_q"][:, 0]
        # columns: body (t, x, y, phi), axle (t, q)
        states = np.column_stack([data["body_q"][:, 2], data["body_q"][:, 3],
                                  data["front_q"][:, 1], data["rear_q"][:, 1],
                                  data["body_v"][:, 2], data["body_v"][:, 3],
                                  data["front_v"][:, 1], data["rear_v"][:, 1]])
        if end_of_step_accelerations:
            acc = data["body_a"][:, 2].copy()
        else:  # the body's equation of motion: m x_m'' = -F_sf - F_sr (+ weight); columns t, x, y
            weight = -self.mass * G if self.gravity else 0.0
            with np.errstate(invalid="ignore", over="ignore"):  # an unstable step: inf - inf,
                # reported as Diverged just below (a numpy warning would reach a quiet run)
                acc = (weight - data["front_force"][:, 2] - data["rear_force"][:, 2]) / self.mass
        if not (np.all(np.isfinite(states)) and np.all(np.isfinite(acc))):
            bad = np.flatnonzero(~np.isfinite(acc) | ~np.all(np.isfinite(states), axis=1))[0]
            raise Diverged(f"non-finite state or acceleration at t = {t[bad]:.6g} s ({label})")
        return t.copy(), states, acc
