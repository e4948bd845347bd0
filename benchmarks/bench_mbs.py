"""Speed and accuracy of the MBS model: the default against its baselines, measured in one run.

    python benchmarks/bench_mbs.py [--levels 10:200:38] [--repeat 3] [--region-only]
                                   [--region-reference] [--road-only] [--accuracy 1e-5]
                                   [--region-sample 5:60:5 [--baseline DIR]]

Prints per-run wall time of a checked 50 s `simulate()` at nominal for
  - the default (`mbs_model.Settings()`, accuracy 1e-6),
  - the default at the study's accuracy (--accuracy, default compare.engine.models.STUDY_ACCURACY),
    and the same with Python user functions,
  - the reference path (`Settings(**mbs_model.REFERENCE)`, the previous default),
  - the same model with Python user functions at the default's solver setting,
  - exudyn.processing.ParameterVariation driving the Python-user-function model
    (useMultiProcessing=False: one process, the fair single-core comparison),
with the ratios; then, at --accuracy, a sample of the OAT study (every parameter at --levels) against the
analytic reference (exact kinematics, DOP853 rtol 1e-10, atol 1e-13) with the full-study
estimate; runs/s at 10, 100, 1000 runs (1 s simulated each: the cost between runs); and
the cost per run against simulated time (10, 50, 200 s); the low-exponent region (REGION:
path, DELTA reached, error estimate, wall time per run; with --region-reference the difference
from the analytic model at the same DELTA). Wall times are the minimum of --repeat (the
machine is shared; the region runs once); step counts are exact.

--region-sample START:STOP:STEP: only the six exponent rows at these levels (percent), the
wall per row; with --baseline DIR the same points also with the mbs_model found in DIR (a
checkout of an earlier revision: `git archive REV | tar -x -C DIR`) in a second process, the
two taking turns point by point (one at a time), old against new per row; with
--region-reference the largest |MBS - analytic| / error estimate per row (analytic model at
each run's final DELTA, `reference_at`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np
from exudyn.processing import ParameterVariation

import analytic_model
import mbs_model
from compare.engine.plan import STUDY_ACCURACY
from firetruck_core.parameters import NAMES, nominal
from firetruck_core.response import OutputGrid

STUDY_RUNS = 23 * 200


def best_of(repeat, fn):
    """(minimum wall time, last result) of `repeat` calls."""
    walls, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        walls.append(time.perf_counter() - start)
    return min(walls), result


def per_run_costs(repeat: int, accuracy: float) -> dict[str, float]:
    p = nominal()
    default = mbs_model.Settings()
    python_uf = mbs_model.Settings(user_functions="python")
    study = mbs_model.Settings(accuracy=accuracy)
    study_python = mbs_model.Settings(accuracy=accuracy, user_functions="python")
    cases = {
        "default (symbolic UFs)": lambda: mbs_model.simulate(p, default),
        f"accuracy {accuracy:g} (symbolic UFs)": lambda: mbs_model.simulate(p, study),
        f"accuracy {accuracy:g}, Python UFs": lambda: mbs_model.simulate(p, study_python),
        "reference path (1 ms, end-of-step acc.)":
            lambda: mbs_model.simulate(p, mbs_model.Settings(**mbs_model.REFERENCE)),
        "Python UFs, default solver setting": lambda: mbs_model.simulate(p, python_uf),
    }
    for model in ("symbolic", "python"):  # build both systems before timing anything
        mbs_model.simulate(p, mbs_model.Settings(user_functions=model, accuracy_check=False,
                                                 grid=OutputGrid(t_end=0.1)))
    costs = {}
    for name, fn in cases.items():
        wall, r = best_of(repeat, fn)
        assert r.ok, r.reason
        costs[name] = wall
        print(f"  {name:44s} {wall * 1e3:8.1f} ms   {r.stats.steps:6d} steps, "
              f"accepted h = {r.solver['step_size'] * 1e3:g} ms, RMS {r.rms:.9f}")

    # Exudyn's own driver: one parameter varied over a few values, the Python-UF model.
    values = [p.k_rs * f for f in (0.9, 1.0, 1.1)]

    def one_case(parameters):
        return mbs_model.simulate(p.replace(k_rs=parameters["k_rs"]), python_uf).rms

    start = time.perf_counter()
    _, rms_values = ParameterVariation(one_case, {"k_rs": values}, useMultiProcessing=False,
                                       showProgress=False)
    wall = (time.perf_counter() - start) / len(values)
    costs["ParameterVariation, Python UFs (1 process)"] = wall
    print(f"  {'ParameterVariation, Python UFs (1 process)':44s} {wall * 1e3:8.1f} ms   "
          f"per case, {len(values)} cases of k_rs")
    base = costs["default (symbolic UFs)"]
    print("  ratios against the default:")
    for name, wall in costs.items():
        if name != "default (symbolic UFs)":
            print(f"    {name:44s} {wall / base:6.2f}x")
    print(f"  at accuracy {accuracy:g}: Python UFs / symbolic UFs = "
          f"{costs[f'accuracy {accuracy:g}, Python UFs'] / costs[f'accuracy {accuracy:g} (symbolic UFs)']:.2f}x")
    return costs


def study_sample(levels: list[int], accuracy: float) -> None:
    p0 = nominal()
    settings = mbs_model.Settings(accuracy=accuracy)
    walls, steps, errors, flagged, worst = [], [], [], [], (0.0, None)
    beyond = []  # runs whose difference from the reference exceeds their own estimate
    region_walls = []
    for name in NAMES:
        for level in levels:
            p = p0.replace({name: p0[name] * level / 100})
            start = time.perf_counter()
            r = mbs_model.simulate(p, settings)
            walls.append(time.perf_counter() - start)
            steps.append(r.stats.steps)
            if not r.ok:
                flagged.append(f"{name}@{level}%")
                continue
            if r.solver["path"] == "stiff":  # its limit estimate, compared at its last DELTA
                ref = reference_at(p, r.solver["linear_core"])
            else:
                ref = analytic_model.simulate(p, analytic_model.Settings(
                    kinematics="exact", rtol=1e-10, atol=1e-13))
            if not ref.ok:
                flagged.append(f"{name}@{level}% (accepted, reference failed)")
                continue
            e = abs(r.rms - ref.rms) / ref.rms
            errors.append(e)
            if r.solver["path"] == "stiff":
                region_walls.append(walls[-1])
            if e > r.error_estimate:
                beyond.append(f"{name}@{level}% ({e:.1e} > {r.error_estimate:.1e})")
            if e > worst[0]:
                worst = (e, f"{name}@{level}%, {r.solver['path']} path")
    n = len(walls)
    mean = float(np.mean(walls))
    print(f"  {n} runs (23 parameters x levels {levels} %): mean {mean * 1e3:.0f} ms/run, "
          f"median {np.median(walls) * 1e3:.0f} ms, max {max(walls):.2f} s, "
          f"mean {np.mean(steps):.0f} steps/run")
    print(f"  accuracy {accuracy:g}: {len(errors)} accepted and compared, worst relative RMS "
          f"error {worst[0]:.2e} ({worst[1]}), {sum(e > accuracy for e in errors)} above "
          f"{accuracy:g}; beyond their own estimate: {len(beyond)}: {', '.join(beyond) or '-'}")
    print(f"  flagged (status failed): {len(flagged)}: {', '.join(flagged) or '-'}")
    print(f"  full-study estimate ({STUDY_RUNS} runs, this sample's mean): "
          f"{mean * STUDY_RUNS / 60:.1f} min (target 10 min = 130 ms/run); stiff-path runs "
          f"{len(region_walls)} of {n}, {sum(region_walls):.0f} s of {sum(walls):.0f} s")


# The low-exponent region (issue 12): points in percent of nominal, and the runs the
# explicit check refused in the committed study (lambda, m_r) that reach the stiff path.
REGION = (("d_rs", 5), ("d_rs", 10), ("d_rs", 20), ("d_rs", 30),
          ("s_rs", 5), ("s_rs", 10), ("s_rs", 20), ("s_rs", 30),
          ("s_ft", 10), ("s_ft", 20), ("s_ft", 30), ("s_rt", 10), ("s_rt", 20), ("s_rt", 30),
          ("s_fs", 10), ("s_fs", 20), ("s_fs", 30), ("d_fs", 10), ("d_fs", 20), ("d_fs", 30),
          ("lambda", 1), ("lambda", 2), ("lambda", 5), ("m_r", 1), ("m_r", 2))


def reference_at(p, delta: float):
    """The analytic model, exact kinematics, solved tight at the MBS's final DELTA: scipy's
    Radau (rtol 1e-8, atol 1e-12) where a damper law has a core (a stiff decay), else the
    compiled DOP853 at rtol 1e-10 (a spring core is an oscillation, not stiff for it)."""
    if delta > 0 and min(p.d_fs, p.d_rs) < 1.0:
        settings = analytic_model.Settings(kinematics="exact", backend="scipy", method="Radau",
                                           linear_core=delta, rtol=1e-8, atol=1e-12,
                                           max_wall_s=3600.0)
    else:
        settings = analytic_model.Settings(kinematics="exact", linear_core=delta, rtol=1e-10,
                                           atol=1e-13, max_steps=100_000_000)
    return analytic_model.simulate(p, settings)


def region(points, with_reference: bool, accuracy: float) -> None:
    """One `simulate()` at `accuracy` per point: path, integrator, DELTA reached, error
    estimate, wall time; with_reference: the relative RMS difference from `reference_at`."""
    p0 = nominal()
    settings = mbs_model.Settings(accuracy=accuracy)
    walls, worst, failed_runs, reached, worst_diff = [], (0.0, None), [], [], (0.0, None)
    for name, level in points:
        p = p0.replace({name: p0[name] * level / 100})
        start = time.perf_counter()
        r = mbs_model.simulate(p, settings)
        walls.append(time.perf_counter() - start)
        label = f"{name}@{level}%"
        if not r.ok:
            failed_runs.append(label)
            print(f"  {label:11s} FAILED after {walls[-1]:6.1f} s: {r.reason}", flush=True)
            continue
        delta = r.solver.get("linear_core") or 0.0
        deltas = [level_["delta"] for level_ in r.solver.get("levels", [])]
        if delta > 0:
            reached.append(delta)
        line = (f"  {label:11s} {r.solver['path']:8s} {r.solver['method']:11s} "
                f"DELTA {delta:7.0e} (levels {len(deltas)}) h {r.solver['step_size']:.3g} s  "
                f"RMS {r.rms:.7f}  error estimate {r.error_estimate:.1e}  {walls[-1]:6.1f} s "
                f"{r.stats.steps:8d} steps")
        if r.error_estimate > worst[0]:
            worst = (r.error_estimate, label)
        if with_reference:
            ref = reference_at(p, delta)
            if ref.ok:
                diff = abs(r.rms - ref.rms) / ref.rms
                if diff > worst_diff[0]:
                    worst_diff = (diff, label)
                line += (f"  | analytic at this DELTA: {ref.rms:.7f}, difference {diff:.1e}"
                         f"{' BEYOND the estimate' if diff > r.error_estimate else ''}"
                         f" ({ref.stats.wall_s:.0f} s)")
            else:
                line += f"  | analytic failed: {ref.reason}"
        print(line, flush=True)
    print(f"  {len(points)} runs: wall {sum(walls):.0f} s (mean {np.mean(walls):.1f} s, max "
          f"{max(walls):.1f} s), DELTA reached "
          + (f"{min(reached):.0e} .. {max(reached):.0e} ({len(reached)} continued runs)"
             if reached else "-")
          + f", worst error estimate {worst[0]:.1e} ({worst[1]}), "
          + (f"worst difference from the analytic model {worst_diff[0]:.1e} ({worst_diff[1]}), "
             if with_reference else "")
          + f"failed {len(failed_runs)}: {', '.join(failed_runs) or '-'}")


EXPONENTS = ("s_fs", "s_rs", "s_ft", "s_rt", "d_fs", "d_rs")


def run_point(name: str, level: int, accuracy: float) -> dict:
    """One `simulate()` at name = level % of nominal: what --region-sample compares."""
    p0 = nominal()
    p = p0.replace({name: p0[name] * level / 100})
    start = time.perf_counter()
    r = mbs_model.simulate(p, mbs_model.Settings(accuracy=accuracy))
    wall = time.perf_counter() - start
    return {"name": name, "level": level, "wall": wall, "ok": r.ok, "reason": r.reason,
            "rms": r.rms, "estimate": r.error_estimate, "steps": r.stats.steps,
            "delta": r.solver.get("linear_core") or 0.0,
            "levels": len(r.solver.get("levels", []))}


def baseline_worker(accuracy: float) -> int:
    """--baseline-worker: run_point for each 'name level' line of stdin, one JSON line out."""
    for line in sys.stdin:
        name, level = line.split()
        print(json.dumps(run_point(name, int(level), accuracy)), flush=True)
    return 0


def region_sample(names, levels: list[int], baseline: str | None, with_reference: bool,
                  accuracy: float) -> None:
    """The exponent rows `names` at `levels`: wall per row and point; with `baseline` the
    same points with that directory's mbs_model, alternating point by point; with_reference:
    |MBS - analytic| / estimate, the analytic model at the run's final DELTA (the step error)
    and at DELTA / 100 (with the DELTA error of the levels not run)."""
    worker = None
    if baseline:
        env = {**os.environ, "PYTHONPATH": os.path.abspath(baseline)}
        worker = subprocess.Popen([sys.executable, os.path.abspath(__file__),
                                   "--baseline-worker", "--accuracy", str(accuracy)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                  env=env, cwd=os.path.abspath(baseline))
    rows = {}
    for name in names:
        for level in levels:
            runs = {}
            if worker:
                worker.stdin.write(f"{name} {level}\n")
                worker.stdin.flush()
                runs["old"] = json.loads(worker.stdout.readline())
            runs["new"] = run_point(name, level, accuracy)
            line = f"  {name}@{level:3d}%"
            for kind, r in runs.items():
                line += (f"  {kind}: {r['wall']:6.1f} s, {r['levels']} levels, DELTA "
                         f"{r['delta']:5.0e}, RMS {r['rms']:.6f} +- {r['estimate']:.1e}"
                         if r["ok"] else f"  {kind}: {r['wall']:6.1f} s FAILED: {r['reason']}")
            new = runs["new"]
            if with_reference and new["ok"]:
                p0 = nominal()
                ratios = []
                for delta in ((new["delta"], new["delta"] / 100) if new["delta"] else (0.0,)):
                    ref = reference_at(p0.replace({name: p0[name] * level / 100}), delta)
                    ratios.append(abs(new["rms"] - ref.rms) / ref.rms / new["estimate"]
                                  if ref.ok else math.nan)
                new["ratio"] = max(ratios)
                line += ("  |new - analytic| / estimate "
                         + ", ".join(f"{x:.2g}" for x in ratios))
            print(line, flush=True)
            rows.setdefault(name, []).append(runs)
    if worker:
        worker.stdin.close()
        worker.wait()
    print("  per row (wall summed over the sample, s):")
    for name, runs in rows.items():
        line = f"    {name}:"
        for kind in runs[0]:
            walls = [r[kind]["wall"] for r in runs]
            failed = sum(not r[kind]["ok"] for r in runs)
            line += f"  {kind} {sum(walls):7.1f} s (failed {failed})"
        if "old" in runs[0]:
            line += (f"  new / old {sum(r['new']['wall'] for r in runs) / sum(r['old']['wall'] for r in runs):.2f}")
        ratios = [r["new"]["ratio"] for r in runs if "ratio" in r["new"]]
        if ratios:
            line += f"  max |new - analytic| / estimate {max(ratios):.2g}"
        print(line, flush=True)


def scaling(repeat: int) -> None:
    # Short records (1 s) so that 1000 runs fit; the check refines more there (the transient
    # dominates the RMS), so the cost per integration step is the number to compare.
    short = mbs_model.Settings(grid=OutputGrid(t_end=1.0))
    p0 = nominal()
    for n in (10, 100, 1000):
        start = time.perf_counter()
        runs = [mbs_model.simulate(p0.replace(m=p0.m * (0.5 + i / n)), short) for i in range(n)]
        wall = time.perf_counter() - start
        steps = sum(r.stats.steps for r in runs)
        print(f"  {n:5d} runs of 1 s simulated: {n / wall:7.1f} runs/s "
              f"({wall / n * 1e3:.2f} ms/run, {wall / steps * 1e6:.2f} us per step, "
              f"{steps / n:.0f} steps/run)")
    for t_end in (10.0, 50.0, 200.0):
        settings = mbs_model.Settings(grid=OutputGrid(t_end=t_end))
        wall, r = best_of(repeat if t_end < 200 else 1, lambda: mbs_model.simulate(p0, settings))
        print(f"  {t_end:5.0f} s simulated: {wall:.3f} s/run ({wall / t_end * 1e3:.2f} ms per "
              f"simulated s, accepted h = {r.solver['step_size'] * 1e3:g} ms)")


def profile_road_cost(repeat: int) -> None:
    """Profile road cost per run: an ISO 8608 class C road (seed 1) against the sine road,
    nominal, 50 s, checked (what a study pays) and one unchecked run at 1.25 ms (the cost
    per step of reading the spline through the windows of mbs_model.truck.RoadWindows),
    beside the alternatives. The cases take turns in each of `repeat` rounds (the minimum
    counts), so that a change of the machine's load hits them alike."""
    from firetruck_core.road import parse_road
    from mbs_model.truck import Truck

    p = nominal()
    iso = parse_road("iso8608:C", 1)
    settings = {"sine, checked": mbs_model.Settings(),
                "iso8608:C, checked": mbs_model.Settings(road=iso),
                "sine, one run at 1.25 ms": mbs_model.Settings(accuracy_check=False),
                "iso8608:C, one run at 1.25 ms": mbs_model.Settings(road=iso, accuracy_check=False),
                "iso8608:C, Python UFs, one run at 1.25 ms":
                    mbs_model.Settings(road=iso, accuracy_check=False, user_functions="python")}
    runs = {name: (lambda s=s: mbs_model.simulate(p, s)) for name, s in settings.items()}

    # The alternative to the windows: symbolic suspensions, Python tire callbacks that look
    # the spline piece up directly (a separate system, so the cached one stays as it is).
    road, pieces = iso.road(p), iso.road(p).coefficients.tolist()
    system = Truck("symbolic", window=4)
    system.set_parameters(p, road=road)

    def tire(k, n, c, offset):
        def law(mbs, t, item, D, dD, stiffness, damping, force):
            s = p.v_ms * t - offset
            i = min(max(int((s - road.start) / road.spacing), 0), road.z.size - 2)
            x = min(max(s - (road.start + i * road.spacing), 0.0), road.spacing)
            c0, c1, c2, c3 = pieces[i]
            inside = road.start <= s <= road.end
            D_t = D - (c0 + x * (c1 + x * (c2 + x * c3)))
            dD_t = dD - (p.v_ms * (c1 + x * (2.0 * c2 + 3.0 * x * c3)) if inside else 0.0)
            return k * math.copysign(abs(D_t) ** n, D_t) + c * dD_t
        return law

    system.mbs.SetPreStepUserFunction(0)
    for connector, law in zip(system.connectors[2:], (tire(p.k_ft, p.s_ft, p.c_ft, 0.0),
                                                     tire(p.k_rt, p.s_rt, p.c_rt, p.L))):
        system.mbs.SetObjectParameter(connector, "springForceUserFunction", law)
    callbacks = "Python tire callbacks, one run at 1.25 ms"
    runs[callbacks] = lambda: system.run("RK44", 1.25e-3, 50.0, 0.01)

    results = {name: run() for name, run in runs.items()}  # builds every system first
    walls = {name: math.inf for name in runs}
    for _ in range(repeat):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            walls[name] = min(walls[name], time.perf_counter() - start)
    for name, r in results.items():
        if name == callbacks:
            difference = np.max(np.abs(r[2] - results["iso8608:C, one run at 1.25 ms"].body_acceleration))
            print(f"  {name:44s} {walls[name] * 1e3:8.1f} ms   {r[3]:6d} steps "
                  f"({walls[name] / r[3] * 1e6:.2f} us/step), symbolic suspensions; max "
                  f"difference from the windows {difference:.1e} m/s^2")
            continue
        assert r.ok, r.reason
        print(f"  {name:44s} {walls[name] * 1e3:8.1f} ms   {r.stats.steps:6d} steps "
              f"({walls[name] / r.stats.steps * 1e6:.2f} us/step), RMS {r.rms:.9f}")
    sine = walls["sine, one run at 1.25 ms"]
    print(f"  profile road cost per run: {walls['iso8608:C, checked'] / walls['sine, checked']:.2f}x"
          f" the sine's checked run, "
          f"{walls['iso8608:C, one run at 1.25 ms'] / sine:.2f}x per step (Python tire callbacks "
          f"{walls[callbacks] / sine:.2f}x, Python UFs "
          f"{walls['iso8608:C, Python UFs, one run at 1.25 ms'] / sine:.2f}x)")

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python benchmarks/bench_mbs.py")
    parser.add_argument("--levels", default="10:200:38", help="START:STOP:STEP in percent")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--region-only", action="store_true",
                        help="only the low-exponent region (the REGION points)")
    parser.add_argument("--region-params", metavar="NAMES",
                        help="with --region-only or --region-sample: only these parameters' "
                             "points (comma list)")
    parser.add_argument("--accuracy", type=float, default=STUDY_ACCURACY,
                        help="accuracy of the study sample and the region (default: the study's)")
    parser.add_argument("--region-reference", action="store_true",
                        help="compare each region point with the analytic model at its DELTA "
                             "(slow: minutes per spring point)")
    parser.add_argument("--region-sample", metavar="START:STOP:STEP",
                        help="only the six exponent rows at these levels, wall per row")
    parser.add_argument("--baseline", metavar="DIR",
                        help="with --region-sample: the same points with DIR's mbs_model")
    parser.add_argument("--baseline-worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--road-only", action="store_true",
                        help="only the profile road cost per run (profile_road_cost)")
    args = parser.parse_args(argv)
    if args.baseline_worker:
        return baseline_worker(args.accuracy)
    if args.region_sample:
        start, stop, step = (int(x) for x in args.region_sample.split(":"))
        print(f"exponent rows at {start}..{stop} % step {step} (accuracy {args.accuracy:g})"
              + (f", against {args.baseline}" if args.baseline else "") + ":")
        names = args.region_params.split(",") if args.region_params else EXPONENTS
        region_sample(names, list(range(start, stop + 1, step)), args.baseline,
                      args.region_reference, args.accuracy)
        return 0
    if args.road_only:
        print(f"profile road cost per run, nominal, 50 s (min of {args.repeat}):")
        profile_road_cost(args.repeat)
        return 0
    if args.region_only:
        print(f"low-exponent region (accuracy {args.accuracy:g}):")
        region([point for point in REGION if args.region_params is None
                or point[0] in args.region_params.split(",")], args.region_reference,
               args.accuracy)
        return 0
    start, stop, step = (int(x) for x in args.levels.split(":"))
    print(f"exudyn per-run cost, nominal, 50 s, checked (min of {args.repeat}):")
    per_run_costs(args.repeat, args.accuracy)
    print(f"profile road cost per run, nominal, 50 s (min of {args.repeat}):")
    profile_road_cost(args.repeat)
    print(f"study sample (accuracy {args.accuracy:g}) against the analytic reference:")
    study_sample(list(range(start, stop + 1, step)), args.accuracy)
    print("cost growth:")
    scaling(args.repeat)
    print(f"low-exponent region (accuracy {args.accuracy:g}):")
    region(REGION, args.region_reference, args.accuracy)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
