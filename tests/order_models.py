"""Models for the order rung's tests: a linear oscillator m x'' + k x = 0, x(0) = x0, x'(0) =
0, built in Exudyn (Node1D, ObjectMass1D, a coordinate spring to ground) and solved at a
fixed step, whose exact output x(T) = x0 cos(sqrt(k/m) T) is the closed form the tests use.

- `trapezoidal`: Exudyn's implicit generalized-alpha with spectral radius 1, which is the
  trapezoidal rule (Newmark beta 1/4, gamma 1/2): formal order 2;
- `rk44`: Exudyn's explicit RK44: formal order 4;
- `oscillating`: no solver, an output whose error changes sign under each refinement
  (f(h) = 1 + (-1)^k h^2 at h = h0 / 2^k): the rung must say so, not report an order.
"""

from __future__ import annotations

import math

T_END = 0.3  # s: x(T) = x0 cos(2 pi 0.3) is far from zero and from its extremes


class Oscillator:
    """x(T_END) of the oscillator in Exudyn at fixed step h (see the module docstring)."""

    parameters = {"m": 1.0, "k": (2 * math.pi) ** 2, "x0": 0.1}

    def __init__(self, solver: str, h: float, formal_order: float):
        self.solver, self.h, self.formal_order = solver, h, formal_order
        self.name = f"oscillator {solver} h={h:g}"

    def refine(self, r: int) -> "Oscillator":
        return Oscillator(self.solver, self.h / r, self.formal_order)

    def __call__(self, point: dict) -> float:
        import exudyn as exu
        from exudyn.itemInterface import (MarkerNodeCoordinate, Node1D, NodePointGround,
                                          ObjectConnectorCoordinateSpringDamper, ObjectMass1D)

        exu.config.printToConsole = False
        sc = exu.SystemContainer()
        mbs = sc.AddSystem()
        ground = mbs.AddNode(NodePointGround())
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0],
                                  initialCoordinates=[point["x0"]],
                                  initialVelocities=[0.0]))
        mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=point["m"]))
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
            markerNumbers=[mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0)),
                           mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))],
            stiffness=point["k"], damping=0.0))
        mbs.Assemble()
        ss = exu.SimulationSettings()
        ti = ss.timeIntegration
        ti.endTime = T_END
        ti.numberOfSteps = round(T_END / self.h)
        ti.verboseMode = 0
        ti.adaptiveStep = False
        ti.automaticStepSize = False
        ss.solution.file.write = False  # (nothing written beside the test)
        if self.solver == "rk44":
            solver_type = exu.DynamicSolverType.RK44
        else:
            solver_type = exu.DynamicSolverType.GeneralizedAlpha
            ti.generalizedAlpha.spectralRadius = 1.0  # the trapezoidal rule
            ti.newton.relativeTolerance = 1e-14
            ti.newton.absoluteTolerance = 1e-14
        exu.SolveDynamic(mbs, ss, solverType=solver_type)
        return float(mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates))


def exact(point: dict) -> float:
    """x(T_END), the closed form."""
    return point["x0"] * math.cos(math.sqrt(point["k"] / point["m"]) * T_END)


trapezoidal = Oscillator("trapezoidal", 0.005, 2.0)  # GCI 4e-5: within the default 1e-4
rk44 = Oscillator("rk44", 0.01, 4.0)


class Oscillating:
    """f(h) = 1 + (-1)^k h^2 (h = h0 / 2^k): an error that changes sign at each refinement."""

    parameters = {"a": 1.0}
    formal_order = 2.0

    def __init__(self, k: int = 0):
        self.k = k
        self.name = f"oscillating k={k}"

    def refine(self, r: int) -> "Oscillating":
        return Oscillating(self.k + round(math.log2(r)))

    def __call__(self, point: dict) -> float:
        h = 0.1 / 2 ** self.k
        return point["a"] * (1 + (-1) ** self.k * h ** 2)


oscillating = Oscillating()
