"""Designs: what a study runs, as samples, and (for the global ones) its indices.

A design turns a problem (the parameters to vary and their ranges, optionally in groups)
into samples, each with a stable id, a full parameter point (every parameter of the
model; those the design does not vary stay at their base value) and a descriptor (what
the design says about the sample: the columns of its table).

- `OAT(params, levels)`: spec section 7's plan, one parameter at one level
  (p_i = i/100 * p0) with the others at base; id "PARAM@LEVEL".
- `Morris(problem, trajectories, num_levels, seed)`: SALib's Morris
  trajectories (r (G + 1) runs, G the parameters or groups); `analyze` gives mu,
  mu_star (with its bootstrap confidence interval) and sigma per factor.
- `Sobol(problem, n, seed)`: Saltelli's extension of the Sobol' sequence
  (SALib.sample.sobol, scrambled, with second order: N (2G + 2) runs);
  `analyze` gives S1, ST (with bootstrap intervals) and S2.
- `FAST(problem, n, seed)`: the extended FAST (SALib.sample.fast_sampler, M = 4
  harmonics): one search curve of N points per parameter, N D runs; `analyze`
  gives S1 and ST with SALib's bootstrap intervals (which SALib itself calls
  indicative only).
- `Delta(problem, n, seed)`: a Latin hypercube of N points (SALib.sample.latin);
  `analyze` gives Borgonovo's moment-independent delta and S1 from the same runs
  (SALib.analyze.delta, bootstrap intervals).
- `PAWN(problem, n, seed)`: the same Latin hypercube; `analyze` gives SALib's PAWN
  statistics over 10 conditioning slices (minimum, mean, median, maximum, CV) and a
  bootstrap interval of the median and the mean (SALib's estimator on the runs
  resampled with replacement, as the SAFE toolbox does; SALib gives none).

The id of a global sample is its row in SALib's matrix, which the seed fixes:
the same design always gives the same samples, so a store is checked against
the design and resumed. Morris' trajectories and the Sobol' sequence extend: the
design of r' > r trajectories (N' > N base samples) of the same seed begins with
the r (N) of the smaller one (SALib draws trajectories one after the other; the
scrambled Sobol' sequence of N' points begins with its N first, as SALib's
`skip_values` continuation gives), so a store grows without rerunning a run
(`GROWS`, `SIZE_KEY`). An eFAST curve depends on N and a Latin hypercube is
stratified for its N: those designs do not extend.

Convergence (`convergence`): the indices recomputed on the first N/8, N/4, N/2 and N
base samples (Morris: r/4, r/2, 3r/4 and r trajectories; delta and PAWN: N/8 .. N
samples, at least `MIN_SAMPLES`), from the runs already made; an index has settled when
every estimate from half the size on lies within the interval of the whole and each
change between those subsets within both subsets' intervals.

Sampling and estimators are SALib's; nothing here estimates an index itself.
An estimator needs complete groups of runs (a Morris trajectory, a Saltelli
block of one base sample, an eFAST curve): a group with a failed or missing run is
left out and counted, and the indices come from the complete groups (fewer of them:
wider intervals), never from filled-in numbers.

Errors about a study's arguments are `ArgumentError`s: `str()` names the Python
argument (``bounds``), `cli()` the command line's option (``--bounds``).
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from compare.analysis.problem import Problem
from compare.errors import ArgumentError

CONF_LEVEL = 0.95  # of every interval reported
RESAMPLES = 1000  # bootstrap resamples for the intervals (SALib's default is 100)
MAX_LEVEL_PCT = 100_000  # 1000 x the base value: beyond any study, and keeps plans finite
MORRIS_LEVELS = 4  # grid levels of Morris' trajectories (SALib's default)
MAX_RUNS = 10_000_000  # a design larger than this is a typo, not a study
DELTA_RESAMPLES = 100  # SALib's default: each resample is a kernel density per bin and parameter
PAWN_RESAMPLES = 100  # bootstrap resamples of PAWN's interval (SALib gives none)
PAWN_SLICES = 10  # conditioning slices per parameter (SALib's default S)
FAST_M = 4  # eFAST's interference parameter: harmonics summed (SALib's default)
# The fewest samples delta and PAWN are estimated from (SALib 1.6's delta bins each
# parameter in 10 classes of at least 10 runs; PAWN conditions on 10 slices)
MIN_SAMPLES = {"delta": 100, "pawn": 50}


@dataclass(frozen=True)
class Sample:
    """One run of a design: a stable id, the full parameter point, the design's columns."""

    id: str
    point: dict[str, float]
    descriptor: dict


def level_value(base_value: float, level_pct: int) -> float:
    """p_i = i/100 * p0 (spec section 7): the one place this formula lives."""
    return level_pct / 100 * base_value


@dataclass(frozen=True)
class OAT:
    """One at a time: each parameter at each level (percent of base), the others at base."""

    params: tuple[str, ...]
    levels: tuple[int, ...]

    method = "oat"

    def samples(self, base: Mapping[str, float]) -> list[Sample]:
        out = []
        for p in self.params:
            for level in self.levels:
                value = level_value(base[p], level)
                out.append(Sample(f"{p}@{level}", {**base, p: value},
                                  {"param": p, "level_pct": level, "value": value}))
        return out

    def size(self) -> int:
        return len(self.params) * len(self.levels)

    def check_base(self, base: Mapping[str, float]) -> None:
        """An ArgumentError (params) where a parameter swept has base value 0: every level
        in percent of it is 0, so its sweep would run one point and call it "not
        sensitive"."""
        zero = [p for p in self.params if base[p] == 0]
        if zero:
            raise ArgumentError("params", f"parameter {zero[0]!r} has base value 0, so every "
                                          "level in percent of it is 0: give it a nonzero "
                                          f"base (--set {zero[0]}=VALUE), leave it out, or "
                                          f"vary it in its own units with gsa --bounds "
                                          f"{zero[0]}=LOW:HIGH")


# -- calling SALib -----------------------------------------------------------------------

@contextlib.contextmanager
def salib_quietly(seed: int | None = None):
    """Around a SALib estimator: numpy's global generator seeded with `seed` and restored
    after (FAST, delta and PAWN draw from it, and their own `seed` argument skips 0), their
    warnings silenced (and the warning format delta replaces restored), BLAS in one thread
    (delta's many tiny kernel-density solves are several times slower with BLAS threads
    competing for shared cores)."""
    formatwarning, state = warnings.formatwarning, np.random.get_state()
    try:
        from threadpoolctl import threadpool_limits
        limits = threadpool_limits(1)
    except ImportError:  # an optional speed-up
        limits = contextlib.nullcontext()
    try:
        # record=True: shown warnings go to a list (delta sets its own filter inside)
        with warnings.catch_warnings(record=True), limits:
            warnings.simplefilter("ignore")
            if seed is not None:
                np.random.seed(seed)
            yield
    finally:
        warnings.formatwarning = formatwarning
        np.random.set_state(state)


# -- global designs ----------------------------------------------------------------------

def _complete(outputs, group: int) -> np.ndarray:
    """Which groups of `group` consecutive runs have every output (no NaN)."""
    y = np.asarray(outputs, dtype=float).reshape(-1, group)
    return np.isfinite(y).all(axis=1)


def check_count(what: str, n, low: int, high: int) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not low <= n <= high:
        raise ArgumentError(what, f"need a whole number from {low} to {high}", n)
    return int(n)


def halves(n: int, smallest: int) -> list[int]:
    """n/8, n/4, n/2, n (whole, at least `smallest`, each once)."""
    return sorted({k for k in (n // 8, n // 4, n // 2, n) if k >= smallest} | {n})


class GlobalDesign:
    """What every global design does with its matrix: samples, record, indices from complete
    blocks of runs, and their convergence on growing prefixes of the blocks.

    A subclass gives `_sample()` (SALib's matrix), `blocks()` and `block_size()` (a design's
    runs come in blocks that an estimator needs whole), `_estimate(keep, y)` (SALib's
    indices from the complete blocks `keep` of the outputs `y`, a prefix of the design's) and
    its vocabulary: INDICES (per factor), MAIN (the ranking index), INTERVALS (index -> the
    key of its 95 % interval), SHARES (indices that are shares of 0..1), CONVERGENCE (the
    indices recomputed on subsets, empty: none), SIZE_KEY (the record's key of the size),
    GROWS (a larger size of the same seed extends the design), UNIT (what a block is).
    """

    problem: Problem
    seed: int
    INDICES: tuple[str, ...] = ()
    MAIN = ""
    INTERVALS: dict = {}
    SHARES: tuple[str, ...] = ()
    CONVERGENCE: tuple[str, ...] = ()
    SIZE_KEY = "samples"
    GROWS = False
    UNIT = ("sample", "samples")
    MIN_BLOCKS = 2  # an interval needs two
    SUBSET_INTERVALS = True  # the subsets' estimates with their intervals
    # Indices in the output's unit (they scale with it; the others are shares or
    # distances of distributions, which do not): SALib sees outputs scaled to order 1 (an
    # output of 1e160 or 1e-170 would overflow or underflow its sums), these are scaled back.
    SCALES_WITH_OUTPUT: tuple = ()

    @property
    def labels(self) -> tuple[str, ...]:
        return self.problem.labels

    @cached_property
    def matrix(self) -> np.ndarray:
        return self._sample()

    def size(self) -> int:
        return self.blocks() * self.block_size()

    def group_size(self) -> int:
        """The runs of one block (the name before blocks of other designs)."""
        return self.block_size()

    def samples(self, base: Mapping[str, float]) -> list[Sample]:
        names = self.problem.names
        out = []
        for i, row in enumerate(self.matrix):
            values = {n: float(x) for n, x in zip(names, row)}
            out.append(Sample(str(i), {**base, **values}, values))
        return out

    def _empty(self) -> dict:
        return {}

    def analyze(self, outputs) -> dict:
        """Indices from the outputs in sample order (NaN where failed or missing)."""
        y = np.asarray(outputs, dtype=float)
        keep = _complete(y, self.block_size())
        result = {"groups": int(keep.size), "complete": int(keep.sum()), "indices": None,
                  **self._empty()}
        if keep.sum() >= self.MIN_BLOCKS:
            result.update(self._scaled_estimate(keep, y))
        return result

    def _scaled_estimate(self, keep, y, intervals: bool = True) -> dict:
        """`_estimate` on the outputs scaled to order 1 (SALib's sums stay in range), its
        indices in the output's unit multiplied back. The scale is a power of 2, so that
        the scaling is exact: outputs of order 1 give the same bits as unscaled."""
        finite = np.abs(y[np.isfinite(y)])
        largest = float(finite.max()) if finite.size else 0.0
        scale = math.ldexp(1.0, math.frexp(largest)[1]) if largest > 0 else 1.0
        found = self._estimate(keep, y / scale, intervals)
        for values in (found.get("indices") or {}).values():
            for key in self.SCALES_WITH_OUTPUT:
                if values.get(key) is not None:
                    values[key] = values[key] * scale
        return found

    def subset_sizes(self) -> list[int]:
        """The numbers of blocks the convergence recomputes the indices on."""
        return halves(self.blocks(), self.MIN_BLOCKS)

    def convergence(self, outputs, whole: dict | None = None) -> dict | None:
        """The CONVERGENCE indices recomputed on the first `subset_sizes()` blocks (no new
        runs): {"sizes", "unit", "indices": {factor: {index: [...], conf: [...]}},
        "settled": {factor: {index: bool or None}}}; None for a design without. `whole`:
        `analyze(outputs)` if already at hand (the last size's, not computed again)."""
        if not self.CONVERGENCE:
            return None
        y = np.asarray(outputs, dtype=float)
        sizes = self.subset_sizes()
        keys = [k for i in self.CONVERGENCE for k in (i, self.INTERVALS[i])]
        series = {f: {k: [] for k in keys} for f in self.labels}
        complete = []  # the complete blocks each subset's estimate comes from
        for k in sizes:
            stop = k * self.block_size()
            keep = _complete(y[:stop], self.block_size())
            if stop == len(y) and whole is not None:
                found = whole["indices"]
            else:
                found = (self._scaled_estimate(keep, y[:stop], self.SUBSET_INTERVALS)
                         .get("indices") if keep.sum() >= self.MIN_BLOCKS else None)
            complete.append(int(keep.sum()))
            for f in self.labels:
                for key in keys:
                    x = found[f][key] if found and f in found else None
                    series[f][key].append(None if x is None or not math.isfinite(x) else x)
        half = [i for i, k in enumerate(sizes) if 2 * k >= sizes[-1]]  # from N/2 on
        settled = {f: {i: _settled([series[f][i][j] for j in half],
                                   [series[f][self.INTERVALS[i]][j] for j in half])
                       for i in self.CONVERGENCE} for f in self.labels}
        return {"sizes": sizes, "complete": complete, "unit": self.UNIT[1],
                "indices": series, "settled": settled}


def _settled(estimates: list, confs: list) -> bool | None:
    """Whether the estimates from half the size on have settled: every one within the final
    estimate's interval, and each change from one subset to the next within the intervals
    of both (a jump on the last subset is no convergence, however wide the last interval).
    None: unknown, with only one size or a missing estimate."""
    if len(estimates) < 2 or any(x is None for x in estimates) or confs[-1] is None:
        return None
    final, conf = estimates[-1], confs[-1]
    slack = 1e-12 * max(1.0, abs(final))  # exact indices (interval 0) agree to rounding
    if not all(abs(x - final) <= conf + slack for x in estimates):
        return False
    for (x0, c0), (x1, c1) in zip(zip(estimates, confs), zip(estimates[1:], confs[1:])):
        both = min(c for c in (c0, c1, conf) if c is not None)
        if abs(x1 - x0) > both + slack:
            return False
    return True


@dataclass(frozen=True)
class Morris(GlobalDesign):
    """Morris' elementary effects on `trajectories` random trajectories (SALib)."""

    problem: Problem
    trajectories: int = 20
    num_levels: int = MORRIS_LEVELS
    seed: int = 0

    method = "morris"
    INDICES = ("mu_star", "mu_star_conf", "sigma", "mu")
    MAIN = "mu_star"
    INTERVALS = {"mu_star": "mu_star_conf"}
    CONVERGENCE = ("mu_star",)
    SCALES_WITH_OUTPUT = INDICES  # elementary effects are in the output's unit
    SIZE_KEY = "trajectories"
    GROWS = True
    UNIT = ("trajectory", "trajectories")

    def __post_init__(self):
        d = len(self.labels)
        check_count("trajectories", self.trajectories, 2, MAX_RUNS // (d + 1))
        check_count("num_levels", self.num_levels, 2, 1000)
        check_count("seed", self.seed, 0, 2**32 - 1)

    def _sample(self) -> np.ndarray:
        from SALib.sample import morris

        return morris.sample(self.problem.salib(), self.trajectories,
                             num_levels=self.num_levels, seed=self.seed)

    def blocks(self) -> int:
        return self.trajectories

    def block_size(self) -> int:
        return len(self.labels) + 1  # one trajectory

    def subset_sizes(self) -> list[int]:
        r = self.trajectories
        return sorted({k for k in (round(r / 4), round(r / 2), round(3 * r / 4)) if k >= 2}
                      | {r})

    def record(self) -> dict:
        return {"method": self.method, **self.problem.record(),
                "trajectories": self.trajectories, "num_levels": self.num_levels,
                "seed": self.seed}

    def _estimate(self, keep, y, intervals: bool = True) -> dict:
        from SALib.analyze import morris

        rows = np.repeat(keep, self.block_size())
        with salib_quietly():
            si = morris.analyze(self.problem.salib(), self.matrix[:len(y)][rows], y[rows],
                                num_resamples=RESAMPLES, conf_level=CONF_LEVEL,
                                num_levels=self.num_levels,
                                # a Generator: SALib's bootstrap is then seeded for any seed
                                seed=np.random.default_rng(self.seed))
        return {"indices": {name: {k: float(si[k][j]) for k in self.INDICES}
                            for j, name in enumerate(self.labels)}}


def _power_of_2(n: int, what: str = "samples") -> None:
    if n & (n - 1):
        below = 1 << (n.bit_length() - 1)
        raise ArgumentError(what, "the Sobol' sequence keeps its balance only for a power "
                                  f"of 2 (e.g. {below} or {2 * below})", n)


@dataclass(frozen=True)
class Sobol(GlobalDesign):
    """Sobol' indices from Saltelli's scheme on a scrambled Sobol' sequence (SALib)."""

    problem: Problem
    n: int = 64
    seed: int = 0

    method = "sobol"
    INDICES = ("S1", "S1_conf", "ST", "ST_conf")
    MAIN = "ST"
    INTERVALS = {"S1": "S1_conf", "ST": "ST_conf"}
    SHARES = ("S1", "ST")
    CONVERGENCE = ("S1", "ST")
    GROWS = True
    UNIT = ("base sample", "base samples")

    def __post_init__(self):
        d = len(self.labels)
        n = check_count("samples", self.n, 2, MAX_RUNS // (2 * d + 2))
        _power_of_2(n)
        check_count("seed", self.seed, 0, 2**32 - 1)

    def _sample(self) -> np.ndarray:
        from SALib.sample import sobol

        return sobol.sample(self.problem.salib(), self.n, calc_second_order=True,
                            scramble=True, seed=self.seed)

    def blocks(self) -> int:
        return self.n

    def block_size(self) -> int:
        return 2 * len(self.labels) + 2  # one base sample's block (A, AB, BA, B)

    def record(self) -> dict:
        return {"method": self.method, **self.problem.record(), "samples": self.n,
                "second_order": True, "seed": self.seed}

    def _empty(self) -> dict:
        return {"S2": None}

    def _estimate(self, keep, y, intervals: bool = True) -> dict:
        from SALib.analyze import sobol

        y = y[np.repeat(keep, self.block_size())]
        if np.ptp(y) == 0:  # a constant output has no variance to apportion
            return {"constant": float(y[0])}
        with salib_quietly():
            si = sobol.analyze(self.problem.salib(), y, calc_second_order=True,
                               num_resamples=RESAMPLES, conf_level=CONF_LEVEL,
                               seed=np.random.default_rng(self.seed))  # seeded for any seed
        labels = self.labels
        return {"indices": {name: {k: float(si[k][j]) for k in self.INDICES}
                            for j, name in enumerate(labels)},
                "S2": {f"{a},{b}": {"S2": float(si["S2"][i][j]),
                                    "S2_conf": float(si["S2_conf"][i][j])}
                       for i, a in enumerate(labels) for j, b in enumerate(labels) if i < j}}


def no_groups(problem: Problem, method: str) -> None:
    if problem.groups:
        raise ArgumentError("groups", f"SALib's {method} takes no groups; Morris and Sobol' "
                                      "do")


@dataclass(frozen=True)
class FAST(GlobalDesign):
    """The extended FAST (eFAST, SALib): one search curve of N points per parameter."""

    problem: Problem
    n: int = 129
    seed: int = 0

    method = "fast"
    M = FAST_M
    INDICES = ("S1", "S1_conf", "ST", "ST_conf")
    MAIN = "ST"
    INTERVALS = {"S1": "S1_conf", "ST": "ST_conf"}
    SHARES = ("S1", "ST")
    UNIT = ("search curve", "search curves (one per parameter, N runs each)")
    MIN_BLOCKS = 1

    def __post_init__(self):
        no_groups(self.problem, "eFAST")
        d = len(self.labels)
        low = 4 * self.M**2 + 1
        n = check_count("samples", self.n, 2, MAX_RUNS // d)
        if n < low:
            raise ArgumentError("samples", f"eFAST needs N > 4 M^2 = {low - 1} (M = {self.M} "
                                           f"harmonics), e.g. {low}", n)
        check_count("seed", self.seed, 0, 2**32 - 1)

    def _sample(self) -> np.ndarray:
        from SALib.sample import fast_sampler

        return fast_sampler.sample(self.problem.salib(), self.n, M=self.M, seed=self.seed)

    def blocks(self) -> int:
        return len(self.problem.names)  # a curve per parameter

    def block_size(self) -> int:
        return self.n

    def record(self) -> dict:
        return {"method": self.method, **self.problem.record(), "samples": self.n,
                "M": self.M, "seed": self.seed}

    def _estimate(self, keep, y, intervals: bool = True) -> dict:
        from SALib.analyze import fast

        # Each curve's indices come from its own N runs: the complete curves alone.
        names = [n for n, k in zip(self.problem.names, keep) if k]
        bounds = [b for b, k in zip(self.problem.bounds, keep) if k]
        y = y[np.repeat(keep, self.block_size())]
        if np.ptp(y) == 0:
            return {"constant": float(y[0])}
        with salib_quietly(self.seed):
            si = fast.analyze({"num_vars": len(names), "names": names, "bounds": bounds}, y,
                              M=self.M, num_resamples=RESAMPLES, conf_level=CONF_LEVEL)
        return {"indices": {name: {k: float(si[k][j]) for k in self.INDICES}
                            for j, name in enumerate(names)}}
