"""What each global method costs on the analytic truck: a small study of each (run by hand).

    python benchmarks/bench_gsa_methods.py --out DIR [--jobs 2] [--model analytic]

Runs, into DIR/<case>, one small study per method through compare's API (the engine and
store of `python -m compare gsa`), then reads each store back and prints, per case: the
design, the runs (and how many failed), the wall clock of the study, the time per run
from the store's own `wall_s` column (mean, median, largest: a run of the truck costs
more where the low exponents take the stiff path), the time to build the report (the
estimators, the bootstrap intervals and the convergence subsets), and the warnings
count. Last, the Sobol' case is grown from N = 16 to 32 on its own store, and the runs
that second session made are counted (only the new samples run).

A case already in DIR is not rerun (the stores resume): delete DIR to measure again.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

import compare
from compare import store

TOP6 = ["lambda", "s_rs", "a", "A", "v", "s_ft"]  # Morris' six highest (the docs' study)


def cases(model: str) -> dict:
    return {
        "morris-r4-all23": compare.Morris(models=model, trajectories=4),
        "sobol-n16-top6": compare.Sobol(models=model, params=TOP6, samples=16),
        "sobol-n8-truck-groups": compare.Sobol(models=model, groups="truck", samples=8),
        "fast-n65-top6": compare.FAST(models=model, params=TOP6, samples=65),
        "delta-n200-all23": compare.Delta(models=model, samples=200),
        "pawn-n200-all23": compare.PAWN(models=model, samples=200),
    }


def per_run(directory) -> dict:
    rows = store.read_rows(directory)
    walls = [r["wall_s"] for r in rows]
    return {"runs": len(rows), "failed": sum(r["status"] == "failed" for r in rows),
            "mean_s": statistics.fmean(walls), "median_s": statistics.median(walls),
            "max_s": max(walls), "sum_s": sum(walls)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--model", default="analytic")
    args = p.parse_args()
    out = Path(args.out)
    print(f"load average at start: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    table = {}
    for name, study in cases(args.model).items():
        t0 = time.perf_counter()
        result = study.run(out / name, jobs=args.jobs)
        wall = time.perf_counter() - t0
        t0 = time.perf_counter()
        report = compare.GlobalResult(out / name).report
        analysis = time.perf_counter() - t0
        table[name] = {"cost": study.cost().split(", ")[0], "study_wall_s": wall,
                       "new_runs": result.sweep.new, "report_s": analysis,
                       "warnings": len(report["warnings"]), **per_run(out / name)}
        r = table[name]
        print(f"{name}: {r['runs']} runs ({r['failed']} failed, {r['new_runs']} new) in "
              f"{wall:.1f} s with {args.jobs} jobs; per run (wall_s) mean {r['mean_s']:.3f} s, "
              f"median {r['median_s']:.3f} s, largest {r['max_s']:.2f} s; report "
              f"{analysis:.1f} s; {r['warnings']} warnings", flush=True)
    grown = compare.Sobol(models=args.model, params=TOP6, samples=32)
    t0 = time.perf_counter()
    result = grown.run(out / "sobol-n16-top6", jobs=args.jobs)
    print(f"sobol-n16-top6 grown to N = 32: {result.sweep.new} new runs (of "
          f"{grown.n_runs()}) in {time.perf_counter() - t0:.1f} s; the store's last session "
          f"logged {store.read_provenance(out / 'sobol-n16-top6')['sessions'][-1]['new_runs']}")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")
    (out / "bench.json").write_text(json.dumps(table, indent=1) + "\n")


if __name__ == "__main__":
    main()
