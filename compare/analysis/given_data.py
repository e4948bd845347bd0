"""Given-data estimators over a Latin hypercube: Borgonovo's delta and PAWN (SALib's)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from compare.analysis.designs import (CONF_LEVEL, DELTA_RESAMPLES, MAX_RUNS, MIN_SAMPLES,
                                      PAWN_RESAMPLES, PAWN_SLICES, GlobalDesign, check_count,
                                      halves, no_groups, salib_quietly)
from compare.analysis.problem import Problem
class _Given(GlobalDesign):
    """A design of N given points (a Latin hypercube): each run its own block, failed runs
    left out one by one; the estimators take the points and the outputs (SALib: "all
    samplers")."""

    UNIT = ("sample", "samples")

    def _sample(self) -> np.ndarray:
        from SALib.sample import latin

        return latin.sample(self.problem.salib(), self.n, seed=self.seed)

    def blocks(self) -> int:
        return self.n

    def block_size(self) -> int:
        return 1

    def subset_sizes(self) -> list[int]:
        return halves(self.n, self.MIN_BLOCKS)

    def _check(self, what: str) -> None:
        no_groups(self.problem, what)
        check_count("samples", self.n, self.MIN_BLOCKS, MAX_RUNS)
        check_count("seed", self.seed, 0, 2**32 - 1)

    def record(self) -> dict:
        return {"method": self.method, **self.problem.record(), "samples": self.n,
                "sampler": "latin", **self._options(), "seed": self.seed}

    def _options(self) -> dict:
        return {}

    def _points(self, keep, y):
        y = y[keep]
        return self.matrix[:len(keep)][keep], y


@dataclass(frozen=True)
class Delta(_Given):
    """Borgonovo's delta (moment-independent) and S1 from a Latin hypercube (SALib)."""

    problem: Problem
    n: int = 512
    seed: int = 0

    method = "delta"
    INDICES = ("delta", "delta_conf", "S1", "S1_conf")
    MAIN = "delta"
    INTERVALS = {"delta": "delta_conf", "S1": "S1_conf"}
    SHARES = ("delta", "S1")
    CONVERGENCE = ("delta", "S1")
    MIN_BLOCKS = MIN_SAMPLES["delta"]

    def __post_init__(self):
        self._check("delta")

    def _estimate(self, keep, y, intervals: bool = True) -> dict:
        from SALib.analyze import delta

        x, y = self._points(keep, y)
        if np.ptp(y) == 0:
            return {"constant": float(y[0])}
        with salib_quietly(self.seed):
            si = delta.analyze(self.problem.salib(), x, y, num_resamples=DELTA_RESAMPLES,
                               conf_level=CONF_LEVEL)
        # SALib 1.6 names the classic estimator (bootstrap with replacement) delta_raw
        key = "delta" if "delta" in si else "delta_raw"
        return {"indices": {name: {"delta": float(si[key][j]),
                                   "delta_conf": float(si[f"{key}_conf"][j]),
                                   "S1": float(si["S1"][j]), "S1_conf": float(si["S1_conf"][j])}
                            for j, name in enumerate(self.labels)}}


@dataclass(frozen=True)
class PAWN(_Given):
    """PAWN (SALib): Kolmogorov-Smirnov distances of the output's conditional distributions
    on `slices` slices of each parameter, from a Latin hypercube."""

    problem: Problem
    n: int = 512
    seed: int = 0

    method = "pawn"
    slices = PAWN_SLICES
    STATISTICS = ("minimum", "mean", "median", "maximum", "CV")
    INDICES = ("median", "median_conf", "mean", "mean_conf", "minimum", "maximum", "CV")
    MAIN = "median"
    INTERVALS = {"median": "median_conf", "mean": "mean_conf"}
    SHARES = ("median", "mean")
    CONVERGENCE = ("median",)
    MIN_BLOCKS = MIN_SAMPLES["pawn"]
    SUBSET_INTERVALS = False  # a bootstrap per subset would cost PAWN_RESAMPLES estimates

    def __post_init__(self):
        self._check("PAWN")

    def _options(self) -> dict:
        return {"slices": self.slices}

    def _estimate(self, keep, y, intervals: bool = True) -> dict:
        from scipy.stats import norm
        from SALib.analyze import pawn

        x, y = self._points(keep, y)
        if np.ptp(y) == 0:
            return {"constant": float(y[0])}
        problem = self.problem.salib()
        with salib_quietly(self.seed):
            si = pawn.analyze(problem, x, y, S=self.slices)
            rng = np.random.default_rng(self.seed)
            boot = {k: [] for k in self.INTERVALS}
            for _ in range(PAWN_RESAMPLES if intervals else 0):  # SALib's estimator on the runs resampled
                i = rng.integers(len(y), size=len(y))
                b = pawn.analyze(problem, x[i], y[i], S=self.slices)
                for k in boot:
                    boot[k].append(b[k])
        z = norm.ppf(0.5 + CONF_LEVEL / 2)  # as SALib's intervals: z times the spread
        conf = {k: z * np.nanstd(np.asarray(v, dtype=float), axis=0, ddof=1) if v
                else np.full(len(self.labels), np.nan) for k, v in boot.items()}
        return {"indices": {name: {**{k: float(si[k][j]) for k in self.STATISTICS},
                                   **{self.INTERVALS[k]: float(conf[k][j]) for k in conf}}
                            for j, name in enumerate(self.labels)}}
