"""The road the paper omits: search A, lambda, v (and model variants) for the best match to Table 2.

    python -m compare calibrate --out DIR [--lambda 10,15,20,25,30,40] [--v 40,50,60]
                                [--A 0.02] [--gravity off,on] [--rear-road as-written]
                                [--pairs-every 5] [--quiet]

Objective: `paper_checks.membership_distance` (mean absolute membership
difference to Table 2, 0 = perfect), always printed beside the trivial
baselines. Each point of the grid is a road (A, lambda, v) and a model variant
(gravity pre-load, rear road before T_d); for each point the study is run on
the analytic model with the paper's small-angle kinematics, and three variants
of the study are scored from the same runs:

- RMS over the whole 0-50 s record, or without the first 5 s or 10 s (transient);
- SI relative to the previous step's RMS (the spec) or to the nominal RMS.

To make a landscape affordable, a point's study samples the 1 % steps: the
pairs of levels (i, i+1) for i = 1, 1 + K, 1 + 2K, ... (K = --pairs-every;
K = 1 is the full study), plus 100 %, so each membership is estimated from
200/K steps of exactly the paper's kind. The best points are worth rerunning
with K = 1. Results go to DIR/calibration.csv (one row per point and study
variant), DIR/calibration.md and DIR/landscape.png; finished points are kept
in DIR/points/ so an interrupted search resumes.

Each run is `compare.api.simulate` (the analytic model at its own defaults, small-angle
kinematics, with the point's gravity, rear road and step budget). A point is not an OAT
store: the three RMS windows come from each run's time series, and a store records one
(rms_t_start) per run, so three stores would run every point three times. The point's
file, written atomically once the point is done, is its resume record; one that cannot be
read is rerun if it is a point of this search, and refused (DamagedPoint) otherwise.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from tqdm import tqdm

from firetruck_core import NAMES, OutputGrid
from firetruck_core import rms_of
from firetruck_core.files import make_dir, read_text, save_figure, write_text

from compare.analysis import paper_checks
from compare.analysis.sensitivity import SETS, fuzzy_set, step_si
from compare.reports.figures import DPI

T_STARTS = (0.0, 5.0, 10.0)  # seconds of start-up left out of the RMS
SI_BASES = ("previous", "nominal")
POINTS = "points"  # DIR/points/KEY_KK_SMAX_STEPS.json: one finished point each
PAGE, TABLE, FIGURE = "calibration.md", "calibration.csv", "landscape.png"
MAX_POINT_BYTES = 1 << 22  # a point's file is a few kB (200/K x 23 runs)
GRID = OutputGrid()  # the spec's 50 s at 0.01 s (the model's default)


class DamagedPoint(ValueError):
    """A file in DIR/points that is not a point this tool wrote (and not one of the search)."""


@dataclass(frozen=True)
class Point:
    A: float
    lambda_: float
    v: float
    gravity: bool = False
    rear_road: str = "as-written"

    @property
    def key(self) -> str:
        return (f"A{self.A:g}_lambda{self.lambda_:g}_v{self.v:g}_"
                f"{'gravity' if self.gravity else 'nogravity'}_{self.rear_road}")


def sampled_levels(pairs_every: int) -> tuple[list[tuple[int, int]], list[int]]:
    """The (i, i+1) level pairs sampled, and all levels to run (with 100 % for the nominal RMS)."""
    pairs = [(i, i + 1) for i in range(1, 200, pairs_every)]
    levels = sorted({lvl for pair in pairs for lvl in pair} | {100})
    return pairs, levels


def run_point(point: Point, pairs_every: int, max_steps: int) -> dict:
    """RMS (for each transient cut) of every sampled level of every parameter at one point."""
    from compare.api import parameters, simulate

    base = parameters({"A": point.A, "lambda": point.lambda_, "v": point.v})
    options = dict(gravity=point.gravity, rear_road=point.rear_road, max_steps=max_steps,
                   grid=GRID)
    t = GRID.times()
    _, levels = sampled_levels(pairs_every)
    rms = {}
    for name in NAMES:
        for lvl in levels:
            r = simulate("analytic", base.replace({name: base[name] * lvl / 100}), **options)
            rms[f"{name}:{lvl}"] = ([rms_of(t, r.body_acceleration, t0) for t0 in T_STARTS]
                                    if r.ok else None)
    return {"point": asdict(point), "pairs_every": pairs_every, "max_steps": max_steps,
            "rms": rms}


def score(data: dict, t_index: int, si_base: str) -> dict:
    """Memberships per parameter and the distance to Table 2, for one study variant."""
    pairs, _ = sampled_levels(data["pairs_every"])
    memberships, failed = {}, 0
    for name in NAMES:
        nominal_rms = data["rms"][f"{name}:100"]
        sets = []
        for i, j in pairs:
            a, b = data["rms"][f"{name}:{i}"], data["rms"][f"{name}:{j}"]
            if a is None or b is None or (si_base == "nominal" and nominal_rms is None):
                failed += 1
                continue
            ref = a[t_index] if si_base == "previous" else nominal_rms[t_index]
            # step_si(ref, ref + |b - a|) = 100 |b - a| / ref: the SI on either base
            sets.append(fuzzy_set(step_si(ref, ref + abs(b[t_index] - a[t_index]))))
        memberships[name] = [sets.count(k) / len(sets) for k in SETS] if sets else None
    return {"memberships": memberships,
            "distance": paper_checks.membership_distance(memberships), "failed_steps": failed}


def calibrate(out: Path, points: list[Point], pairs_every: int = 5, max_steps: int = 300_000,
              progress: bool = True) -> list[dict]:
    """Run (or resume) `points`; write the landscape of every point in DIR; return its rows.

    The landscape covers all points DIR/points holds for this `pairs_every`, so
    successive searches (another speed, a gravity variant) add to one landscape.
    """
    directory, wanted, finished = prepare(out, points, pairs_every, max_steps)
    for path, point in tqdm(wanted.items(), disable=not progress, unit="point",
                            file=sys.stderr):
        if path not in finished:  # missing, or unreadable: (re)run it
            start = time.perf_counter()
            data = run_point(point, pairs_every, max_steps)
            data["wall_s"] = time.perf_counter() - start
            write_text(path, json.dumps(data))
            finished[path] = data
    rows = []
    for path in sorted(finished):
        data = finished[path]
        point = Point(**data["point"])
        for (t_index, t0), si_base in itertools.product(enumerate(T_STARTS), SI_BASES):
            s = score(data, t_index, si_base)
            rows.append({**asdict(point), "rms_t_start": t0, "si_base": si_base,
                         "pairs_every": pairs_every, "distance": s["distance"],
                         "failed_steps": s["failed_steps"], "memberships": s["memberships"]})
    write_landscape(out, rows)
    return rows


def prepare(out, points: list[Point], pairs_every: int,
            max_steps: int = 300_000) -> tuple[Path, dict, dict]:
    """Before any run: create DIR/points (WriteError if it cannot be) and read the finished
    points in it (this `pairs_every`'s and `max_steps`'); a file there that is not one is
    rerun if it is a point of `points`, and refused (DamagedPoint) otherwise. A file named
    without its max_steps (written before the name held it, `_legacy_file`) counts where
    its record's max_steps is this one. Returns the directory, the points' files -> points,
    and the finished files -> their data."""
    if not str(out).strip():  # Path("") would be the current directory
        raise ValueError("out is empty: give a directory")
    directory = make_dir(Path(out) / POINTS)
    wanted = {_point_file(directory, point, pairs_every, max_steps): point for point in points}
    legacy = {_legacy_file(directory, point, pairs_every): path for path, point in wanted.items()}
    finished = {}
    for path in sorted(directory.glob(f"*_K{pairs_every}_S{max_steps}.json")):
        _read_into(finished, path, path, pairs_every, max_steps, path in wanted)
    for path in sorted(directory.glob(f"*_K{pairs_every}.json")):
        data = read_point(path, pairs_every)
        if data is not None and data.get("max_steps") != max_steps:
            continue  # another search's (another --max-steps): not this landscape's
        name = _point_file(directory, Point(**data["point"]), pairs_every, max_steps) \
            if data is not None else legacy.get(path, path)
        if name not in finished:
            _read_into(finished, path, name, pairs_every, max_steps, path in legacy)
    return directory, wanted, finished


def _read_into(finished: dict, path: Path, name: Path, pairs_every: int, max_steps: int,
               wanted: bool) -> None:
    """finished[name] = the point in `path`; a file that is not one is rerun if `wanted`,
    else refused (DamagedPoint)."""
    data = read_point(path, pairs_every, max_steps)
    if data is not None:
        finished[name] = data
    elif not wanted:
        raise DamagedPoint(f"{path} is not a point file of this tool (unreadable, or "
                           "not what it writes); delete it, or use another --out")


def _point_file(directory: Path, point: Point, pairs_every: int, max_steps: int) -> Path:
    """A point's file: its key, K and the step budget its runs had (a point made with another
    --max-steps is another point: its failed runs may differ)."""
    return directory / f"{point.key}_K{pairs_every}_S{max_steps}.json"


def _legacy_file(directory: Path, point: Point, pairs_every: int) -> Path:
    """The name points had before it held the step budget (docs/calibration's)."""
    return directory / f"{point.key}_K{pairs_every}.json"


def read_point(path: Path, pairs_every: int, max_steps: int | None = None) -> dict | None:
    """A finished point's data (`run_point`'s), or None if the file is not one: unreadable,
    not JSON, or without the point, its K (its max_steps, when given) or an RMS for every
    sampled run."""
    try:
        data = json.loads(read_text(path, MAX_POINT_BYTES))
        point = Point(**data["point"])
        _, levels = sampled_levels(pairs_every)
        rms = data["rms"]
        whole = data["pairs_every"] == pairs_every and all(
            rms[f"{n}:{lvl}"] is None or (len(rms[f"{n}:{lvl}"]) == len(T_STARTS) and all(
                isinstance(x, (int, float)) and not isinstance(x, bool)
                for x in rms[f"{n}:{lvl}"]))
            for n in NAMES for lvl in levels)
        names = (f"{point.key}_K{pairs_every}_S{data['max_steps']}.json",
                 f"{point.key}_K{pairs_every}.json")
    except (ValueError, TypeError, KeyError, AttributeError):
        return None
    same_budget = max_steps is None or data["max_steps"] == max_steps
    return data if whole and same_budget and path.name in names else None


def write_landscape(out: Path, rows: list[dict]) -> None:
    columns = ("A", "lambda_", "v", "gravity", "rear_road", "rms_t_start", "si_base",
               "pairs_every", "distance", "failed_steps")
    csv_lines = [",".join(c.rstrip("_") for c in columns)]
    csv_lines += [",".join(repr(r[c]) if isinstance(r[c], float) else str(r[c]) for c in columns)
                  for r in rows]
    write_text(out / TABLE, "\n".join(csv_lines) + "\n")
    ranked = sorted((r for r in rows if r["distance"] is not None), key=lambda r: r["distance"])
    lines = ["# Road calibration against the paper's Table 2", "",
             "Objective: mean absolute membership difference to Table 2 (0 = perfect).", "",
             "Trivial baselines (tables that know nothing about the truck):", ""]
    lines += [f"- {name}: {d:.3f}" for name, d in paper_checks.trivial_baselines().items()]
    lines += ["", "Best 15 points and study variants:", "",
              "| A (m) | lambda (m) | v (km/h) | gravity | rear road | RMS from (s) | SI base "
              "| distance | failed steps |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in ranked[:15]:
        lines.append(f"| {r['A']:g} | {r['lambda_']:g} | {r['v']:g} | {r['gravity']} | "
                     f"{r['rear_road']} | {r['rms_t_start']:g} | {r['si_base']} | "
                     f"{r['distance']:.3f} | {r['failed_steps']} |")
    lines += ["", "The whole landscape: distance per point (rows) and study variant (columns: "
              "RMS from 0, 5 or 10 s; SI relative to the previous step or to the nominal RMS):",
              "", "| A (m) | lambda (m) | v (km/h) | v/lambda (Hz) | gravity | rear road | "
              + " | ".join(f"{t0:g} s, {b}" for t0 in T_STARTS for b in SI_BASES) + " |",
              "|---|---|---|---|---|---|" + "---|" * (len(T_STARTS) * len(SI_BASES))]
    by_point = {}
    for r in rows:
        key = (r["gravity"], r["rear_road"], r["A"], r["v"], r["lambda_"])
        by_point.setdefault(key, {})[(r["rms_t_start"], r["si_base"])] = r["distance"]
    for (gravity, rear_road, A, v, lam), d in sorted(by_point.items()):
        cells = ["-" if d.get((t0, b)) is None else f"{d[(t0, b)]:.3f}"
                 for t0 in T_STARTS for b in SI_BASES]
        lines.append(f"| {A:g} | {lam:g} | {v:g} | {v / 3.6 / lam:.3f} | {gravity} | "
                     f"{rear_road} | " + " | ".join(cells) + " |")
    lines += ["", "Each point is cached in `points/` (the RMS of every sampled run); a search "
              "with other values into the same directory adds to this landscape: `python -m "
              "compare calibrate --out DIR --lambda ... --v ... [--A ...] [--gravity off,on] "
              "[--rear-road ...]`."]
    write_text(out / PAGE, "\n".join(lines) + "\n")
    plot_landscape(out / FIGURE, rows)


def page(out) -> str:
    """The text of DIR/calibration.md."""
    return read_text(Path(out) / PAGE)


def plot_landscape(path: Path, rows: list[dict]) -> None:
    """Distance against lambda, one line per (v, variant), and against the road frequency v/lambda.

    The landscape, not just the optimum; whole-record RMS, SI to the previous step.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.5), dpi=DPI)  # the figure rules (compare.reports.figures)
    FigureCanvasAgg(fig)  # Agg for this figure only; a notebook's pyplot backend stays
    ax, ax_f = fig.subplots(1, 2)
    groups = {}
    for r in rows:
        if r["distance"] is None or r["si_base"] != "previous" or r["rms_t_start"] != 0.0:
            continue
        label = (f"v={r['v']:g} km/h, A={r['A']:g} m"
                 f"{', gravity' if r['gravity'] else ''}"
                 f"{', u_r=0 before T_d' if r['rear_road'] != 'as-written' else ''}")
        groups.setdefault(label, []).append((r["lambda_"], r["distance"], r["v"]))
    for label, pts in sorted(groups.items()):
        pts.sort()
        lam, dist, v = zip(*pts)
        line, = ax.plot(lam, dist, marker="o", label=label)
        ax_f.plot([vi / 3.6 / li for vi, li in zip(v, lam)], dist, marker="o", linestyle="none",
                  color=line.get_color())
    for a in (ax, ax_f):
        for name, d in paper_checks.trivial_baselines().items():
            a.axhline(d, color="grey", linestyle=":", linewidth=1)
        a.set_ylabel("distance to Table 2")
    ax.annotate("trivial baselines", (ax.get_xlim()[0], min(paper_checks.trivial_baselines()
                                                             .values())),
                fontsize=7, color="grey", va="top")
    ax.set_xlabel("road wavelength lambda (m)")
    ax_f.set_xlabel("road frequency v/lambda (Hz)")
    ax.set_title("Road calibration (whole-record RMS, SI to previous step)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=fig.dpi)


def parse_floats(text: str, name: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--{name} expects comma-separated numbers, got {text!r}") from None
    if not values or not all(math.isfinite(x) and x > 0 for x in values):
        raise ValueError(f"--{name} values must be finite and > 0, got {text!r}")
    return values


def grid_points(A: list[float], lambdas: list[float], vs: list[float], gravity: list[bool],
                rear_roads: list[str]) -> list[Point]:
    return [Point(a, lam, v, g, rr) for a, lam, v, g, rr
            in itertools.product(A, lambdas, vs, gravity, rear_roads)]
