"""The README's main command in parts: a sample of the reproduction study with --jobs 1
(today's default) and with --jobs not given (the processors here), alternately, extrapolated
to the full study (run by hand).

    python benchmarks/bench_main.py [--levels 1:200:20] [--repeat 1] [--committed DIR]

The sample is `python -m compare sweep --model both --levels L` (every parameter, the
study's accuracy 1e-5: the runs of `reproduce`, without its page). Each sweep's wall is
printed beside the run walls of the same sample in the committed study (DIR, default
docs/reproduction/study, run on two processes), split into the six exponent rows' MBS runs, the other MBS
rows and the analytic model; the full study is extrapolated as

    wall(sample) x sum(committed walls, all 9200 runs) / sum(committed walls, the sample),

i.e. assuming the sample's share of the work is the committed study's. The stores' result
columns are compared too (the same numbers whatever the processes). The machine may be
shared: the load average is printed with every figure, and only the ratios within one run
of this script are comparable.
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXPONENTS = ("s_fs", "s_rs", "s_ft", "s_rt", "d_fs", "d_rs")
KEY = ("model", "param", "level_pct")


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _part(row: dict) -> str:
    if row["model"] == "analytic":
        return "analytic"
    return "mbs exponent rows" if row["param"] in EXPONENTS else "mbs other rows"


def sweep(levels: str, jobs: list[str]) -> tuple[float, list[dict]]:
    out = Path(tempfile.mkdtemp(prefix="bench-main-"))
    command = [sys.executable, "-m", "compare", "sweep", "--model", "both", "--levels", levels,
               *jobs, "--out", str(out), "--quiet"]
    start = time.perf_counter()
    subprocess.run(command, check=True, cwd=ROOT)
    return time.perf_counter() - start, _rows(out / "results.csv")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", default="1:200:20")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--committed", type=Path, default=ROOT / "docs" / "reproduction" / "study")
    args = ap.parse_args()
    committed = {tuple(r[k] for k in KEY): r for r in _rows(args.committed / "results.csv")}
    full = sum(float(r["wall_s"]) for r in committed.values())
    configs = {"--jobs 1": ["--jobs", "1"], "--jobs not given": []}
    walls, stores = {c: [] for c in configs}, {}
    for _ in range(args.repeat):
        for label, jobs in configs.items():
            wall, rows = sweep(args.levels, jobs)
            walls[label].append(wall)
            stores[label] = rows
            print(f"  {label}: {wall:.1f} s for {len(rows)} runs  [load average "
                  f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}]", flush=True)
    rows = stores["--jobs 1"]
    sample = [committed[tuple(r[k] for k in KEY)] for r in rows]
    in_sample = sum(float(r["wall_s"]) for r in sample)
    print(f"sample: sweep --model both --levels {args.levels}, {len(rows)} runs; committed "
          f"run walls (two processes) of the same runs {in_sample:.0f} s of {full:.0f} s in all")
    for part in ("mbs exponent rows", "mbs other rows", "analytic"):
        ours = [float(r["wall_s"]) for r in rows if _part(r) == part]
        theirs = [float(r["wall_s"]) for r in sample if _part(r) == part]
        print(f"  {part:18s} {len(ours):4d} runs: run walls summed {sum(ours):7.1f} s now "
              f"(--jobs 1), {sum(theirs):7.1f} s committed ({sum(ours) / sum(theirs):.2f}x)")
    best = {label: min(w) for label, w in walls.items()}
    for label, wall in best.items():
        print(f"  {label}: {wall:.1f} s -> full study about {wall * full / in_sample / 60:.1f} "
              "min (extrapolated)")
    one, auto = best["--jobs 1"], best["--jobs not given"]
    same = [{k: v for k, v in r.items() if k != "wall_s"} for r in stores["--jobs 1"]] == \
        [{k: v for k, v in r.items() if k != "wall_s"} for r in stores["--jobs not given"]]
    print(f"--jobs not given / --jobs 1: {auto / one:.2f}x of the wall on {os.cpu_count()} "
          f"CPUs; stores {'identical' if same else 'DIFFER'} (run walls aside)")


if __name__ == "__main__":
    main()
