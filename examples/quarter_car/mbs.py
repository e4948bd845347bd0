"""The quarter car as an Exudyn multibody system, built once per process and re-parameterised.

Items (the coordinate of each Node1D turned vertical, + up; zero = unloaded springs)::

    sprung mass     Node1D + ObjectMass1D(m_s)                 q_s = z_s
    unsprung mass   Node1D + ObjectMass1D(m_u)                 q_u = z_u
    ground          NodePointGround (its coordinate 0 is the road's datum)
    suspension      ObjectConnectorCoordinateSpringDamper, unsprung -> sprung coordinate:
                    displacement q_s - q_u = D, velocity D'
    tire            ObjectConnectorCoordinateSpringDamper, ground -> unsprung coordinate:
                    displacement q_u

Both connectors get their force from a `springForceUserFunction` written here, not
imported from the ODE (two independent implementations of the same laws):

    suspension  k_s sgn(D) |D|**s + c_s sgn(D') |D'|**d
    tire        k_t (q_u - A sin(omega t)),  omega = 2 pi v / lambda

The road is a function of time inside the tire's law: explicit solvers silently ignore a
prescribed-coordinate constraint (the road would vanish and the run "succeed"), a force
law they cannot drop. The laws are symbolic user functions (`exudyn.symbolic`, evaluated
in C++) reading named values (`esym.Real`) that each run sets with `SetValue`; the masses
are item parameters. One SystemContainer serves every run of the process: fresh ones
per run leak memory with symbolic user functions. Gravity: a `LoadCoordinate` weight on
each mass (0 N without it).

Integrator: fixed-step RK44, step h = the model's `accuracy`; the sensors land on the
output grid because h divides its interval. z_s'' follows from the sprung mass's
equation of motion, m_s z_s'' = -F_s (- m_s g), with F_s read at each sample by a force
sensor of the suspension connector (its law at the sample's state): a node's
acceleration sensor would read 0 at t = 0, where explicit solvers compute none.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import exudyn as exu
import numpy as np
from exudyn.advancedUtilities import CreateSymbolicUserFunction
from exudyn.itemInterface import (LoadCoordinate, MarkerNodeCoordinate, Node1D,
                                  NodePointGround, ObjectConnectorCoordinateSpringDamper,
                                  ObjectMass1D, SensorObject)

from .system import DT, G, T_END, ModelProtocol, full_point, output_grid, road_frequency

esym = exu.symbolic
exu.config.printToConsole = False  # solver messages would otherwise reach the user's stdout

# Node1D's coordinate is along the body's local x; this rotation turns it to global y (up).
VERTICAL = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
LAW_NAMES = ("k_s", "s", "c_s", "d", "k_t", "A", "omega")  # the values the laws read


class SolveFailed(RuntimeError):
    """Exudyn failed or returned a non-finite result (the message says why)."""


class QuarterCarSystem:
    """One Exudyn system of the quarter car; `run` re-parameterises it in place and integrates.

    Parameters
    ----------
    None

    Example
    -------
    >>> system = QuarterCarSystem()
    >>> t, a_s = system.run(full_point({}), masses=(400.0, 45.0), gravity=False,
    ...                     h=1e-3, t_end=1.0, dt=0.01)
    >>> t.size
    101
    """

    def __init__(self):
        self.SC = exu.SystemContainer()
        self.mbs = mbs = self.SC.AddSystem()
        P = self.P = {name: esym.Real(name, 0.0) for name in LAW_NAMES}

        def suspension(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            D, dD = displacement, velocity  # q_s - q_u and its rate
            return (P["k_s"] * esym.sign(D) * esym.abs(D) ** P["s"]
                    + P["c_s"] * esym.sign(dD) * esym.abs(dD) ** P["d"])

        def tire(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            return P["k_t"] * (displacement - P["A"] * esym.sin(P["omega"] * t))

        n_ground = mbs.AddNode(NodePointGround())
        n_s = mbs.AddNode(Node1D())
        n_u = mbs.AddNode(Node1D())
        self.o_s = mbs.AddObject(ObjectMass1D(nodeNumber=n_s, mass=1.0,
                                              referencePosition=[0.0, 0.5, 0.0],
                                              referenceRotation=VERTICAL))
        self.o_u = mbs.AddObject(ObjectMass1D(nodeNumber=n_u, mass=1.0,
                                              referenceRotation=VERTICAL))
        m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
        m_s = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_s, coordinate=0))
        m_u = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_u, coordinate=0))

        # A coordinate spring-damper's displacement is q(marker 1) - q(marker 0); its force
        # pulls marker 1 back (-F) and marker 0 along (+F).
        self._laws = []  # the recorded expression trees must outlive the system
        connectors = []
        for markers, law in (([m_u, m_s], suspension), ([m_ground, m_u], tire)):
            law = CreateSymbolicUserFunction(mbs, law, "springForceUserFunction",
                                             itemTypeName="ObjectConnectorCoordinateSpringDamper")
            self._laws.append(law)
            connectors.append(mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
                markerNumbers=markers, springForceUserFunction=law)))
        self.suspension, self.tire = connectors

        self.weights = [mbs.AddLoad(LoadCoordinate(markerNumber=m, load=0.0))
                        for m in (m_s, m_u)]
        self.sensor = mbs.AddSensor(SensorObject(
            objectNumber=self.suspension, outputVariableType=exu.OutputVariableType.Force,
            storeInternal=True, writeToFile=False))
        mbs.Assemble()

        self.settings = ss = exu.SimulationSettings()
        ti = ss.timeIntegration
        ti.solverType = exu.DynamicSolverType.RK44
        ti.verboseMode = 0
        ti.adaptiveStep = False  # fixed step: sensor samples on the grid
        ti.automaticStepSize = False
        ti.explicit.computeEndOfStepAccelerations = False  # z_s'' comes from the force
        ss.solution.file.write = False
        ss.solution.sensors.active = True
        ss.show.computationTime = False
        ss.show.statistics = False
        ss.show.globalTimers = False
        self.solver = exu.MainSolverExplicit()

    def run(self, p: dict, masses: tuple[float, float], gravity: bool, h: float,
            t_end: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Set the parameters and integrate from rest with RK44 at fixed step h.

        Parameters
        ----------
        p : dict
            All parameters (`system.full_point`); the masses are taken from `masses`.
        masses : (float, float)
            (m_s, m_u) in kg given to the bodies.
        gravity : bool
            Weights on both masses.
        h : float
            Step (s); dt must be a whole number of steps.
        t_end, dt : float
            The record (s).

        Returns
        -------
        (t, a_s) : tuple of ndarray
            The output grid and z_s'' on it (m/s^2).

        Raises
        ------
        SolveFailed
            When Exudyn fails, or the result is not finite or off the grid.

        Example
        -------
        See the class.
        """
        t_grid = output_grid(t_end, dt)
        per_sample = round(dt / h)
        if per_sample < 1 or abs(per_sample * h - dt) > 1e-9 * dt:
            raise ValueError(f"h = {h!r} s does not divide the sample interval dt = {dt!r} s")
        self._set(p, masses, gravity)
        ti = self.settings.timeIntegration
        ti.endTime = float(t_grid[-1])
        ti.numberOfSteps = per_sample * (t_grid.size - 1)
        self.settings.solution.sensors.writePeriod = dt
        label = f"Exudyn RK44 h={h:g}"
        try:
            self.mbs.Assemble()  # picks up the masses; the state starts from rest at zero
            success = self.solver.SolveSystem(self.mbs, self.settings)
        except Exception as exc:  # exudyn.SolverError and friends: a reason, not a traceback
            raise SolveFailed(f"{label}: {type(exc).__name__}: {exc}") from None
        if not success:
            raise SolveFailed(f"{label} stopped at t = {self.solver.it.currentTime:.6g} s: "
                              f"{self.solver.GetErrorString().strip() or 'no message'}")
        return t_grid, self._acceleration(t_grid, masses[0], gravity, label)

    def _set(self, p: dict, masses: tuple[float, float], gravity: bool) -> None:
        """The masses, the weights and the force laws' values, in place (no rebuild)."""
        mbs = self.mbs
        mbs.SetObjectParameter(self.o_s, "mass", masses[0])
        mbs.SetObjectParameter(self.o_u, "mass", masses[1])
        for load, mass in zip(self.weights, masses):
            mbs.SetLoadParameter(load, "load", -mass * G if gravity else 0.0)
        values = {name: p[name] for name in LAW_NAMES if name in p}
        values["omega"] = road_frequency(p)
        for name, value in values.items():
            self.P[name].SetValue(value)

    def _acceleration(self, t_grid: np.ndarray, m_s: float, gravity: bool,
                      label: str) -> np.ndarray:
        """z_s'' on the grid from the suspension force sensor (SolveFailed if off the grid
        or not finite)."""
        data = self.mbs.GetSensorStoredData(self.sensor)  # columns: t, F_s
        t, F_s = data[:, 0], data[:, 1]
        # The sprung mass's equation of motion, m_s z_s'' = -F_s (- m_s g), with F_s from the
        # suspension's law at each sample's state (Exudyn's explicit solvers compute no
        # acceleration at t = 0: a node's acceleration sensor reads 0 there).
        a_s = -F_s / m_s - (G if gravity else 0.0)
        if t.size != t_grid.size or not np.allclose(t, t_grid, rtol=0.0, atol=1e-9):
            raise SolveFailed(f"{label}: {t.size} sensor samples, not on the "
                              f"{t_grid.size}-sample output grid")
        if not np.all(np.isfinite(a_s)):
            raise SolveFailed(f"{label}: non-finite acceleration (unstable step?)")
        return a_s.copy()


_SYSTEM: QuarterCarSystem | None = None


def shared_system() -> QuarterCarSystem:
    """This process's one quarter-car system, built on first use.

    Returns
    -------
    QuarterCarSystem
        The same object at every call (not thread-safe: one run at a time per process).

    Example
    -------
    >>> shared_system() is shared_system()
    True
    """
    global _SYSTEM
    if _SYSTEM is None:
        _SYSTEM = QuarterCarSystem()
    return _SYSTEM


@dataclass(frozen=True)
class QuarterCarMBS(ModelProtocol):
    """The quarter car's multibody model behind the model protocol.

    Plain fields only (the Exudyn system is the process's `shared_system`), so the object
    pickles for process-pool and Dask workers.

    Parameters
    ----------
    h : float
        RK44's fixed step (s), a divisor of dt; this is the model's `accuracy`.
    t_end, dt : float
        The record: samples every dt from 0 to t_end (s).
    rms_t_start : float
        The RMS leaves out the samples before it (s); 0 = the whole record.
    gravity : bool
        Weights on both masses (they start unloaded and settle).

    Example
    -------
    >>> from quarter_car.mbs import model
    >>> round(model({}), 6)  # the RMS of z_s'' at the nominal point, m/s^2
    0.54981
    """

    h: float = 1e-3
    t_end: float = T_END
    dt: float = DT
    rms_t_start: float = 0.0
    gravity: bool = False

    @property
    def accuracy(self) -> float:
        """The accuracy setting: RK44's step h (s)."""
        return self.h

    def with_accuracy(self, accuracy: float) -> "QuarterCarMBS":
        """This model with step h = `accuracy` (s).

        Parameters
        ----------
        accuracy : float
            The new step (s), a divisor of dt.

        Returns
        -------
        QuarterCarMBS
            A new model object of the same class (this one is unchanged).

        Example
        -------
        >>> model.with_accuracy(1.25e-4).h
        0.000125
        """
        return replace(self, h=float(accuracy))

    def masses(self, p: dict) -> tuple[float, float]:
        """(m_s, m_u) in kg as the bodies get them: the parameters' values.

        Parameters
        ----------
        p : dict
            All parameters.

        Returns
        -------
        (float, float)
            The sprung and unsprung mass.

        Example
        -------
        >>> model.masses({"m_s": 400.0, "m_u": 45.0})
        (400.0, 45.0)
        """
        return p["m_s"], p["m_u"]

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
            When Exudyn fails or the result is not finite.

        Example
        -------
        >>> t, a_s = model.response({})
        >>> t.size
        1001
        """
        p = full_point(point)
        return shared_system().run(p, self.masses(p), self.gravity, self.h, self.t_end,
                                   self.dt)


model = QuarterCarMBS()
