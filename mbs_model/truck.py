"""The fire truck half vehicle as an Exudyn multibody system, built once and re-parameterised.

Bodies (plane x-y, y up; the truck faces -x):
  superstructure  NodeRigidBody2D + ObjectRigidBody2D(m, J); coordinates (x, y = x_m, phi)
  front axle      Node1D + ObjectMass1D(m_f) at x = -a, its coordinate turned vertical (= x_f)
  rear axle       Node1D + ObjectMass1D(m_r) at x = +b (= x_r)
Connectors (forces are user functions implementing spec section 2 independently of
analytic_model; only the parameter values are shared):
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
                  (rear), read from a window of spline pieces (`RoadWindows`).
Gravity (option): LoadCoordinate weights on the three vertical coordinates, with every spring
evaluated at its static deflection D0 + D (firetruck_core.static_deflections), so
that the zero state is the static equilibrium, as in the analytic gravity option.

The same force-law code serves both user-function kinds: "symbolic" records it once with
exudyn.symbolic named Reals (evaluated in C++, values changed with SetValue), "python" calls it
with plain floats read from a dict at every evaluation.

Linear core (a system built with `cores`, the exponents whose laws have one): inside
|x| < DELTA each such law with exponent n < 1 is the straight line k * DELTA**(n-1) * x
through 0 that meets it at |x| = DELTA (the same DELTA for deflections, m, and rates, m/s;
laws with n >= 1 untouched), as the analytic model's
`linear_core`. DELTA and the line's slope are named values of the laws (`core_<n>`,
`slope_<n>`), changed in place by `Truck.set_linear_core` (no rebuild).

Integrators: `Truck.run` (fixed-step explicit RK) and `Truck.run_implicit` (Exudyn's implicit
trapezoidal rule with Newton, for the stiff cores of dampers with exponents below 1).
"""

from __future__ import annotations

import functools
import math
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

from firetruck_core import G, Drive, ParameterSet, static_deflections
from firetruck_core.road import ProfileRoad, SineRoad

esym = exu.symbolic
exu.config.printToConsole = False  # solver messages would otherwise reach the user's stdout

USER_FUNCTIONS = ("symbolic", "python")
METHODS = {"RK44": exu.DynamicSolverType.RK44, "RK67": exu.DynamicSolverType.RK67}
# Node1D coordinate along local x, turned to global y: the axle moves vertically.
VERTICAL = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]

# The power laws with an exponent (coefficient, exponent): the ones the linear core can change.
SPRING_LAWS = (("k_fs", "s_fs"), ("k_rs", "s_rs"), ("k_ft", "s_ft"), ("k_rt", "s_rt"))
DAMPER_LAWS = (("c_fs", "d_fs"), ("c_rs", "d_rs"))
POWER_LAWS = SPRING_LAWS + DAMPER_LAWS
# Values the force laws read; everything else is an item parameter (mass, inertia, positions).
# core_<n> / slope_<n>: the linear core of the law with exponent n (core 0 = the pure law).
LAW_NAMES = (("k_fs", "s_fs", "c_fs", "d_fs", "k_rs", "s_rs", "c_rs", "d_rs",
              "k_ft", "s_ft", "c_ft", "k_rt", "s_rt", "c_rt",
              "A", "omega", "T_d", "t_rear_on", "D0_sf", "D0_sr", "D0_tf", "D0_tr",
              "speed", "wheelbase")
             + tuple(f"{kind}_{n}" for _, n in POWER_LAWS for kind in ("core", "slope")))


MAX_LINEAR_CORE = 1e-2  # m, m/s: the analytic model's bound


class SolveFailed(Exception):
    """A run that produced no trustworthy result; the message is the reason."""


class Diverged(SolveFailed):
    """The fixed step was unstable (non-finite result): a smaller step may still succeed."""


class _PythonOps:
    """Float versions of the few functions the force laws use."""

    @staticmethod
    def sign(x):
        return (x > 0.0) - (x < 0.0)

    abs = staticmethod(abs)
    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)

    @staticmethod
    def step(t, t_on):  # 0 before t_on, 1 from t_on on
        return 0.0 if t < t_on else 1.0

    @staticmethod
    def if_then_else(condition, if_true, if_false):
        return if_true if condition else if_false


class _SymbolicOps:
    sign = staticmethod(esym.sign)
    abs = staticmethod(esym.abs)
    sin = staticmethod(esym.sin)
    cos = staticmethod(esym.cos)

    @staticmethod
    def step(t, t_on):
        return esym.IfThenElse(t < t_on, esym.Real(0.0), esym.Real(1.0))

    if_then_else = staticmethod(esym.IfThenElse)  # evaluates only the branch it takes


def _force_laws(P, ops, gravity: bool, delayed_rear: bool, cores: tuple[str, ...] = (),
                window: int = 0):
    """The four connector user functions of spec section 2, reading their values from P.

    window = 0: the sine road, u(t) = A sin(omega t); window > 0: a sampled profile, its
    spline pieces under each wheel in P["road_front"], P["road_rear"] (`RoadWindows`).

    Terms an option switches off are left out of the law when it is built (not multiplied by
    zero at every call): each operation costs time in every RK stage (the linear core's test
    and branch cost 15 % of an RK44 run, measured, so only the laws whose exponent is in
    `cores` have them: at s_fs = 0.13, DELTA 1e-6, RK44 at 62.5 us, the core on the s_fs law
    alone took 0.91x the time per step of cores on all six laws, median of 25 interleaved
    pairs, results bit-identical).
    """

    def preload(name, D):  # static deflection (gravity option) + deflection from it
        return P[name] + D if gravity else D

    def power(k, n, D):
        """k * sgn(D) * |D|**n, or inside its linear core (|D| < core_n, set by
        `Truck.set_linear_core`) the line slope_n * D that meets it at |D| = core_n."""
        law = P[k] * ops.sign(D) * ops.abs(D) ** P[n]
        if n not in cores:
            return law
        return ops.if_then_else(ops.abs(D) < P[f"core_{n}"], P[f"slope_{n}"] * D, law)

    def suspension_front(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        D_sf = preload("D0_sf", displacement[1])
        return [0.0, power("k_fs", "s_fs", D_sf) + power("c_fs", "d_fs", velocity[1]), 0.0]

    def suspension_rear(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        D_sr = preload("D0_sr", displacement[1])
        return [0.0, power("k_rs", "s_rs", D_sr) + power("c_rs", "d_rs", velocity[1]), 0.0]

    def front_tire(displacement, velocity, u, du):  # the tire law on road height u, rate du
        D_tf = preload("D0_tf", displacement) - u
        dD_tf = velocity - du
        return power("k_ft", "s_ft", D_tf) + P["c_ft"] * dD_tf

    def rear_tire(t, displacement, velocity, u, du):
        if delayed_rear:  # "zero-before-delay": no road before T_d
            on = ops.step(t, P["t_rear_on"])
            u, du = on * u, on * du
        D_tr = preload("D0_tr", displacement) - u
        dD_tr = velocity - du
        return power("k_rt", "s_rt", D_tr) + P["c_rt"] * dD_tr

    if window:  # a sampled profile: its spline pieces under each wheel (RoadWindows)
        def road_at(W, s):
            """(z, dz/ds) at distance s from the window W of pieces: a balanced tree of
            comparisons with the pieces' ends picks the piece (log2(window) of them)."""
            def piece(j):
                x = s - W[j][1]
                c0, c1, c2, c3 = (W[j][2 + i] for i in range(4))
                return c0 + x * (c1 + x * (c2 + x * c3)), c1 + x * (2.0 * c2 + 3.0 * x * c3)

            def tree(first, last):
                if first == last:
                    return piece(first)
                mid = (first + last) // 2
                below = s < W[mid][0]  # inside piece mid or before it
                (z_low, dz_low), (z_high, dz_high) = tree(first, mid), tree(mid + 1, last)
                return ops.if_then_else(below, z_low, z_high), ops.if_then_else(below, dz_low, dz_high)

            return tree(0, window - 1)

        def tire_front(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            z, dz = road_at(P["road_front"], P["speed"] * t)
            return front_tire(displacement, velocity, z, P["speed"] * dz)

        def tire_rear(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            u, dz = road_at(P["road_rear"], P["speed"] * t - P["wheelbase"])
            return rear_tire(t, displacement, velocity, u, P["speed"] * dz)

        return suspension_front, suspension_rear, tire_front, tire_rear

    def tire_front(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        A, w = P["A"], P["omega"]
        return front_tire(displacement, velocity, A * ops.sin(w * t), A * w * ops.cos(w * t))

    def tire_rear(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        A, w = P["A"], P["omega"]
        return rear_tire(t, displacement, velocity, A * ops.sin(w * (t - P["T_d"])),
                         A * w * ops.cos(w * (t - P["T_d"])))

    return suspension_front, suspension_rear, tire_front, tire_rear


def law_values(p: ParameterSet, gravity: bool, rear_road: str, linear_core: float = 0.0,
               road: SineRoad | ProfileRoad | None = None) -> dict[str, float]:
    """The values the force laws read, for one parameter set, model options and road
    (default the spec's sine)."""
    drive = Drive.of(p, rear_road, road)
    values = {n: float(p[n]) for n in LAW_NAMES if n in p}
    values["omega"] = drive.omega if isinstance(drive.road, SineRoad) else 0.0
    values["speed"], values["wheelbase"] = drive.speed, drive.wheelbase
    values["T_d"] = drive.delay
    values["t_rear_on"] = values["T_d"] if rear_road == "zero-before-delay" else -1.0
    values.update(core_values(p, gravity, linear_core))
    return values


def core_values(p: ParameterSet, gravity: bool, linear_core: float) -> dict[str, float]:
    """The law values that depend on the linear core DELTA: each law with exponent n < 1 is
    the line k * DELTA**(n - 1) * D inside |D| < DELTA (laws with n >= 1 keep core 0, so
    they are never replaced), and the static deflections of the gravity option with it."""
    if not (math.isfinite(linear_core) and 0.0 <= linear_core <= MAX_LINEAR_CORE):
        raise ValueError(f"linear_core = {linear_core!r} must be in [0, {MAX_LINEAR_CORE:g}] "
                         "(m, m/s)")
    values = {}
    for k, n in POWER_LAWS:
        core = linear_core if p[n] < 1.0 else 0.0
        values[f"core_{n}"] = core
        values[f"slope_{n}"] = p[k] * core ** (p[n] - 1.0) if core > 0.0 else 0.0
    D0 = static_deflections(p, linear_core) if gravity else (0.0, 0.0, 0.0, 0.0)
    values.update(zip(("D0_sf", "D0_sr", "D0_tf", "D0_tr"), map(float, D0)))
    return values


def core_frequency(p: ParameterSet, linear_core: float) -> float:
    """The highest angular frequency (rad/s) of a spring law's linear core, 0 if none.

    Inside its core a spring with exponent n < 1 is linear with slope S = k * DELTA**(n-1);
    on the mass it moves, mu, it oscillates at sqrt(S / mu): a tire moves its axle, a
    suspension the axle against the body's mass at the attachment point, 1 / (1/m + a**2/J)
    at the front (b at the rear), so mu is their reduced mass."""
    if linear_core <= 0.0:
        return 0.0

    def reduced(m1, m2):
        return m1 * m2 / (m1 + m2)

    body_front = 1.0 / (1.0 / p.m + p.a ** 2 / p.J)
    body_rear = 1.0 / (1.0 / p.m + p.b ** 2 / p.J)
    masses = {"s_fs": reduced(p.m_f, body_front), "s_rs": reduced(p.m_r, body_rear),
              "s_ft": p.m_f, "s_rt": p.m_r}
    return max((math.sqrt(p[k] * linear_core ** (p[n] - 1.0) / masses[n])
                for k, n in SPRING_LAWS if p[n] < 1.0), default=0.0)


# A sampled road inside the tire laws. Exudyn's symbolic expressions index a vector by an
# integer constant only, so a law cannot look up the spline piece under its wheel. Instead a
# Python pre-step function (Exudyn calls it once per step with the step's end time; measured
# 0.25 us per call) keeps per wheel a window of consecutive spline pieces, from the one
# under the wheel at the step's start on, each in a named vector, and the law picks its piece
# by comparing s with the pieces' ends: every RK stage and Newton iteration reads the exact
# spline (firetruck_core.ProfileRoad.coefficients), and the vectors change only when the
# wheel runs off its window (every few steps). One vector per piece: in Exudyn 1.13.6 a
# recorded expression that reads an element of a named vector of more than 6 entries
# crashes the process (free(): invalid pointer, measured), one of 6 works.
PIECE = 6  # numbers per piece: end, base, c0, c1, c2, c3 (z = c0 + c1 x + ..., x = s - base)
MIN_WINDOW = 4  # pieces: one step at 2.5 ms and 60 m/s on a 0.05 m profile touches 4


def window_size(road: SineRoad | ProfileRoad, speed: float, h_max: float) -> int:
    """Pieces per wheel window for steps up to h_max (s) at `speed` (m/s); 0 on the sine road.

    A power of two (a balanced comparison tree), at least the pieces one step can touch."""
    if isinstance(road, SineRoad):
        return 0
    need = math.ceil(speed * h_max / road.spacing) + 1
    size = MIN_WINDOW
    while size < need:
        size *= 2
    return size


@functools.lru_cache(maxsize=4)
def _pieces(road: ProfileRoad, size: int) -> list[list[float]]:
    """The extended profile's pieces as rows (end, base, c0, c1, c2, c3), padded by `size`
    copies of the last so that a window from any piece fits; once per road and window size
    (~16 MB for a generated road, shared by the systems)."""
    n = road.z.size
    table = np.zeros((n + 1 + size, PIECE))
    knots = road.start + road.spacing * np.arange(n)
    table[0] = (road.start, road.start, road.z[0], 0.0, 0.0, 0.0)
    table[1:n, 0], table[1:n, 1], table[1:n, 2:] = knots[1:], knots[:-1], road.coefficients
    table[n:] = (math.inf, road.end, float(road.elevation(road.end)), 0.0, 0.0, 0.0)
    return table.tolist()


class RoadWindows:
    """The spline pieces under the two wheels, kept current by Exudyn's pre-step function.

    Pieces of the extended profile: 0 = flat before its start (z of the first sample),
    1 .. n-1 = the spline's intervals, n = flat after its end (z of the last sample), as
    firetruck_core.ProfileRoad evaluates it. A window of `size` pieces starts at the piece
    under the wheel at the earliest time the step can need, min(previous step's end,
    t - h); it is moved when the wheel reaches the end of its last piece."""

    def __init__(self, size: int, vectors: dict, symbolic: bool):
        self.size, self.vectors, self.symbolic = size, vectors, symbolic
        self.h = self.t_prev = self.t_valid = 0.0

    def set_road(self, road: ProfileRoad, speed: float, wheelbase: float) -> None:
        self.speed, self.offsets = speed, {"road_front": 0.0, "road_rear": wheelbase}
        self.table = _pieces(road, self.size)
        self.start, self.spacing, self.n = road.start, road.spacing, road.z.size

    def piece(self, s: float) -> int:
        if s < self.start:
            return 0
        return min(int((s - self.start) / self.spacing) + 1, self.n)

    def begin(self, h: float) -> None:
        """Before a run with steps up to h from t = 0 (the solver evaluates t = 0 first)."""
        need = math.ceil(self.speed * h / self.spacing) + 1
        if need > self.size:
            raise SolveFailed(f"a step of {h:g} s at {self.speed:g} m/s crosses {need} pieces of "
                              f"the {self.spacing:g} m road profile; this system's window holds "
                              f"{self.size} (built for smaller steps)")
        self.h, self.t_prev = h, 0.0
        self.cover(0.0, h)

    def pre_step(self, mbs, t: float) -> bool:
        if t >= self.t_valid:
            self.cover(min(self.t_prev, t - self.h), t)
        self.t_prev = t
        return True

    def cover(self, t_low: float, t_high: float) -> None:
        """Windows that hold both wheels' pieces over [t_low, t_high]."""
        valid = math.inf
        for name, offset in self.offsets.items():
            first = self.piece(self.speed * t_low - offset)
            if self.piece(self.speed * t_high - offset) >= first + self.size:
                raise SolveFailed(f"a step to t = {t_high:g} s crosses more than {self.size} "
                                  "pieces of the road profile")
            window = self.table[first: first + self.size]
            if self.symbolic:
                for vector, piece in zip(self.vectors[name], window):
                    vector.SetVector(piece)
            else:
                self.vectors[name] = window
            end = window[-1][0]  # the last piece's end
            valid = min(valid, (end + offset) / self.speed)
        self.t_valid = valid


class Truck:
    """One Exudyn system of the truck; `run()` re-parameterises it in place and integrates."""

    def __init__(self, user_functions: str = "symbolic", gravity: bool = False,
                 rear_road: str = "as-written", cores: tuple[str, ...] = (), window: int = 0):
        if user_functions not in USER_FUNCTIONS:
            raise ValueError(f"user_functions {user_functions!r} is not one of "
                             f"{', '.join(USER_FUNCTIONS)}")
        # The model options shape the force laws and items, so a system is built per option
        # set; `cores`: the exponents whose laws have the linear core (`set_linear_core`;
        # the others pay no test for it); `window`: 0 for the
        # sine road, else the tire laws read a sampled profile through windows of this many
        # spline pieces (`window_size`, `RoadWindows`).
        self.user_functions, self.gravity, self.rear_road = user_functions, gravity, rear_road
        unknown = set(cores) - {n for _, n in POWER_LAWS}
        if unknown:
            raise ValueError(f"cores {sorted(unknown)} are not force-law exponents")
        self.cores, self.window = tuple(cores), window
        self.mass = 1.0  # superstructure mass of the current parameters (x_m'' from forces)
        self.SC = exu.SystemContainer()
        self.mbs = mbs = self.SC.AddSystem()
        if user_functions == "symbolic":
            self.P = {n: esym.Real(n, 0.0) for n in LAW_NAMES}
            self.P.update({n: [esym.Vector(f"{n}_{j}", [0.0] * PIECE) for j in range(window)]
                           for n in ("road_front", "road_rear") if window})
            ops = _SymbolicOps
        else:
            self.P = {n: 0.0 for n in LAW_NAMES}
            ops = _PythonOps
        laws = _force_laws(self.P, ops, gravity, rear_road == "zero-before-delay", self.cores,
                           window)
        self.roads = RoadWindows(window, self.P, user_functions == "symbolic") if window else None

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

        # Marker order axle -> body: displacement = body point - axle = D_s (extension > 0).
        items = [
            (ObjectConnectorCartesianSpringDamper, [m_front, self.m_body_front], laws[0]),
            (ObjectConnectorCartesianSpringDamper, [m_rear, self.m_body_rear], laws[1]),
            (ObjectConnectorCoordinateSpringDamper, [m_ground, m_front_q], laws[2]),
            (ObjectConnectorCoordinateSpringDamper, [m_ground, m_rear_q], laws[3]),
        ]
        self._symbolic = []  # the recorded expression trees must outlive the system
        self.connectors = []
        for cls, markers, law in items:
            if user_functions == "symbolic":
                law = CreateSymbolicUserFunction(mbs, law, "springForceUserFunction",
                                                 itemTypeName=cls.__name__)
                self._symbolic.append(law)
            self.connectors.append(mbs.AddObject(cls(markerNumbers=markers,
                                                     springForceUserFunction=law)))

        # Gravity: a weight on each vertical coordinate (no load items without it: each costs
        # time in every RK stage).
        self.weights = [mbs.AddLoad(LoadCoordinate(markerNumber=m, load=0.0))
                        for m in (m_body_y, m_front_q, m_rear_q)] if gravity else []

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
        if window:
            mbs.SetPreStepUserFunction(self.roads.pre_step)
        mbs.Assemble()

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

        The model options and the road's kind must be the ones the system was built for
        (`simulate.truck`; road None = the parameter set's sine); the linear core is off
        (DELTA 0, the spec's laws) until `set_linear_core`."""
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
        """Change the linear core DELTA of the current parameters in place (no rebuild)."""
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
        """Integrate from rest with fixed step h; sensors every dt.

        x_m'' at the samples: from the suspension force sensors (default), or from the body
        node's acceleration sensor with Exudyn's end-of-step RHS evaluation (one more per step);
        both are the acceleration at the sample's state and agree to round-off.

        Returns (t, states (n, 8), x_m'' (n,), steps, function_evaluations, wall_s);
        raises SolveFailed with the reason when Exudyn fails or the result is not finite.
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
        damping): with 0.6-0.9 its RMS error under step halving was erratic, with 1 it fell
        steadily (measured at d_rs = 0.11). Modified Newton with the numerical Jacobian of
        the user-function connectors; its difference quotient must stay inside the linear
        core (DELTA down to 1e-8 m/s): with Exudyn's default epsilon (1e-7 * max(0.01, |q|))
        Newton failed step after step at DELTA = 1e-7 (a 5 s record took 400 s), with
        epsilon <= 1e-3 * DELTA * max(1e-4, |q|) it took 0.25 s. Where Newton fails anyway
        Exudyn halves the step (adaptiveStep) and recovers; each output interval is solved to
        its end (SolveSteps up to k*dt), so the samples land on the grid.

        Returns (t, states (n, 8), x_m'' (n,), steps, function_evaluations, wall_s) as `run`,
        function_evaluations = Newton iterations; raises SolveFailed with the reason.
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
        steps = 0
        if self.window:
            self.roads.begin(h)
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
        wall = time.perf_counter() - start
        if not success:
            raise SolveFailed(f"{label} stopped at t = {solver.it.currentTime:.6g} s: "
                              f"{solver.GetErrorString().strip() or 'no message'}")
        t, states, acc = self._samples(t_end, dt, label, False)
        return t, states, acc, steps, int(solver.it.newtonStepsCount), wall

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
            acc = (weight - data["front_force"][:, 2] - data["rear_force"][:, 2]) / self.mass
        if not (np.all(np.isfinite(states)) and np.all(np.isfinite(acc))):
            bad = np.flatnonzero(~np.isfinite(acc) | ~np.all(np.isfinite(states), axis=1))[0]
            raise Diverged(f"non-finite state or acceleration at t = {t[bad]:.6g} s ({label})")
        return t.copy(), states, acc
