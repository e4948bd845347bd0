"""The sweep's cost model: a run's expected wall time, the order runs go in, how many
processes `--jobs` gets by default, and the time left of a sweep.

A run's expected cost follows from its model and its parameter point: the two trucks take
their stiff path (a DELTA continuation, seconds per run) where the smallest force-law
exponent is below the model's STIFF_BELOW (0.5 analytic, 0.6 MBS: the models' own path
choice, `tests/test_schedule.py` checks they agree), and that cost depends on which law has
it and on its exponent (a straight line: the MBS's smallest exponents cost about twice
the largest of the band); just above it, up to NEAR_BELOW, the explicit check halves its
step or hands the run to the stiff path (a line too: seconds at 0.6, tenths at 0.8);
everything else is the model's explicit run. A model of yours costs one unit per run (its
order is the table's).

The coefficients are fitted to the run walls of the committed reproduction study by
`python benchmarks/bench_schedule.py` (docs/reproduction/study: 9200 runs at the study
accuracy 1e-5, run with two processes on the two cores): it prints the
fit beside these numbers, the two-process finish of table order against longest first, and
how far the time left this module estimates is from the truth. Only ratios matter: the time
left is the cost still to run times the seconds per unit of cost measured so far
(`Progress`), so a slower machine or another road scales every run alike.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence

from firetruck_core.modes import DAMPER_EXPONENTS, SPRING_EXPONENTS

EXPONENTS = SPRING_EXPONENTS + DAMPER_EXPONENTS
# The smallest exponent below which a truck takes its stiff path (the models' STIFF_BELOW).
STIFF_BELOW = {"analytic": 0.5, "mbs": 0.6}
# Mean wall of an explicit run (s); of a run whose smallest exponent n is in [STIFF_BELOW,
# NEAR_BELOW), and of a stiff run by the law with the smallest exponent n: least-squares
# lines (s0, s1) with wall = s0 + s1 n, at least the explicit run's
# (benchmarks/bench_schedule.py on docs/reproduction/study).
NEAR_BELOW = 0.8
EXPLICIT_S = {"analytic": 0.0271, "mbs": 0.231}
NEAR_S = {"analytic": (0.22, -0.25), "mbs": (15.27, -18.91)}
STIFF_S = {
    "analytic": {"s_fs": (-0.39, 5.42), "s_rs": (1.32, 4.25), "s_ft": (1.19, -0.29),
                 "s_rt": (1.39, -0.44), "d_fs": (0.23, -0.06), "d_rs": (0.44, -0.52)},
    "mbs": {"s_fs": (12.14, -11.69), "s_rs": (12.90, -14.86), "s_ft": (9.77, -10.65),
            "s_rt": (7.13, -5.33), "d_fs": (7.03, -2.28), "d_rs": (14.75, -14.26)},
}
UNIT_S = 1.0  # a model of yours: every run alike
# Starting a pool of spawned workers (their imports, Exudyn's too) costs about this much more
# than running in this process (`python benchmarks/bench_jobs.py --startup --repeat 3`: 1.31 s
# on 2 MBS runs, load average 2, 2026-12-24): a plan expected to take less than
# POOL_START_S x jobs / (jobs - 1) in one process runs there.
POOL_START_S = 1.3


def run_cost(model: str, point: Mapping[str, float]) -> float:
    """Expected wall time (s, one process) of one run of `model` at `point`.

    Parameters
    ----------
    model : str
        "analytic", "mbs", or a model of yours (any other name: UNIT_S).
    point : mapping
        The run's full parameter point.

    Returns
    -------
    float

    Example
    -------
    >>> from firetruck_core import nominal
    >>> point = nominal().to_dict()
    >>> run_cost("mbs", {**point, "s_rs": 0.3}) > 10 * run_cost("mbs", point)
    True
    """
    if model not in EXPLICIT_S:
        return UNIT_S
    present = [n for n in EXPONENTS if n in point]
    law = min(present, key=lambda n: point[n], default=None)
    if law is None or point[law] >= NEAR_BELOW:
        return EXPLICIT_S[model]
    s0, s1 = STIFF_S[model][law] if point[law] < STIFF_BELOW[model] else NEAR_S[model]
    return max(EXPLICIT_S[model], s0 + s1 * point[law])


def task_cost(task) -> float:
    """`run_cost` of a sweep task (its model's name and its sample's point)."""
    return run_cost(task.model.name, task.sample.point)


def longest_first(tasks: Sequence) -> list:
    """The tasks by expected cost, the costliest first (ties keep their order): with several
    processes the cheap runs fill in at the end, so that the processes finish together.

    Example
    -------
    >>> class T:  # a task's model name and point
    ...     def __init__(self, s_rs): self.model, self.sample = Name(), Point(s_rs)
    >>> class Name: name = "mbs"
    >>> class Point:
    ...     def __init__(self, s_rs): self.point = {"s_rs": s_rs}
    >>> [t.sample.point["s_rs"] for t in longest_first([T(1.0), T(0.3), T(1.2)])]
    [0.3, 1.0, 1.2]
    """
    return sorted(tasks, key=task_cost, reverse=True)


def default_jobs() -> int:
    """The processors this process may use (`os.sched_getaffinity`; the CPU count where the
    system has no affinity).

    Example
    -------
    >>> default_jobs() >= 1
    True
    """
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def jobs_for(expected_s: float, jobs: int | None = None) -> int:
    """The processes a sweep expected to take `expected_s` in one process runs on: `jobs`
    (default `default_jobs()`), or 1 where a pool would not pay for its start-up
    (POOL_START_S x jobs / (jobs - 1): the time saved must exceed it).

    Example
    -------
    >>> jobs_for(0.5, 2), jobs_for(600.0, 2)
    (1, 2)
    """
    jobs = default_jobs() if jobs is None else jobs
    if jobs <= 1 or expected_s <= POOL_START_S * jobs / (jobs - 1):
        return 1
    return jobs


class Progress:
    """The time left of a sweep from the cost model: the expected cost still to run times
    the run wall seconds per unit of expected cost of the runs finished so far, shared among
    the workers (before the first run ends: the cost model's seconds). The finished runs'
    own walls, not the time since the start: that would count the runs in flight, whose cost
    is not done yet, and overstate the rate while the first, costliest runs go (measured:
    twice the time left at one minute into an 80-run MBS sweep, `bench_schedule.py --live`).

    Parameters
    ----------
    tasks : sequence
        The sweep's tasks still to run.
    workers : int
        The runs that go at once.

    Example
    -------
    >>> p = Progress([])
    >>> p.left_s()
    0.0
    """

    def __init__(self, tasks: Sequence, workers: int = 1):
        self.total = float(sum(task_cost(t) for t in tasks))
        self.workers = max(1, workers)
        self.done = 0.0  # expected cost of the finished runs
        self.walls = 0.0  # their run walls (s)

    def finished(self, task, wall_s: float) -> None:
        """One task has its row, which took `wall_s` (its run's wall)."""
        self.done += task_cost(task)
        self.walls += max(0.0, wall_s)

    def left_s(self) -> float:
        """Seconds left."""
        if self.done <= 0.0 or self.walls <= 0.0:
            return (self.total - self.done) / self.workers
        return max(0.0, (self.total - self.done) * self.walls / self.done / self.workers)

    def postfix(self) -> str:
        """The bar's text: the time left the cost model gives."""
        minutes, seconds = divmod(int(round(self.left_s())), 60)
        return f"left {minutes}:{seconds:02d} (cost model)"
