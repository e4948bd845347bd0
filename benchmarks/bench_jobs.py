"""Do worker processes pay on this machine? The same sweep with --jobs 1 and --jobs N (run by hand).

    python benchmarks/bench_jobs.py [--model analytic|mbs] [--params b,k_ft] [--levels 1:200:1]
                                    [--jobs 2] [--repeat 2]
    python benchmarks/bench_jobs.py --startup [--repeat 5]

--startup: the cost of starting a pool (compare/engine/schedule.py's POOL_START_S): a sweep of
two MBS runs (--params m --levels 50:51) with --jobs 1 and --jobs 2, alternately; the
difference of the medians is what the workers' start-up (spawn, imports, Exudyn) costs beyond
the runs themselves.

Runs `python -m compare sweep --model M --params P --levels L --jobs J --quiet` into a fresh
store for J = 1 and J = N, alternately (1, N, 1, N, ...: the machine's load hits both), and
prints each wall (whole command: start-up, workers' start-up and the store included), the
median per J, and the speed-up median(1) / median(N). The stores' RMS columns are compared
too: the workers must give the very same numbers as the single process.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def sweep(model: str, params: str, levels: str, jobs: int) -> tuple[float, dict]:
    out = Path(tempfile.mkdtemp(prefix=f"bench-jobs-{jobs}-"))
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    command = [sys.executable, "-m", "compare", "sweep", "--model", model, "--params", params,
               "--levels", levels, "--jobs", str(jobs), "--out", str(out), "--quiet"]
    start = time.perf_counter()
    subprocess.run(command, check=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - start
    with open(out / "results.csv", newline="") as fh:
        rms = {(r["model"], r["param"], r["level_pct"]): r["rms"] for r in csv.DictReader(fh)}
    return wall, rms


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default="analytic", choices=("analytic", "mbs", "both"))
    ap.add_argument("--params", default="b,k_ft")
    ap.add_argument("--levels", default="1:200:1")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--startup", action="store_true")
    args = ap.parse_args()
    if args.startup:
        args.model, args.params, args.levels, args.jobs = "mbs", "m", "50:51", 2
    walls = {1: [], args.jobs: []}
    stores = {}
    for _ in range(args.repeat):
        for jobs in (1, args.jobs):
            wall, rms = sweep(args.model, args.params, args.levels, jobs)
            walls[jobs].append(wall)
            stores[jobs] = rms
            print(f"  --jobs {jobs}: {wall:.1f} s  [load average "
                  f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}]", flush=True)
    one, many = statistics.median(walls[1]), statistics.median(walls[args.jobs])
    same = stores[1] == stores[args.jobs]
    if args.startup:
        print(f"pool start-up: --jobs 2 median {many:.2f} s - --jobs 1 median {one:.2f} s = "
              f"{many - one:.2f} s (2 MBS runs)")
    print(f"sweep --model {args.model} --params {args.params} --levels {args.levels} "
          f"({len(stores[1])} runs): --jobs 1 median {one:.1f} s, --jobs {args.jobs} median "
          f"{many:.1f} s, speed-up {one / many:.2f}x on {os.cpu_count()} CPUs; RMS columns "
          f"{'identical' if same else 'DIFFER'}")


if __name__ == "__main__":
    main()
