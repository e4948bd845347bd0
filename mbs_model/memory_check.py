"""Memory over many consecutive runs of the one re-parameterised system.

    python -m mbs_model.memory_check [--runs 10000] [--t-end 0.1] [--user-functions symbolic]

Each run is a full `simulate()` (re-parameterisation, accuracy check, sensors, Response) over
a short simulated time, with a different parameter set every run. Prints the resident set
size (VmRSS) after the warm-up and at intervals; a leak shows as steady growth.
"""

from __future__ import annotations

import argparse
import time

from firetruck_core import OutputGrid, nominal

from . import Settings, simulate


def rss_mib() -> float:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mbs_model.memory_check")
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--t-end", type=float, default=0.1)
    parser.add_argument("--user-functions", default="symbolic", choices=("symbolic", "python"))
    args = parser.parse_args(argv)

    settings = Settings(grid=OutputGrid(t_end=args.t_end), user_functions=args.user_functions)
    p0 = nominal()
    start = time.perf_counter()
    baseline = None
    failures = 0
    for i in range(1, args.runs + 1):
        factor = 0.5 + (i % 100) / 100.0  # a different truck every run
        p = p0.replace(m=p0.m * factor, k_rs=p0.k_rs * factor, s_rs=1.2 + 0.5 * factor,
                       a=p0.a * factor, v=p0.v * factor)
        failures += not simulate(p, settings).ok
        if i == min(100, args.runs):
            baseline = rss_mib()
            print(f"after {i:6d} runs (warm-up): RSS {baseline:8.2f} MiB", flush=True)
        elif i > 100 and i % max(1, args.runs // 10) == 0:
            print(f"after {i:6d} runs: RSS {rss_mib():8.2f} MiB "
                  f"(+{rss_mib() - baseline:.2f} MiB since warm-up), "
                  f"{time.perf_counter() - start:.1f} s", flush=True)
    print(f"{args.runs} runs ({args.user_functions} user functions, t_end = {args.t_end:g} s), "
          f"{failures} failed; RSS growth after warm-up: {rss_mib() - baseline:+.2f} MiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
