"""The teaching document's measurements: cold starts, run costs, lines of code, the items of
the built Exudyn system, the ladders, all measured when the page is generated."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from firetruck_core import nominal

from compare.engine import truck_rungs, trucks
from compare.engine.provenance import git_revision

ROOT = Path(__file__).resolve().parents[2]  # the repository


def _cold(snippet: str) -> dict:
    """Run `snippet` in a fresh interpreter (nothing imported or compiled yet); it prints JSON."""
    proc = subprocess.run([sys.executable, "-c", snippet], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


COLD_ANALYTIC = """
import json, time
t0 = time.perf_counter()
import analytic_model
from analytic_model import simulate
from firetruck_core import nominal
t1 = time.perf_counter()
simulate(nominal())  # loads numba's cached machine code (compiles it if there is none)
t2 = time.perf_counter()
simulate(nominal())
t3 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first": t2 - t1, "second": t3 - t2}))
"""

COLD_MBS = """
import json, time
t0 = time.perf_counter()
import mbs_model
from firetruck_core import nominal
t1 = time.perf_counter()
mbs_model.truck("symbolic")  # build the bodies, connectors, sensors; Assemble
t2 = time.perf_counter()
mbs_model.simulate(nominal())
t3 = time.perf_counter()
mbs_model.simulate(nominal())
t4 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "build": t2 - t1, "first": t3 - t2, "second": t4 - t3}))
"""


def _median_run(simulate, params, settings, repeats: int = 3):
    """(median wall time, last response) of `repeats` warm runs."""
    walls, r = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        r = simulate(params, settings)
        walls.append(time.perf_counter() - start)
    return float(np.median(walls)), r


def _code_lines(*names: str) -> int:
    """Lines of code (not blank, not comment-only) of the given files under the repo."""
    total = 0
    for name in names:
        for line in (ROOT / name).read_text(encoding="utf-8").splitlines():
            stripped = line.strip()
            total += bool(stripped) and not stripped.startswith("#")
    return total


def _inventory() -> list[tuple[str, str, str]]:
    """(item, type, what) of the built Exudyn system with gravity (the loads exist only
    then), read from the system itself; each marker says which items use it."""
    system = trucks.package("mbs").truck("symbolic", gravity=True)
    system.set_parameters(nominal(), gravity=True)
    mbs = system.mbs
    data = mbs.systemData
    users: dict[int, list[str]] = {}
    for kind, count, get in (("object", data.NumberOfObjects(), mbs.GetObject),
                             ("load", data.NumberOfLoads(), mbs.GetLoad)):
        for i in range(count):
            item = get(i)
            for m in list(item.get("markerNumbers", [])) + (
                    [item["markerNumber"]] if "markerNumber" in item else []):
                users.setdefault(int(m), []).append(f"{kind} {i}")
    rows = [(f"node {i}", mbs.GetNode(i)["nodeType"], "") for i in range(data.NumberOfNodes())]
    for i in range(data.NumberOfObjects()):
        o = mbs.GetObject(i)
        what = [f"{k} = {o[k]:g}" for k in ("mass", "inertia") if k in o]
        if "nodeNumber" in o:
            what.insert(0, f"node {o['nodeNumber']}")
        if "referencePosition" in o and o["objectType"] != "Ground":
            what.append(f"at x = {o['referencePosition'][0]:g} m")
        if "markerNumbers" in o:
            what = ["markers " + ", ".join(str(m) for m in o["markerNumbers"])]
        rows.append((f"object {i}", o["objectType"],
                     ", ".join(what) or "the fixed frame (no coordinates)"))
    for i in range(data.NumberOfMarkers()):
        m = mbs.GetMarker(i)
        where = (f"body {m['bodyNumber']}, local x = {m['localPosition'][0]:g} m"
                 if "localPosition" in m else f"node {m.get('nodeNumber')}, coordinate "
                 f"{m.get('coordinate')}")
        rows.append((f"marker {i}", m["markerType"],
                     f"{where}; used by {', '.join(users.get(i, ['nothing']))}"))
    for i in range(data.NumberOfLoads()):
        load = mbs.GetLoad(i)
        rows.append((f"load {i}", load["loadType"],
                     f"marker {load['markerNumber']}, load = {load['load']:g} N"))
    return rows


def measure() -> dict:
    """Everything the document reports, measured now."""
    analytic_model, mbs_model = trucks.package("analytic"), trucks.package("mbs")
    p = nominal()
    # when and what: read once, before anything is written (a page written makes it dirty)
    out: dict = {"date": f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC",
                 "revision": git_revision(),
                 "cold_analytic": _cold(COLD_ANALYTIC), "cold_mbs": _cold(COLD_MBS)}
    tight = dict(truck_rungs.TIGHT)
    runs = {
        "analytic small-angle": (analytic_model.simulate,
                                 analytic_model.Settings(kinematics="small-angle")),
        "analytic exact": (analytic_model.simulate, analytic_model.Settings(kinematics="exact")),
        "analytic exact, tight": (analytic_model.simulate,
                                  analytic_model.Settings(kinematics="exact", **tight)),
        "analytic small-angle, tight": (analytic_model.simulate,
                                        analytic_model.Settings(kinematics="small-angle",
                                                                **tight)),
        "mbs (checked: h and 2h)": (mbs_model.simulate, mbs_model.Settings()),
        "mbs one run at h": (mbs_model.simulate, mbs_model.Settings(accuracy_check=False)),
        "mbs one run at h, Python user functions": (
            mbs_model.simulate, mbs_model.Settings(accuracy_check=False,
                                                   user_functions="python")),
    }
    out["runs"] = {}
    for name, (simulate, settings) in runs.items():
        wall, r = _median_run(simulate, p, settings, repeats=1 if "Python" in name else 3)
        assert r.ok, (name, r.reason)
        out["runs"][name] = {"wall_s": wall, "response": r, "steps": r.stats.steps,
                             "evaluations": r.stats.function_evaluations}
    out["mbs_settings"] = mbs_model.Settings()
    out["analytic_settings"] = analytic_model.Settings()
    out["lines"] = {"analytic model": _code_lines("analytic_model/equations.py"),
                    "analytic solver": _code_lines("analytic_model/simulate.py",
                                                   "analytic_model/fast.py"),
                    "mbs model": _code_lines("mbs_model/truck.py", "mbs_model/laws.py",
                                             "mbs_model/road_windows.py"),
                    "mbs solver": _code_lines("mbs_model/simulate.py", "mbs_model/settings.py",
                                              "mbs_model/runs.py", "mbs_model/explicit.py",
                                              "mbs_model/stiff.py",
                                              "mbs_model/error_bars.py")}
    out["inventory"] = _inventory()
    out["ladder"] = {}
    for name in ("analytic", "mbs"):
        start = time.perf_counter()
        rungs = truck_rungs.run_ladder(truck_rungs.MODELS[name](), p)
        out["ladder"][name] = (rungs, time.perf_counter() - start)
    return out
