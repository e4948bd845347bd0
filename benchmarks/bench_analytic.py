"""Speed and accuracy of the analytic model over the full OAT study (run by hand).

    python benchmarks/bench_analytic.py [--levels 1:200:1] [--params NAME,...]
                                        [--baseline-sample 20] [--accuracy 1e-5] [--quick]

Prints, all measured in this run:
  - the study (23 parameters x levels) on the default paths (compiled DOP853 at
    default tolerances; the stiff path below an exponent of 0.5) at the given
    accuracy: wall time, runs/s, failures and their reasons;
  - the low-exponent region on its own line: the runs on the stiff path (compiled
    Radau, DELTA continuation), their wall time, the DELTA reached, the worst
    error estimate, and how many runs stopped looser than the accuracy;
  - the accuracy of the explicit runs: the largest relative RMS difference against
    compiled DOP853 at rtol 1e-10 (the reference, itself checked against scipy's
    DOP853 in the tests);
  - the baseline: per-run scipy solve_ivp (RK45, rtol 1e-6) on a sample of the
    same runs, extrapolated to the study, and the speed-up ratio;
  - the regions separately: exponents below 0.6 (infinite force-law slope at
    zero) against the rest, so the headline figure hides nothing;
  - how cost grows: runs/s at 10, 100, 1000 runs and the whole study; cost per
    run against simulated time (10, 50, 200 s).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analytic_model import Settings, simulate  # noqa: E402
from firetruck_core import NAMES, OutputGrid, nominal  # noqa: E402
from firetruck_core.parameters import EXPONENT_NAMES  # noqa: E402
from analytic_model.simulate import STIFF_BELOW  # noqa: E402
from compare.plan import parse_levels, parse_param_names  # noqa: E402


def study_points(names, levels):
    p0 = nominal()
    return [(n, lvl, p0.replace({n: p0[n] * lvl / 100})) for n in names for lvl in levels]


def low_exponent(name, params) -> bool:
    return name in EXPONENT_NAMES and params[name] < 0.6


def run_all(points, settings):
    out = []
    start = time.perf_counter()
    for name, lvl, p in points:
        out.append(simulate(p, settings))
    return out, time.perf_counter() - start


def low_exponent_line(points, results, accuracy):
    """The runs on the stiff path: runs, wall, DELTA reached, worst error estimate."""
    stiff = [(pt, r) for pt, r in zip(points, results) if r.solver.get("path") == "stiff"]
    if not stiff:
        print("  stiff path (low exponents): no runs")
        return
    wall = sum(r.stats.wall_s for _, r in stiff)
    ok = [(pt, r) for pt, r in stiff if r.ok]
    print(f"  stiff path (low exponents): {len(stiff)} runs, {wall:.1f} s "
          f"({wall / len(stiff):.2f} s/run), {len(stiff) - len(ok)} failed")
    if ok:
        reached = Counter(r.solver["linear_core"] for _, r in ok)
        (n, lvl, _), r = max(ok, key=lambda item: item[1].error_estimate)
        looser = sum(r_.error_estimate > accuracy for _, r_ in ok)
        print("    DELTA reached: " + ", ".join(f"{d:g} x{c}" for d, c in sorted(reached.items())))
        print(f"    worst error estimate {r.error_estimate:.2g} ({n} at {lvl} %); "
              f"{looser} runs looser than the accuracy {accuracy:g}")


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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", default="1:200:1")
    ap.add_argument("--params", default=",".join(NAMES))
    ap.add_argument("--baseline-sample", type=int, default=20)
    ap.add_argument("--accuracy", type=float, default=1e-5,
                    help="relative RMS accuracy of the runs (the sweep's target)")
    ap.add_argument("--quick", action="store_true", help="levels 1:200:10, for a first look")
    args = ap.parse_args()
    levels = parse_levels("1:200:10" if args.quick else args.levels)
    names = parse_param_names(args.params)
    points = study_points(names, levels)
    fast = Settings(accuracy=args.accuracy)
    reference = Settings(rtol=1e-10, atol=1e-13, path="explicit")
    # compile (numba cache) outside the timings, both paths
    simulate(nominal(), fast)
    simulate(nominal().replace(d_rs=0.3), Settings(grid=OutputGrid(t_end=1.0), path="stiff"))

    print(f"analytic study: {len(names)} parameters x {len(levels)} levels = {len(points)} runs")
    print(f"default paths: compiled DOP853 rtol={fast.rtol:g} atol={fast.atol:g}; "
          f"compiled Radau with DELTA continuation below an exponent of {STIFF_BELOW:g}, "
          f"accuracy {fast.accuracy:g}; step budget {fast.max_steps}")
    results, wall = run_all(points, fast)
    low = np.array([low_exponent(n, p) for n, _, p in points])
    walls = np.array([r.stats.wall_s for r in results])
    ok = np.array([r.ok for r in results])
    print(f"  study wall {wall:.1f} s ({len(points) / wall:.1f} runs/s); "
          f"{(~ok).sum()} failed")
    print(f"  exponents >= 0.6 and other parameters: {(~low).sum()} runs, "
          f"{walls[~low].sum():.1f} s, {(~ok[~low]).sum()} failed")
    print(f"  exponents  < 0.6: {low.sum()} runs, {walls[low].sum():.1f} s, "
          f"{(~ok[low]).sum()} failed")
    reasons = {}
    for (n, lvl, _), r in zip(points, results):
        if not r.ok:
            reasons.setdefault(r.reason.split(":")[0], []).append(f"{n}@{lvl}%")
    for reason, where in reasons.items():
        print(f"    failed ({reason}): {len(where)} runs, e.g. {', '.join(where[:6])}")
    low_exponent_line(points, results, args.accuracy)

    print(f"reference: compiled DOP853 rtol={reference.rtol:g} atol={reference.atol:g}, "
          "the runs on the explicit path")
    explicit = [(pt, r) for pt, r in zip(points, results) if r.solver.get("path") == "explicit"]
    ref_results, ref_wall = run_all([pt for pt, _ in explicit], reference)
    errors = []
    for ((n, lvl, _), r), ref in zip(explicit, ref_results):
        if r.ok and ref.ok and ref.rms > 0:
            errors.append((abs(r.rms - ref.rms) / ref.rms, n, lvl))
    errors.sort(reverse=True)
    worst = errors[0] if errors else (float("nan"), "-", 0)
    print(f"  reference wall {ref_wall:.1f} s; compared {len(errors)} runs; "
          f"largest relative RMS difference {worst[0]:.2e} ({worst[1]} at {worst[2]} %)")
    print(f"  runs above 1e-7: {sum(e[0] > 1e-7 for e in errors)}")

    rng = np.random.default_rng(0)
    sample = [points[i] for i in rng.choice(np.flatnonzero(~low), size=min(
        args.baseline_sample, int((~low).sum())), replace=False)]
    start = time.perf_counter()
    for _, _, p in sample:
        scipy_rk45_rms(p, OutputGrid())
    per_run_baseline = (time.perf_counter() - start) / len(sample)
    per_run_fast = walls[~low].mean()
    print(f"baseline: per-run scipy solve_ivp RK45 rtol 1e-6, plain-Python rhs, "
          f"{len(sample)} sampled runs "
          f"(exponents >= 0.6): {per_run_baseline * 1e3:.1f} ms/run, "
          f"extrapolated {per_run_baseline * (~low).sum():.0f} s for those runs")
    print(f"  fast path on the same region: {per_run_fast * 1e3:.1f} ms/run; "
          f"ratio {per_run_baseline / per_run_fast:.1f}x")

    print("cost growth (runs/s), runs drawn from the region of exponents >= 0.6:")
    region = [pt for pt, is_low in zip(points, low) if not is_low]
    for n in (10, 100, 1000, 4600):
        chunk = (region * (n // max(len(region), 1) + 1))[:n]
        _, w = run_all(chunk, fast)
        print(f"  {n:5d} runs: {n / w:7.1f} runs/s")
    print(f"  the whole study above ({len(points)} runs, all regions): "
          f"{len(points) / wall:7.1f} runs/s")
    print("cost per run against simulated time (nominal):")
    for t_end in (10.0, 50.0, 200.0):
        s = Settings(grid=OutputGrid(t_end=t_end))
        start = time.perf_counter()
        for _ in range(5):
            simulate(nominal(), s)
        print(f"  {t_end:5.0f} s simulated: {(time.perf_counter() - start) / 5 * 1e3:.1f} ms/run")


if __name__ == "__main__":
    main()
