"""The cost model of compare/engine/schedule.py, measured on a store's run walls (run by hand).

    python benchmarks/bench_schedule.py [--store docs/reproduction/study] [--jobs 2]

1. The fit: the mean wall of each model's explicit runs, of its runs just above the stiff
   band (NEAR_BELOW) and of its stiff runs by the law with the smallest exponent, beside the coefficients in schedule.py (which come from this fit).
2. The replay: the store's own walls on J simulated processes, each taking the next run when
   free (what the sweep's pool does), in table order (today's) against longest first by the
   cost model: the finish of each, against the ideal sum / J.
3. The time left: at every finish of a run from the first minute on, the cost model's
   estimate (schedule.Progress: the cost left times the finished runs' seconds per unit of
   cost, shared by the processes)
   against the true time left of the replay; the worst relative error while at least a
   minute is left, and the worst absolute error in the last minute.

The committed study ran with --jobs 2 (its session record: ProcessPoolExecutor, 28 min),
so its walls are those of two processes sharing the two cores, as in the replay on 2.

    python benchmarks/bench_schedule.py --live mbs:s_rs,s_ft,k_fs,lambda:1:200:10 [--jobs 2]

4. A live sweep (MODEL:PARAMS:LEVELS, at the study accuracy, into a temporary store, on
   --jobs processes): the time left the sweep's own Progress gives at every finished run,
   against the true time left once it has ended; the same figures as in 3.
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
    print("1. fit: mean run wall (s), or the line s0 + s1 n (near band, stiff laws), in the "
          "store | in schedule.py")
    for model, group in rows.groupby("model"):
        for law, runs in group.groupby("law"):
            if law == "explicit":
                fitted = f"{runs.wall_s.mean():7.3f}"
                ours = f"{schedule.EXPLICIT_S[model]:7.3f}"
            else:
                s1, s0 = np.polyfit(runs.value, runs.wall_s, 1)
                fitted = f"({s0:6.2f}, {s1:6.2f})"
                line = schedule.NEAR_S[model] if law == "near" else schedule.STIFF_S[model][law]
                ours = "({:6.2f}, {:6.2f})".format(*line)
            print(f"   {model:8s} {law:8s} {len(runs):5d} runs  {fitted} | {ours}")
    explicit = rows[(rows.model == "mbs") & (rows.law == "explicit")]
    if len(explicit):
        first = explicit.steps.min()  # h + 2h at the first step: the run passed at once
        check = first / 3  # the 2h run's steps: a third of h + 2h
        print(f"   mbs explicit band: {int((explicit.steps == first).sum())} of {len(explicit)} "
              f"runs passed at the first step ({int(first)} steps), "
              f"{int((explicit.steps == 7 * check).sum())} after one halving; the first 2h "
              f"run is {check * len(explicit) / explicit.steps.sum():.0%} of the band's steps; "
              f"walls: band {explicit.wall_s.sum():.0f} s, stiff "
              f"{rows[(rows.model == 'mbs') & ~rows.law.isin(['explicit', 'near'])].wall_s.sum():.0f}"
              f" s, near {rows[(rows.model == 'mbs') & (rows.law == 'near')].wall_s.sum():.0f} s")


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
    total, done, ran, worst, last = sum(costs), 0.0, 0.0, 0.0, 0.0
    for t, i in finished:  # schedule.Progress's estimate at each finished run
        done, ran = done + costs[i], ran + walls[i]
        estimate, truth = (total - done) * ran / done / jobs, end - t
        if t >= 60.0 and truth >= 60.0:
            worst = max(worst, abs(estimate - truth) / truth)
        elif truth < 60.0:
            last = max(last, abs(estimate - truth))
    return worst, last


def live(spec: str, jobs: int) -> None:
    """Part 4: a real sweep's time left against the truth."""
    import tempfile
    import time

    from compare import api
    from compare.engine import executors
    from compare.engine.sweep import run_sweep

    model, params, levels = spec.split(":", 2)
    start, stop, step = (int(x) for x in levels.split(":"))
    study = api.OAT(models=[model], params=params.split(","),
                    levels=list(range(start, stop + 1, step)))
    log, finished = [], schedule.Progress.finished

    def logged(self, task, wall_s):
        finished(self, task, wall_s)
        log.append((time.perf_counter(), self.left_s()))

    schedule.Progress.finished = logged
    began = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bench-schedule-") as out:
        done = run_sweep(study.plan(), out, make_executor=executors.executor_factory(jobs))
    end = time.perf_counter()
    shown = -1e9
    for t, left in log:  # the estimate against the truth, every 15 s or so
        if t - shown >= 15.0:
            print(f"   at {t - began:5.0f} s: {left:5.0f} s left estimated, {end - t:5.0f} s true")
            shown = t
    worst = max((abs(left - (end - t)) / (end - t) for t, left in log
                 if t - began >= 60.0 and end - t >= 60.0), default=None)
    last = max((abs(left - (end - t)) for t, left in log if end - t < 60.0), default=0.0)
    print(f"4. live: {done.new} runs of {spec} on {jobs} processes in {end - began:.0f} s; "
          f"the first estimate {log[0][1]:.0f} s left at {log[0][0] - began:.0f} s (truth "
          f"{end - log[0][0]:.0f} s); worst relative error "
          + ("n/a (under two minutes)" if worst is None else f"{worst:.0%}")
          + f" while >= 60 s are left, from the first minute on; worst {last:.0f} s in the "
            "last minute")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", type=Path, default=ROOT / "docs" / "reproduction" / "study")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--live", metavar="MODEL:PARAMS:START:STOP:STEP")
    args = ap.parse_args()
    if args.live:
        live(args.live, args.jobs)
        return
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
