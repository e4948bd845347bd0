"""The teaching document: the truck as equations and as a multibody system, side by side.

    python -m compare.studies.teaching docs/

writes docs/teaching.md and its figures in docs/teaching/, the measured numbers as
docs/teaching/measurements.json (the notebook docs/teaching.ipynb quotes its costs from it),
and docs/mbs-step-by-step.md: part 1 of the notebook (the cells tagged "step-by-step", with
their outputs) as a page. Every number in teaching.md is measured here when it is generated
(runs, timings, the verification ladder, the items of the built Exudyn system); the prose
around them is fixed.

    python -m compare.studies.teaching --student OUT.ipynb

writes the students' hand-out of the notebook: each solution cell (tagged "solution")
replaced by the cell a student fills in (its metadata "student"), every output cleared.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from firetruck_core.files import write_bytes, write_text
from firetruck_core.jsonio import jsonable, null_nonfinite

from compare.engine import models, truck_rungs
from compare.engine.provenance import versions
from compare.studies.teaching_figures import figures
from compare.studies.teaching_measure import ROOT, measure
from compare.studies.teaching_notebook import (COMMAND, FIGURES, MEASUREMENTS, NOTEBOOK,
                                              STEP_PAGE, STUDENT_COMMAND,
                                              step_by_step, student_version)



# --- the document ---------------------------------------------------------------------------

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
    if getattr(models.package("mbs").Settings(), "end_of_step_accelerations", True):
        item = ("`SensorNode(Coordinates_tt)` of the body node, with "
                "`computeEndOfStepAccelerations` (from the state at the sample)")
    else:
        item = ("`SensorObject(Force)` of the two suspension connectors at each sample, then "
                "`x_m'' = (-F_sf - F_sr) / m` in `mbs_model` (the body's equation, by hand: one "
                "right-hand-side evaluation per step less than the acceleration sensor)")
    return "output `x_m''` every 0.01 s", item


def _rung_table(rungs) -> list[str]:
    lines = ["| rung | measured | tolerance | result | simulated | wall |", "|---|---|---|---|---|---|"]
    for i, r in enumerate(rungs, 1):
        lines.append(f"| {i} {r.name} | {r.measured:.3g} | {r.criterion} {r.tolerance:.3g} | "
                     f"{'pass' if r.passed else 'FAIL'} | {r.simulated_s:g} s | "
                     f"{r.wall_s:.2f} s |")
    return lines


@dataclass(frozen=True)
class Comparison:
    """The three nominal runs the page compares, and the differences it reports."""

    small: object  # analytic, small-angle kinematics, tight (Response)
    exact: object  # analytic, exact kinematics, tight
    mbs: object  # the MBS at its defaults (checked: h and 2h)
    phi_max: float  # largest pitch of the exact run, rad
    kin_rel: float  # relative RMS difference small-angle vs exact: the modelling part
    num_rel: float  # relative RMS difference MBS vs analytic exact: the numerical part
    kin_series: float  # largest |difference| of the x_m'' series, m/s^2
    num_series: float

    @classmethod
    def of(cls, m: dict) -> "Comparison":
        runs = m["runs"]
        small = runs["analytic small-angle, tight"]["response"]
        exact = runs["analytic exact, tight"]["response"]
        mbs = runs["mbs (checked: h and 2h)"]["response"]
        return cls(small=small, exact=exact, mbs=mbs,
                   phi_max=float(np.max(np.abs(exact.states[:, 1]))),
                   kin_rel=abs(small.rms - exact.rms) / exact.rms,
                   num_rel=abs(mbs.rms - exact.rms) / exact.rms,
                   kin_series=float(np.max(np.abs(small.body_acceleration
                                                  - exact.body_acceleration))),
                   num_series=float(np.max(np.abs(mbs.body_acceleration
                                                  - exact.body_acceleration))))


def _walls(m: dict) -> dict[str, float]:
    return {k: v["wall_s"] for k, v in m["runs"].items()}


def _header(m: dict) -> list[str]:
    v = versions("mbs")
    return [
        "# One truck, two models: the hand-written ODE and the Exudyn multibody system",
        "",
        f"*Generated by `{COMMAND}` (run from the repository root); do not edit by hand. "
        f"Every number below was measured by that command on "
        f"{m['date']}, git {m['revision']}, exudyn "
        f"{v.get('exudyn')}, numba {v.get('numba')}, scipy {v.get('scipy')}, on this "
        f"machine (2 shared cores: timings vary by tens of percent).*",
        "",
        "The same fire truck ([the model](model.md): four degrees of freedom "
        "`x_m, phi, x_f, x_r`, power-law springs and dampers, a sinusoidal road) is built "
        "twice: `analytic_model/` writes the equations of motion down by hand and hands them "
        "to an ODE solver; `mbs_model/` describes bodies, connectors and a road to Exudyn, "
        "which assembles the equations itself. This page maps one onto the other, shows "
        "where and why their answers differ, what each costs, and when to use which.",
    ]


def _term_by_term(m: dict) -> list[str]:
    """Each term of the equations against the Exudyn item that produces it."""
    L = [
        "The model's equations ([model.md](model.md), section 3), with `F_sf`, `F_sr` the "
        "suspension forces and `F_tf`, `F_tr` the tire forces (positive = tension):",
        "",
        "    m   * x_m'' = -F_sf - F_sr",
        "    J   * phi'' =  a*F_sf - b*F_sr",
        "    m_f * x_f'' =  F_sf - F_tf",
        "    m_r * x_r'' =  F_sr - F_tr",
        "",
        "In the ODE every term is a line of `analytic_model/equations.py` (`deflections`, "
        "`forces`, `accelerations`). In the MBS nobody writes the four equations: each "
        "term comes from an item, and Exudyn assembles them.",
        "",
        "| term of the spec's equations | Exudyn item that produces it (`mbs_model/truck.py`) |",
        "|---|---|",
    ]
    L += [f"| {term} | {item} |" for term, item in MAPPING[:-1] + [_output_row()] + MAPPING[-1:]]
    L += [
        "",
        "The items of the built system, read back from it at nominal parameters "
        "(`mbs_model.truck().mbs`):",
        "",
        "| item | type | parameters |",
        "|---|---|---|",
    ]
    L += [f"| {item} | {kind} | {what} |" for item, kind, what in m["inventory"]]
    L += [
        "",
        "Two things the table makes visible. First, the *signs* of the ODE are the "
        "student's responsibility (the paper itself printed them wrongly, see "
        "[model.md](model.md) section 10), while in the MBS they follow from where a marker "
        "sits: put the front "
        "marker at local x = +a instead of -a and the truck is wrong in one place only "
        "(`tests/test_verify.py` does exactly that, and the verification ladder catches "
        "it). Second, a body-fixed marker moves with `sin(phi)` and its force acts with "
        "the lever arm `a*cos(phi)`: the MBS has **exact** rigid-body kinematics, the "
        "paper's ODE the **small-angle** one (`phi`, `1`). The analytic model offers both "
        "(`Settings(kinematics=...)`), so the two effects can be told apart.",
    ]
    return L


def _overlay(c: Comparison, pngs: list[str]) -> list[str]:
    """The figures and the RMS of the three runs."""
    acc = c.mbs.solver["accuracy"]
    return [
        f"![x_m'' of both models]({FIGURES}/{pngs[0]})",
        "",
        f"![their differences]({FIGURES}/{pngs[1]})",
        "",
        "The same two models riding the road ([truck.gif](truck.gif), made by "
        "`python -m compare animate --out docs/truck.gif`; vertical motion drawn 10 times "
        "its size), and [teaching.ipynb](teaching.ipynb), a notebook that builds, overlays "
        "and compares them through the Python API:",
        "",
        "![the truck riding the road, ODE and MBS overlaid](truck.gif)",
        "",
        "At nominal parameters, 0-50 s (analytic solved tightly, DOP853 rtol "
        f"{truck_rungs.TIGHT['rtol']:g}; MBS at its defaults, RK44 h = {acc['step_size']:g} s):",
        "",
        "| | RMS of x_m'' [m/s²] | relative RMS difference to analytic exact "
        "| max series difference [m/s²] |",
        "|---|---|---|---|",
        f"| analytic, exact kinematics | {c.exact.rms:.7f} | - | - |",
        f"| analytic, small-angle (paper) | {c.small.rms:.7f} | {c.kin_rel:.2e} | "
        f"{c.kin_series:.2e} |",
        f"| Exudyn MBS | {c.mbs.rms:.7f} | {c.num_rel:.2e} | {c.num_series:.2e} |",
    ]


def _differences(m: dict, c: Comparison) -> list[str]:
    """The modelling difference (kinematics) against the numerical one (step)."""
    ms, an = m["mbs_settings"], m["analytic_settings"]
    acc = c.mbs.solver["accuracy"]
    conv = {name: rungs[2] for name, (rungs, _) in m["ladder"].items()}
    return [
        f"- **Kinematics (a modelling difference).** Small-angle against exact changes the "
        f"RMS by {c.kin_rel:.2e}. The pitch reaches phi_max = {c.phi_max:.4f} rad; `sin(phi) = "
        f"phi (1 - phi^2/6)` and `cos(phi) = 1 - phi^2/2`, so the expected order is "
        f"phi_max^2/2 = {c.phi_max ** 2 / 2:.2e}: the same order. This does not shrink with "
        f"a finer step; it grows with the pitch (rougher roads, softer rear springs). An "
        f"MBS checked against small-angle equations can agree no better than this.",
        f"- **Solver and step size (a numerical difference).** Against the analytic model "
        f"with the *same* (exact) kinematics the MBS differs by {c.num_rel:.2e} in the RMS and "
        f"at most {c.num_series:.2e} m/s² in the series - RK44's error at h = "
        f"{acc['step_size']:g} s. Its own step-halving estimate was "
        f"{acc['rms_estimate_rel']:.2e} (RMS, relative) and {acc['series_estimate']:.2e} "
        f"m/s² (series), accepted against accuracy {ms.accuracy:g} and series_atol "
        f"{ms.series_atol:g}. This part does shrink with h: under halving the MBS error "
        f"fell with observed order {conv['mbs'].measured:.2f} "
        f"({conv['mbs'].detail.split(';')[0]}). "
        f"RK44 is fourth order only for smooth forces; `|D|**n` is not smooth at zero "
        f"deflection.",
        f"- **The analytic solver** controls its error by tolerance (DOP853, default rtol "
        f"{an.rtol:g}); refining rtol by 100x reduced the error with observed order "
        f"{conv['analytic'].measured:.2f} per unit of log(rtol) "
        f"({conv['analytic'].detail.split(';')[0]}).",
        "- **What does not differ**: the force laws (written twice, independently), the "
        "road, the parameters (one shared `ParameterSet`), the output grid.",
    ]


def _costs(m: dict) -> list[str]:
    """Lines of code, start-up and run times of each model."""
    runs, lines, an = m["runs"], m["lines"], m["analytic_settings"]
    ca, cm = m["cold_analytic"], m["cold_mbs"]
    wall = _walls(m)
    return [
        "| | analytic ODE | Exudyn MBS |",
        "|---|---|---|",
        f"| lines of code: the model | {lines['analytic model']} (`equations.py`: force laws, "
        f"EOM, energy) | {lines['mbs model']} (`truck.py`, `laws.py`, `road_windows.py`: items, "
        f"force laws as user functions, sensors, road windows) |",
        f"| lines of code: solving and checking | {lines['analytic solver']} (`simulate.py`, "
        f"`fast.py`: a compiled DOP853) | {lines['mbs solver']} (`simulate.py`, `settings.py`, "
        f"`runs.py`, `explicit.py`, `stiff.py`, `error_bars.py`: step-halving check, stiff "
        f"path) |",
        f"| import (fresh process) | {ca['import']:.2f} s | {cm['import']:.2f} s (exudyn, "
        f"and numba via the shared parameter set) |",
        f"| build | first run {ca['first']:.2f} s (numba loads or compiles its machine code) "
        f"| system built and assembled in {cm['build'] * 1e3:.0f} ms; first run "
        f"{cm['first']:.2f} s |",
        f"| one 50 s run, defaults | {wall['analytic small-angle']:.3f} s (DOP853 rtol "
        f"{an.rtol:g}: {runs['analytic small-angle']['steps']} steps) | "
        f"{wall['mbs (checked: h and 2h)']:.3f} s (RK44 at h and 2h: "
        f"{runs['mbs (checked: h and 2h)']['steps']} steps) |",
        f"| one 50 s run, no check / exact kinematics | {wall['analytic exact']:.3f} s (exact) "
        f"| {wall['mbs one run at h']:.3f} s (h only) |",
        f"| tight reference (rtol {truck_rungs.TIGHT['rtol']:g}) | "
        f"{wall['analytic exact, tight']:.3f} s | - |",
        f"| Python user functions instead of symbolic | - | "
        f"{wall['mbs one run at h, Python user functions']:.3f} s (one run at h) |",
        f"| the verification ladder (`python -m compare verify`) | "
        f"{m['ladder']['analytic'][1]:.1f} s | {m['ladder']['mbs'][1]:.1f} s |",
        "",
        "(Wall times are medians of 3 warm runs, Python user functions 1 run; the study "
        "is 23 parameters x 200 levels = 4600 runs per model.)",
    ]


def _ladder(m: dict) -> list[str]:
    """The verification ladder's rungs on both models."""
    L = [
        "`python -m compare verify --model analytic|mbs` ([verification.md](verification.md); "
        "`compare/engine/truck_rungs.py`), at nominal parameters:",
        "",
    ]
    for name, (rungs, _) in m["ladder"].items():
        L += [f"**{name}** ({truck_rungs.MODELS[name]().kinematics} kinematics in rungs 1-3)", ""]
        L += _rung_table(rungs)
        L.append("")
    L += [
        "Rung 1 compares with the closed-form linear limit (`analytic_model.linear`), "
        "rung 2 checks road work = kinetic + stored + dissipated, rung 3 the order of "
        "convergence, rung 4 the MBS (or analytic) model with exact kinematics against the "
        "tight analytic one, rung 5 that the small-angle difference has the order "
        "phi_max^2/2. Each rung's line in `verify` says why its tolerance is what it is.",
    ]
    return L


def _choice(m: dict) -> list[str]:
    """Which model for which purpose, with the measured costs."""
    wall = _walls(m)
    python_over_symbolic = (wall["mbs one run at h, Python user functions"]
                            / wall["mbs one run at h"])
    return [
        "- **To understand the model and to check a derivation**, write the ODE: every "
        "sign and every lever arm is on the page, the linear limit has a closed form to "
        "test against, and the energy balance can be integrated with the state. It is "
        f"also the fast one here ({wall['analytic small-angle']:.3f} s against "
        f"{wall['mbs (checked: h and 2h)']:.3f} s per checked run), because an adaptive "
        "high-order solver takes large steps where the motion is smooth.",
        "- **When the mechanism will grow** (more axles, a cab on its own mounts, large "
        "rotations, contact, a trailer), build the MBS: adding a body or a connector is a "
        "few lines, the kinematics are exact without anybody linearising, and Exudyn "
        "assembles the equations: a sign can be wrong only where an item is placed, "
        "never in the algebra. The price is a fixed-step "
        "explicit solver that must be checked (here by step halving), and force laws as "
        "user functions (symbolic ones are "
        f"{python_over_symbolic:.1f}x "
        "faster than Python callbacks).",
        "- **To reproduce a paper** that wrote small-angle equations, use the small-angle "
        "ODE: the modelling difference of section 3 is larger than any numerical error "
        "either model makes here.",
        "- **Always** verify both against the same ladder; the two together are the "
        "strongest check either one gets: independent force laws, independent solvers, "
        "the same answer to the accuracy each claims.",
    ]


def _teach() -> list[str]:
    """Where the lecture material is."""
    return [
        f"- [{NOTEBOOK}]({NOTEBOOK}): a 90-minute lecture (goals, seven parts, exercises with "
        "check cells, a summary) that builds the quarter car and then the truck in Exudyn "
        "item by item beside their equations, runs both against the analytic model, shows "
        "every state, the deflections, forces and energy flow (`Response.deflections`, "
        "`forces`, `accelerations`, `energy`), the modes drawn on the truck and the response "
        "over road frequency, and quotes the costs of section 4 from "
        f"`{FIGURES}/{MEASUREMENTS}` (written with this page). It runs in CI "
        "(`tests/test_notebook.py`).",
        f"- [{STEP_PAGE}]({STEP_PAGE}): the notebook's part 1 (the multibody model step by "
        "step) as a page, generated with this one.",
        f"- The hand-out: `{STUDENT_COMMAND}` writes the notebook with each solution "
        "replaced by the cell a student fills in.",
        "- `python -m compare explore [--port N]`: a local page with a slider for every "
        "parameter, the road and the speed; both models' response, their difference and "
        "agreement after every change (Panel: `pip install -e .[explore]`).",
    ]


def measurements(m: dict) -> dict:
    """The numbers the notebook quotes (JSON-ready): when, what, the walls, the lines."""
    c = Comparison.of(m)
    return {
        "command": COMMAND,
        "date": m["date"],
        "revision": m["revision"],
        "versions": versions("mbs"),
        "walls": _walls(m),
        "steps": {k: v["steps"] for k, v in m["runs"].items()},
        "lines": m["lines"],
        "cold_analytic": m["cold_analytic"],
        "cold_mbs": m["cold_mbs"],
        "ladder_wall_s": {name: wall for name, (_, wall) in m["ladder"].items()},
        "comparison": {"phi_max": c.phi_max, "kinematics_rel": c.kin_rel,
                       "numerics_rel": c.num_rel, "kinematics_series": c.kin_series,
                       "numerics_series": c.num_series},
    }


def document(m: dict, pngs: list[str]) -> str:
    """The page: the measured numbers `m` (see measure) in fixed prose, section by section
    (each section's function writes its body; the headings are here, the table of
    contents)."""
    c = Comparison.of(m)
    sections = (("1. The equations and the bodies, term by term", _term_by_term(m)),
                ("2. The two answers overlaid, and their difference", _overlay(c, pngs)),
                ("3. Where they differ, and why", _differences(m, c)),
                ("4. What each costs", _costs(m)),
                ("5. The verification ladder on both", _ladder(m)),
                ("6. Which one should a student choose?", _choice(m)),
                ("7. Teach from it", _teach()))
    lines = [*_header(m), ""]
    for title, body in sections:
        lines += [f"## {title}", "", *body, ""]
    return "\n".join(lines)


def write_step_by_step(folder: Path) -> Path:
    """docs/mbs-step-by-step.md and its figures from the notebook beside it."""
    notebook = json.loads((folder / NOTEBOOK).read_text(encoding="utf-8"))
    page, pngs = step_by_step(notebook)
    for old in (folder / FIGURES).glob("step-by-step-*.png"):
        old.unlink()
    for k, png in enumerate(pngs, 1):
        write_bytes(folder / FIGURES / f"step-by-step-{k}.png", png)
    write_text(folder / STEP_PAGE, page)
    return folder / STEP_PAGE


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) == 2 and argv[0] == "--student":
        notebook = json.loads((ROOT / "docs" / NOTEBOOK).read_text(encoding="utf-8"))
        write_text(argv[1], json.dumps(student_version(notebook), indent=1,
                                       ensure_ascii=False) + "\n")
        print(f"wrote {argv[1]}: the hand-out of docs/{NOTEBOOK}")
        return 0
    if len(argv) != 1 or argv[0].startswith("-"):
        print(f"usage: {COMMAND}   (the folder to write teaching.md and {FIGURES}/ into)\n"
              f"       {STUDENT_COMMAND}   (the students' hand-out of the notebook)",
              file=sys.stderr)
        return 2
    out = Path(argv[0])
    start = time.perf_counter()
    m = measure()
    pngs = figures(m, out / FIGURES)
    write_text(out / "teaching.md", document(m, pngs))
    write_text(out / FIGURES / MEASUREMENTS,
               json.dumps(jsonable(measurements(m), null_nonfinite), indent=1) + "\n")
    page = write_step_by_step(out)
    print(f"wrote {out / 'teaching.md'}, {page} and {', '.join(pngs)}, {MEASUREMENTS} in "
          f"{out / FIGURES} ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
