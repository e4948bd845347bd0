"""The tutorial notebook (docs/tutorial.ipynb) and the plans of both sessions
(docs/teaching-plan.md), written from this module by the teaching command; the notebook is
then run in place. Each exercise: what to build, a solution cell (tagged "solution", with
the hand-out's cell in its metadata "student"), a check cell from `compare.studies.workshop`.
"""

from __future__ import annotations

import json
import uuid
from pathlib import Path

from firetruck_core.files import write_text

PLAN = "teaching-plan.md"
LECTURE = [  # (minutes, part) of docs/teaching.ipynb: its own "Plan" says the same
    (5, "goals and set-up"), (22, "1 the multibody model step by step: the quarter car, "
     "then the truck (free-body sketches, items, both runs)"),
    (10, "2 where the two models differ, the verification ladder"), (8, "3 more of the motion"),
    (9, "4 frequencies and modes"), (8, "5 a small sensitivity study"),
    (13, "6 exercises 1-4 (predict, then check)"),
    (8, "7 a constrained pair: the pendulum on a cart (a DAE), exercise 5"),
    (5, "8 which approach when"), (2, "summary")]
TUTORIAL = [  # (minutes, part) of docs/tutorial.ipynb
    (5, "set-up: the lecture's quarter car as a function"),
    (25, "exercise 1: tire damping in the ODE and in the Exudyn build"),
    (20, "exercise 2: gravity with LoadCoordinate, the static equilibrium"),
    (25, "exercise 3: a cab on two mounts, a second rigid body (heave and pitch)"),
    (10, "exercise 4: predict the wheel hop, compare with compare.modes"),
    (5, "wrap-up: what each check compared with")]

SETUP = 'import math\nimport sys\nfrom pathlib import Path\n\nimport compare\n\n# the quarter car lives in the clone\'s examples/ folder, not in the installed package\nEXAMPLES = Path(compare.__file__).resolve().parent.parent / "examples"\nif str(EXAMPLES) not in sys.path:\n    sys.path.insert(0, str(EXAMPLES))\n\nimport exudyn as exu\nimport numpy as np\nfrom exudyn.itemInterface import (LoadCoordinate, MarkerBodyPosition, MarkerNodeCoordinate,\n                                  Node1D, NodePointGround, NodeRigidBody2D,\n                                  ObjectConnectorCartesianSpringDamper,\n                                  ObjectConnectorCoordinateSpringDamper, ObjectMass1D,\n                                  ObjectRigidBody2D, SensorNode)\nfrom scipy.integrate import solve_ivp\n\nfrom compare.studies import workshop\n\nq = workshop.quarter_car()  # the lecture\'s quarter car: m_s, m_u, k_s, s, c_s, d, k_t, A, ...\nomega = 2 * math.pi * q["v"] / q["lambda"]\nt = workshop.T  # 0-5 s every 0.01 s: every exercise\'s record\n\n\ndef law(k, n, x):  # k sgn(x) |x|**n\n    return k * math.copysign(abs(x) ** n, x)\n\n\ndef suspension(mbs, t, itemNumber, D, dD, stiffness, damping, offset):\n    return law(q["k_s"], q["s"], D) + law(q["c_s"], q["d"], dD)\n\n\ndef tire(mbs, t, itemNumber, D, dD, stiffness, damping, offset):\n    return q["k_t"] * (D - q["A"] * math.sin(omega * t))\n\n\nUP = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]  # a mass\'s coordinate along y\n\n\ndef build(tire_law=tire, initial=(0.0, 0.0)):\n    # The lecture\'s quarter car in Exudyn (part 1.2), not yet assembled: returns the\n    # container, the system, its markers, nodes and bodies by name. The sprung mass\'s\n    # coordinate points up (global y), so a position marker on it sees z_s as a height.\n    SC = exu.SystemContainer()\n    mbs = SC.AddSystem()\n    ground = mbs.AddNode(NodePointGround())\n    n_s = mbs.AddNode(Node1D(initialCoordinates=[initial[0]]))\n    n_u = mbs.AddNode(Node1D(initialCoordinates=[initial[1]]))\n    sprung = mbs.AddObject(ObjectMass1D(nodeNumber=n_s, mass=q["m_s"], referenceRotation=UP))\n    mbs.AddObject(ObjectMass1D(nodeNumber=n_u, mass=q["m_u"]))\n    m_g, m_s, m_u = (mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=0))\n                     for n in (ground, n_s, n_u))\n    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_u, m_s],\n                                                        springForceUserFunction=suspension))\n    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_g, m_u],\n                                                        springForceUserFunction=tire_law))\n    return (SC, mbs, {"ground": m_g, "sprung": m_s, "wheel": m_u}, {"sprung": n_s, "wheel": n_u},\n            {"sprung": sprung})\n\n\ndef solve(mbs, node, h=0.001):\n    # Assemble, run RK44 at step h over the record, return the node\'s accelerations on t\n    # (one column per coordinate; one coordinate: a 1-D array).\n    sensor = mbs.AddSensor(SensorNode(nodeNumber=node, storeInternal=True,\n                                      outputVariableType=exu.OutputVariableType.Coordinates_tt))\n    mbs.Assemble()\n    settings = exu.SimulationSettings()\n    settings.timeIntegration.endTime = t[-1]\n    settings.timeIntegration.numberOfSteps = round(t[-1] / h)\n    settings.timeIntegration.verboseMode = 0\n    settings.solution.sensors.writePeriod = 0.01\n    settings.solution.file.write = False\n    exu.SolveDynamic(mbs, settings, solverType=exu.DynamicSolverType.RK44)\n    acceleration = mbs.GetSensorStoredData(sensor)[:, 1:]\n    return acceleration[:, 0] if acceleration.shape[1] == 1 else acceleration\n'

EXERCISES = [
    ("Exercise 1: tire damping, in the ODE and in the Exudyn build", (
        "The quarter car's tire is a spring only. Add a tire damper `c_t = workshop.C_T` "
        "(N s/m): the tire force becomes `F_t = k_t (z_u - z) + c_t (z_u' - z')`. Write it "
        "into an ODE (solved with DOP853, `rtol=1e-10`) and into the Exudyn build (a tire "
        "user function for `build(tire_law=...)`), and give both `z_s''` on `t`."),
     '''def rhs(time, y):
    z_s, z_u, v_s, v_u = y
    F_s = law(q["k_s"], q["s"], z_s - z_u) + law(q["c_s"], q["d"], v_s - v_u)
    F_t = (q["k_t"] * (z_u - q["A"] * math.sin(omega * time))
           + workshop.C_T * (v_u - q["A"] * omega * math.cos(omega * time)))  # SOLUTION
    return [v_s, v_u, -F_s / q["m_s"], (F_s - F_t) / q["m_u"]]


sol = solve_ivp(rhs, (0.0, t[-1]), [0.0] * 4, method="DOP853", t_eval=t, rtol=1e-10, atol=1e-12)
ode_series = np.array([rhs(ti, yi)[2] for ti, yi in zip(sol.t, sol.y.T)])


def damped_tire(mbs, time, itemNumber, D, dD, stiffness, damping, offset):
    u, du = q["A"] * math.sin(omega * time), q["A"] * omega * math.cos(omega * time)
    return q["k_t"] * (D - u) + workshop.C_T * (dD - du)  # SOLUTION: D - u is the deflection


SC1, mbs1, markers, nodes, bodies = build(damped_tire)
exudyn_series = solve(mbs1, nodes["sprung"])''',
     '''ode_series = ...     # z_s'' on t from your ODE with the tire damper
exudyn_series = ...  # z_s'' on t from build(tire_law=your_damped_tire), solve(...)''',
     "ok, text = workshop.check_tire_damping(ode_series, exudyn_series)"),
    ("Exercise 2: gravity with LoadCoordinate, and the static equilibrium", (
        "Weigh both masses: a `LoadCoordinate(markerNumber=..., load=-m g)` on each mass's "
        "coordinate marker (`g = workshop.G`). Then find where the car comes to rest: "
        "`exu.SolveStatic` (Newton) from a starting guess with the springs deflected (at "
        "zero deflection a power law with `s > 1` has zero slope, and Newton cannot start "
        "there: `build(initial=(z_s0, z_u0))`). Give the heights `z_s`, `z_u` (m, from the "
        "unloaded position). Before you run it: which spring carries which weight?"),
     '''z_u0 = -(q["m_s"] + q["m_u"]) * workshop.G / q["k_t"]  # a guess: the tire carries both
SC2, mbs2, markers, nodes, bodies = build(initial=(z_u0 - 0.05, z_u0))
for name, mass in (("sprung", q["m_s"]), ("wheel", q["m_u"])):  # SOLUTION
    mbs2.AddLoad(LoadCoordinate(markerNumber=markers[name], load=-mass * workshop.G))
mbs2.Assemble()
static = exu.SimulationSettings()
static.staticSolver.verboseMode = 0
static.solution.file.write = False  # keep everything in memory
static.staticSolver.newton.relativeTolerance = 1e-12
exu.SolveStatic(mbs2, static)
z_s, z_u = (float(mbs2.GetNodeOutput(nodes[n], exu.OutputVariableType.Coordinates))
            for n in ("sprung", "wheel"))''',
     '''z_s = ...  # the sprung mass's height at rest under gravity [m]
z_u = ...  # the wheel's''',
     "ok, text = workshop.check_static_equilibrium(z_s, z_u)"),
    ("Exercise 3: a cab on two mounts, a second rigid body", (
        "Put a cab on the sprung mass: a rigid body that heaves and pitches "
        "(`workshop.CAB`: mass `m_c`, pitch inertia `J_c` about its centre of mass), on a "
        "front mount `a_f` ahead of its centre (`k_cf`, `c_cf`) and a rear mount `a_r` "
        "behind it (`k_cr`, `c_cr`), both linear and vertical. In Exudyn: a "
        "`NodeRigidBody2D` (x, y, theta) and an `ObjectRigidBody2D`, a `MarkerBodyPosition` "
        "at each mount's point on the cab and one on the sprung mass (`bodies[\"sprung\"]`), "
        "and per mount an `ObjectConnectorCartesianSpringDamper` with `stiffness=[0, k, 0]`, "
        "`damping=[0, c, 0]` (vertical only). Give the cab's heave and pitch accelerations on "
        "`t` (`solve(mbs, cab_node)` returns the columns x'', y'', theta''). Before you run "
        "it: why does a road that only lifts the wheel pitch the cab?"),
     '''SC3, mbs3, markers, nodes, bodies = build()
cab = workshop.CAB
n_c = mbs3.AddNode(NodeRigidBody2D(referenceCoordinates=[0.0, 0.0, 0.0]))  # SOLUTION
cab_body = mbs3.AddObject(ObjectRigidBody2D(nodeNumber=n_c, mass=cab["m_c"], inertia=cab["J_c"]))
on_sprung = mbs3.AddMarker(MarkerBodyPosition(bodyNumber=bodies["sprung"]))
for x, k, c in ((cab["a_f"], cab["k_cf"], cab["c_cf"]), (-cab["a_r"], cab["k_cr"], cab["c_cr"])):
    on_cab = mbs3.AddMarker(MarkerBodyPosition(bodyNumber=cab_body, localPosition=[x, 0.0, 0.0]))
    mbs3.AddObject(ObjectConnectorCartesianSpringDamper(
        markerNumbers=[on_sprung, on_cab], stiffness=[0.0, k, 0.0], damping=[0.0, c, 0.0]))
acceleration = solve(mbs3, n_c)
heave_series, pitch_series = acceleration[:, 1], acceleration[:, 2]''',
     '''heave_series = ...  # the cab's heave acceleration y'' on t [m/s^2]
pitch_series = ...  # its pitch acceleration theta'' on t [rad/s^2]''',
     "ok, text = workshop.check_cab(heave_series, pitch_series)"),
    ("Exercise 4: predict the wheel hop, then ask the modes", (
        "In the wheel-hop mode the axle bounces and the body hardly moves. Treat the body "
        "as standing still: the front axle `m_f` sits between the tire `k_ft` and the "
        "suspension `k_fs`. Predict the truck's front-axle hop frequency in its linear "
        "limit (all exponents 1) from `sqrt((k_t + k_s) / m_u) / (2 pi)` with the truck's "
        "parameters (`compare.parameters()`), in Hz; the check asks `compare.modes`."),
     '''import compare

truck = compare.parameters()
predicted_hz = math.sqrt((truck.k_ft + truck.k_fs) / truck.m_f) / (2 * math.pi)  # SOLUTION''',
     '''import compare

truck = compare.parameters()
predicted_hz = ...  # the front axle's hop [Hz]''',
     "ok, text = workshop.check_wheel_hop(predicted_hz)"),
]


def _cell(kind: str, text: str, **metadata) -> dict:
    cell = {"cell_type": kind, "id": uuid.uuid5(uuid.NAMESPACE_URL, text).hex[:8],
            "metadata": metadata, "source": text}
    if kind == "code":
        cell.update(execution_count=None, outputs=[])
    return cell


def _plan(rows) -> str:
    return " - ".join(f"{part} ({minutes})" for minutes, part in rows)


def notebook() -> dict:
    """The tutorial as a notebook (no outputs: the teaching command runs it)."""
    cells = [_cell("markdown", "# The workshop: build it yourself in Exudyn (90 minutes)\n\n"
                   "After the lecture ([teaching.ipynb](teaching.ipynb)) students extend its "
                   "quarter car and check each build against a reference that does not "
                   "share their code: a tight ODE solve or a closed form "
                   "(`compare.studies.workshop`). A check prints `not yet` with a hint, or "
                   "`correct` with the answer once the build agrees.\n\n"
                   f"**Plan** (minutes): {_plan(TUTORIAL)}.\n\n"
                   "The hand-out: `python -m compare.studies.teaching --student OUT.ipynb "
                   "--notebook tutorial.ipynb`."),
             _cell("code", SETUP.strip("\n"))]
    for title, task, solution, student, check in EXERCISES:
        cells += [_cell("markdown", f"### {title}\n\n{task}"),
                  _cell("code", solution, tags=["solution"], student=student),
                  _cell("code", f"{check}\nprint(f\"{title.split(':')[0].lower()}: "
                        "{'correct' if ok else 'not yet'} - {text}\")")]
    cells.append(_cell("markdown", "## Wrap-up\n\nEach check compared your build with "
                       "something that does not share its code: a tight ODE solve written "
                       "separately (exercises 1, 3), a closed form (2), the project's modes "
                       "(4). That independence is what makes agreement evidence."))
    return {"cells": cells, "metadata": {"kernelspec": {"display_name": "Python 3",
                                                        "language": "python",
                                                        "name": "python3"}},
            "nbformat": 4, "nbformat_minor": 5}


def plan_page() -> str:
    """docs/teaching-plan.md: the lecture's and the tutorial's timed plans."""
    lines = ["# Teaching plan: a 90-minute lecture and a 90-minute tutorial", "",
             "*Generated by `python -m compare.studies.teaching docs/` "
             "(`compare/studies/workshop_notebook.py`); do not edit by hand.*", ""]
    for title, page, rows in (("Lecture", "teaching.ipynb", LECTURE),
                              ("Tutorial", "tutorial.ipynb", TUTORIAL)):
        lines += [f"## {title}: [{page}]({page})", "", "| minutes | from | part |",
                  "|---|---|---|"]
        start = 0
        for minutes, part in rows:
            lines.append(f"| {minutes} | {start} | {part} |")
            start += minutes
        lines += ["", f"Total: {start} minutes.", ""]
    return "\n".join(lines)


def write(out: Path) -> list[Path]:
    """docs/tutorial.ipynb (without outputs) and docs/teaching-plan.md into `out`."""
    from compare.studies.workshop import NOTEBOOK

    out = Path(out)
    write_text(out / NOTEBOOK, json.dumps(notebook(), indent=1, ensure_ascii=False) + "\n")
    write_text(out / PLAN, plan_page())
    return [out / NOTEBOOK, out / PLAN]
