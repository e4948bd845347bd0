"""The cost model of compare/engine/schedule.py, measured on a store's run walls (run by hand).

    python benchmarks/bench_schedule.py [--store docs/reproduction/study] [--jobs 2]

1. The fit: the mean wall of each model's explicit runs, of its runs just above the stiff
   band (NEAR_BELOW) and of its stiff runs by the law with the smallest exponent, beside the coefficients in schedule.py (which come from this fit).
2. The replay: the store's own walls on J simulated processes, each taking the next run when
   free (what the sweep's pool does), in table order (today's) against longest first by the
   cost model: the finish of each, against the ideal sum / J.
3. The time left: at every finish of a run from the first minute on, the cost model's
   estimate (schedule.Progress: the cost left times the seconds per unit of cost so far)
   against the true time left of the replay; the worst relative error while at least a
   minute is left, and the worst absolute error in the last minute.

Replayed walls are one process's (the committed study ran with --jobs 1); two processes on
two cores each run about as fast when the machine is otherwise idle.
"""

from __future__ import annotations

import argparse
import heapq
from pathlib import Path

import numpy as np
import pandas as pd

from compare.engine import schedule
from firetruck_core import nominal

ROOT = Path(__file__).resolve().parent.parent


def load(directory: Path) -> pd.DataFrame:
    rows = pd.read_csv(directory / "results.csv")
    base = nominal().to_dict()
    rows["cost"] = [schedule.run_cost(m, {**base, p: v})
                    for m, p, v in zip(rows.model, rows.param, rows.value)]
    rows["law"] = [_stiff_law(m, p, v, base) for m, p, v in zip(rows.model, rows.param, rows.value)]
    return rows


def _stiff_law(model, param, value, base) -> str:
    point = {**base, param: value}
    law = min(schedule.EXPONENTS, key=lambda n: point[n])
    if point[law] < schedule.STIFF_BELOW.get(model, 0.0):
        return law
    return "near" if point[law] < schedule.NEAR_BELOW else "explicit"


def fit(rows: pd.DataFrame) -> None:
    print("1. fit: mean run wall (s), or the line s0 + s1 n of a stiff law, in the store | in "
          "schedule.py")
    for model, group in rows.groupby("model"):
        for law, runs in group.groupby("law"):
            bands = {"explicit": schedule.EXPLICIT_S, "near": schedule.NEAR_S}
            if law in bands:
                fitted, ours = f"{runs.wall_s.mean():7.3f}", f"{bands[law][model]:7.3f}"
            else:
                s1, s0 = np.polyfit(runs.value, runs.wall_s, 1)
                fitted = f"({s0:6.2f}, {s1:6.2f})"
                ours = "({:6.2f}, {:6.2f})".format(*schedule.STIFF_S[model][law])
            print(f"   {model:8s} {law:8s} {len(runs):5d} runs  {fitted} | {ours}")


def replay(walls: list[float], jobs: int) -> tuple[float, list[tuple[float, int]]]:
    """List scheduling of `walls` (in this order) on `jobs` processes: (finish, [(time a run
    finished, its index)])."""
    free = [0.0] * jobs
    finished = []
    for i, wall in enumerate(walls):
        start = heapq.heappop(free)
        heapq.heappush(free, start + wall)
        finished.append((start + wall, i))
    finished.sort()
    return max(free), finished


def time_left(rows: pd.DataFrame, jobs: int) -> tuple[float, float]:
    """The worst relative error of the estimate while >= 60 s are left (from t = 60 s on),
    and the worst absolute error (s) in the last minute."""
    costs, walls = list(rows.cost), list(rows.wall_s)
    end, finished = replay(walls, jobs)
    total, done, worst, last = sum(costs), 0.0, 0.0, 0.0
    for t, i in finished:
        done += costs[i]
        estimate, truth = (total - done) * t / done, end - t
        if t >= 60.0 and truth >= 60.0:
            worst = max(worst, abs(estimate - truth) / truth)
        elif truth < 60.0:
            last = max(last, abs(estimate - truth))
    return worst, last


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", type=Path, default=ROOT / "docs" / "reproduction" / "study")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    rows = load(args.store)
    fit(rows)
    print(f"2. replay on {args.jobs} processes (the store's walls, s):")
    for model, group in [("all", rows), *rows.groupby("model")]:
        table, _ = replay(list(group.wall_s), args.jobs)
        ordered = group.sort_values("cost", ascending=False, kind="stable")
        longest, _ = replay(list(ordered.wall_s), args.jobs)
        print(f"   {model:8s} sum {group.wall_s.sum():7.0f}  ideal {group.wall_s.sum() / args.jobs:7.0f}"
              f"  table order {table:7.0f}  longest first {longest:7.0f}"
              f"  ({longest / table:.2f}x of table order)")
    print("3. time left (longest first):")
    for model, group in [("all", rows), *rows.groupby("model")]:
        ordered = group.sort_values("cost", ascending=False, kind="stable")
        for jobs in (1, args.jobs):
            worst, last = time_left(ordered, jobs)
            print(f"   {model:8s} --jobs {jobs}: worst relative error {worst:.0%} while >= 60 s "
                  f"are left; worst {last:.0f} s in the last minute")


if __name__ == "__main__":
    main()
