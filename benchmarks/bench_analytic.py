"""Speed and accuracy of the analytic model over the OAT study (run by hand).

    python benchmarks/bench_analytic.py [--full] [--every 10] [--accuracy 1e-5]
                                        [--params NAME,...] [--growth-max 4600]

Prints, all measured in this run (wall times; the machine's load is printed with them):
  - the baseline: per-run scipy solve_ivp RK45 (rtol 1e-6, plain-Python right-hand
    side) at nominal, the default's per run at nominal (at the study accuracy), the ratio;
  - the full-study estimate: the study (23 parameters x 200 levels, 50 s each) run at
    every EVERY-th level, scaled to all levels, against the baseline's 4600 runs; per
    region (exponents below STIFF_BELOW: the stiff path) and the heaviest rows;
  - with --full: the full default study measured, `python -m compare sweep --model
    analytic --out DIR --quiet` (the engine's overhead included), its wall and the
    ratio to the baseline, and the low-exponent region read from its store;
  - the low-exponent region on its own line: runs, wall, DELTA reached, worst error
    estimate, runs whose estimate is looser than the accuracy;
  - the accuracy check: a sample over all 23 parameters (levels SAMPLE_LEVELS, the low
    exponents included) against a tight reference (explicit path: compiled DOP853 at
    rtol 1e-12; stiff path: the continuation at accuracy REFERENCE_STIFF_ACCURACY), the
    worst relative RMS error against the accuracy target;
  - how cost grows: runs/s at 10, 100, 1000, 4600 runs (drawn from the explicit region,
    in study order, repeated); cost per run at 10, 50, 200 s simulated (nominal).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analytic_model import Settings, simulate  # noqa: E402
from analytic_model.simulate import STIFF_BELOW, smallest_exponent  # noqa: E402
from compare.engine.plan import DEFAULT_LEVELS, STUDY_ACCURACY, parse_param_names  # noqa: E402
from firetruck_core import NAMES, OutputGrid, nominal  # noqa: E402

SAMPLE_LEVELS = (1, 5, 20, 40, 70, 100, 140, 200)  # x 23 parameters = 184 runs
REFERENCE_EXPLICIT = dict(rtol=1e-12, atol=1e-15, path="explicit", max_steps=10**8)
REFERENCE_STIFF_ACCURACY = 1e-6


def load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def study_points(names, levels):
    p0 = nominal()
    return [(n, lvl, p0.replace({n: p0[n] * lvl / 100})) for n in names for lvl in levels]


def run_all(points, settings):
    out = []
    start = time.perf_counter()
    for _, _, p in points:
        out.append(simulate(p, settings))
    return out, time.perf_counter() - start


def plain_python_rhs(p):
    """The spec's equations written the way a user would: plain Python, small-angle."""
    m, J, m_f, m_r, a, b = p.m, p.J, p.m_f, p.m_r, p.a, p.b
    w = 2 * math.pi * p.v_ms / p["lambda"]
    T_d = p.L / p.v_ms

    def law(k, n, D):
        return k * math.copysign(abs(D) ** n, D)

    def rhs(t, y):
        x_m, phi, x_f, x_r, v_m, w_phi, v_f, v_r = y
        u_f, du_f = p.A * math.sin(w * t), p.A * w * math.cos(w * t)
        u_r, du_r = p.A * math.sin(w * (t - T_d)), p.A * w * math.cos(w * (t - T_d))
        F_sf = law(p.k_fs, p.s_fs, x_m - x_f - a * phi) + law(p.c_fs, p.d_fs, v_m - v_f - a * w_phi)
        F_sr = law(p.k_rs, p.s_rs, x_m - x_r + b * phi) + law(p.c_rs, p.d_rs, v_m - v_r + b * w_phi)
        F_tf = law(p.k_ft, p.s_ft, x_f - u_f) + p.c_ft * (v_f - du_f)
        F_tr = law(p.k_rt, p.s_rt, x_r - u_r) + p.c_rt * (v_r - du_r)
        return [v_m, w_phi, v_f, v_r, (-F_sf - F_sr) / m, (a * F_sf - b * F_sr) / J,
                (F_sf - F_tf) / m_f, (F_sr - F_tr) / m_r]

    return rhs


def scipy_rk45_rms(p, grid: OutputGrid) -> float:
    """The naive baseline: per-run solve_ivp RK45 at rtol 1e-6 onto the grid, plain Python rhs."""
    fun = plain_python_rhs(p)
    t = grid.times()
    sol = solve_ivp(fun, (0.0, t[-1]), np.zeros(8), method="RK45", t_eval=t, rtol=1e-6, atol=1e-9)
    acc = np.array([fun(ti, yi)[4] for ti, yi in zip(t, sol.y.T)])
    return float(np.sqrt(np.mean(acc ** 2)))


def stiff_region(params) -> bool:
    return smallest_exponent(params) < STIFF_BELOW


def low_exponent_line(points, results, accuracy, scale=1.0, label="low-exponent region"):
    """The runs on the stiff path: runs, wall, DELTA reached, worst error estimate."""
    stiff = [(pt, r) for pt, r in zip(points, results) if r.solver.get("path") == "stiff"]
    if not stiff:
        print(f"  {label}: no runs on the stiff path")
        return
    wall = sum(r.stats.wall_s for _, r in stiff)
    steps = sum(r.stats.steps for _, r in stiff)
    ok = [(pt, r) for pt, r in stiff if r.ok]
    (n, lvl, _), worst = max(ok, key=lambda item: item[1].error_estimate) if ok else ((0, 0, 0), None)
    reached = Counter(r.solver["linear_core"] for _, r in ok)
    scaled = f" (x{scale:g}: {len(stiff) * scale:.0f} runs, {wall * scale:.0f} s)" if scale != 1 else ""
    print(f"  {label} (stiff path, smallest exponent < {STIFF_BELOW:g}): {len(stiff)} runs, "
          f"{wall:.1f} s wall, {steps / 1e6:.2f}M Radau steps "
          f"({wall / steps * 1e6:.2f} us/step){scaled}; {len(stiff) - len(ok)} failed; "
          f"DELTA reached " + ", ".join(f"{d:g} x{c}" for d, c in sorted(reached.items()))
          + (f"; worst error estimate {worst.error_estimate:.2g} ({n} at {lvl} %); "
             f"{sum(r.error_estimate > accuracy for _, r in ok)} runs looser than {accuracy:g}"
             if worst else ""))


def section_baseline(accuracy):
    p0 = nominal()
    default = Settings(accuracy=accuracy)
    simulate(p0, default)  # compiled (numba cache) outside the timings
    simulate(p0.replace(d_rs=0.3), Settings(grid=OutputGrid(t_end=1.0), path="stiff"))
    start = time.perf_counter()
    for _ in range(3):
        scipy_rk45_rms(p0, OutputGrid())
    baseline = (time.perf_counter() - start) / 3
    start = time.perf_counter()
    for _ in range(20):
        r = simulate(p0, default)
    fast = (time.perf_counter() - start) / 20
    print(f"baseline at nominal: scipy solve_ivp RK45 rtol 1e-6, plain-Python rhs: "
          f"{baseline * 1e3:.0f} ms/run; the default (compiled DOP853 rtol {default.rtol:g}, "
          f"{r.stats.steps} steps): {fast * 1e3:.2f} ms/run; ratio {baseline / fast:.0f}x  [{load()}]")
    return baseline


def section_estimate(names, every, accuracy, baseline):
    levels = tuple(DEFAULT_LEVELS[::every])
    n_full = len(names) * len(DEFAULT_LEVELS)
    points = study_points(names, levels)
    scale = len(DEFAULT_LEVELS) / len(levels)
    results, wall = run_all(points, Settings(accuracy=accuracy))
    estimate = wall * scale
    print(f"full-study estimate: {len(points)} runs (every {every}th level) in {wall:.1f} s "
          f"-> {n_full} runs about {estimate:.0f} s; baseline {n_full} x {baseline:.2f} s = "
          f"{n_full * baseline:.0f} s; ratio about {n_full * baseline / estimate:.1f}x  [{load()}]")
    stiff = np.array([stiff_region(p) for _, _, p in points])
    walls = np.array([r.stats.wall_s for r in results])
    failed = sum(not r.ok for r in results)
    print(f"  explicit region: {(~stiff).sum()} runs, {walls[~stiff].sum():.1f} s "
          f"({walls[~stiff].mean() * 1e3:.2f} ms/run) -> about {walls[~stiff].sum() * scale:.0f} s "
          f"in the study; stiff region: {stiff.sum()} runs, {walls[stiff].sum():.1f} s -> about "
          f"{walls[stiff].sum() * scale:.0f} s; {failed} failed")
    rows = defaultdict(float)
    for (n, _, _), w in zip(points, walls):
        rows[n] += w
    heavy = sorted(rows.items(), key=lambda kv: -kv[1])[:6]
    print("  heaviest rows (x scale): " + ", ".join(f"{n} {w * scale:.0f} s" for n, w in heavy))
    low_exponent_line(points, results, accuracy, scale)
    return points, results


def section_full(accuracy, baseline):
    out = Path(tempfile.mkdtemp(prefix="bench-analytic-study-"))
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    command = [sys.executable, "-m", "compare", "sweep", "--model", "analytic", "--out",
               str(out), "--quiet"]
    if accuracy != STUDY_ACCURACY:
        command += ["--accuracy", repr(accuracy)]
    before = load()
    start = time.perf_counter()
    subprocess.run(command, check=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - start
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    p0 = nominal()
    ok = [r for r in rows if r["status"] == "ok"]
    print(f"full study measured: `{' '.join(command[1:])}`: {len(rows)} runs, {len(ok)} ok, "
          f"{wall:.0f} s wall; baseline {len(rows) * baseline:.0f} s; ratio "
          f"{len(rows) * baseline / wall:.1f}x  [before: {before}; after: {load()}]")
    low = [r for r in rows if stiff_region(p0.replace({r["param"]: float(r["value"])}))]
    est = [float(r["error_estimate"]) for r in low if r["status"] == "ok"]
    worst = max(low, key=lambda r: float(r["error_estimate"] or 0)) if low else None
    print(f"  low-exponent region from the store: {len(low)} runs, "
          f"{sum(float(r['wall_s']) for r in low):.0f} s summed run wall, "
          f"{sum(int(r['steps']) for r in low) / 1e6:.1f}M steps, "
          f"{len(low) - len(est)} failed; worst error estimate "
          f"{max(est):.2g} ({worst['param']} at {worst['level_pct']} %); "
          f"{sum(e > accuracy for e in est)} runs above {accuracy:g}, "
          f"{sum(e > 1e-3 for e in est)} above 1e-3")
    rows_wall = defaultdict(float)
    for r in rows:
        rows_wall[r["param"]] += float(r["wall_s"])
    heavy = sorted(rows_wall.items(), key=lambda kv: -kv[1])[:6]
    print("  heaviest rows: " + ", ".join(f"{n} {w:.0f} s" for n, w in heavy)
          + f"; store {out}")


def section_accuracy(names, accuracy):
    points = study_points(names, SAMPLE_LEVELS)
    default = Settings(accuracy=accuracy)
    start = time.perf_counter()
    worst_explicit, worst_stiff, above, within_bar, n_stiff = (0.0, None), (0.0, None), 0, 0, 0
    for n, lvl, p in points:
        r = simulate(p, default)
        stiff = r.solver.get("path") == "stiff"
        ref = simulate(p, Settings(accuracy=REFERENCE_STIFF_ACCURACY) if stiff
                       else Settings(**REFERENCE_EXPLICIT))
        if not (r.ok and ref.ok):
            print(f"  {n} at {lvl} %: {r.status} / reference {ref.status}: {r.reason or ref.reason}")
            continue
        e = abs(r.rms - ref.rms) / ref.rms
        above += e > accuracy
        if stiff:
            n_stiff += 1
            bar = max(r.error_estimate, ref.error_estimate, accuracy)
            within_bar += e <= bar
            if e > bar:
                print(f"  outside its error bar: {n} at {lvl} %: {r.rms:.7g} (estimate "
                      f"{r.error_estimate:.2g}) against {ref.rms:.7g} (estimate "
                      f"{ref.error_estimate:.2g}): {e:.2g}")
            worst_stiff = max(worst_stiff, (e, f"{n} at {lvl} %, estimate {r.error_estimate:.2g}"))
        else:
            worst_explicit = max(worst_explicit, (e, f"{n} at {lvl} %"))
    print(f"accuracy check: {len(points)} runs ({len(names)} parameters x levels "
          f"{', '.join(map(str, SAMPLE_LEVELS))} %) against a tight reference, "
          f"{time.perf_counter() - start:.0f} s  [{load()}]")
    print(f"  explicit path ({len(points) - n_stiff} runs, reference DOP853 rtol 1e-12): worst "
          f"{worst_explicit[0]:.2g} ({worst_explicit[1]}) against the target {accuracy:g}")
    if n_stiff:
        print(f"  stiff path ({n_stiff} runs, reference: the continuation at accuracy "
              f"{REFERENCE_STIFF_ACCURACY:g}): worst {worst_stiff[0]:.2g} ({worst_stiff[1]}); "
              f"{within_bar} of {n_stiff} within max(own estimate, reference's, target)")
    print(f"  runs above the target {accuracy:g}: {above} of {len(points)}")


def section_growth(points, accuracy, growth_max):
    default = Settings(accuracy=accuracy)
    region = [pt for pt in points if not stiff_region(pt[2])]
    print(f"cost growth (runs/s), runs drawn from the explicit region in study order:  [{load()}]")
    for n in (10, 100, 1000, 4600):
        if n > growth_max:
            break
        chunk = (region * (n // max(len(region), 1) + 1))[:n]
        _, w = run_all(chunk, default)
        print(f"  {n:5d} runs: {n / w:7.1f} runs/s")
    print("cost per run against simulated time (nominal; the fastest of 5 after one unmeasured):")
    for t_end in (10.0, 50.0, 200.0):
        s = Settings(grid=OutputGrid(t_end=t_end), accuracy=accuracy)
        r = simulate(nominal(), s)
        best = math.inf
        for _ in range(5):
            start = time.perf_counter()
            simulate(nominal(), s)
            best = min(best, time.perf_counter() - start)
        print(f"  {t_end:5.0f} s simulated: {best * 1e3:.1f} ms/run ({r.stats.steps} steps)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true",
                    help="also run and time the full default study (python -m compare sweep)")
    ap.add_argument("--every", type=int, default=10, help="the estimate's level stride")
    ap.add_argument("--params", default=",".join(NAMES))
    ap.add_argument("--accuracy", type=float, default=STUDY_ACCURACY,
                    help="relative RMS accuracy of the runs (the sweep's default)")
    ap.add_argument("--growth-max", type=int, default=4600, help="largest run count of the growth")
    args = ap.parse_args()
    names = parse_param_names(args.params)
    print(f"analytic model at accuracy {args.accuracy:g}: {len(names)} parameters, levels "
          f"1..200 %, 50 s records; stiff path below an exponent of {STIFF_BELOW:g}")
    baseline = section_baseline(args.accuracy)
    points, _ = section_estimate(names, args.every, args.accuracy, baseline)
    if args.full:
        section_full(args.accuracy, baseline)
    section_accuracy(names, args.accuracy)
    section_growth(study_points(names, DEFAULT_LEVELS), args.accuracy, args.growth_max)


if __name__ == "__main__":
    main()
