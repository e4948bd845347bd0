"""Designs: what a study runs, as samples, and (for the global ones) its indices.

A design turns a problem (the parameters to vary and their ranges) into
samples, each with a stable id, a full parameter point (every parameter of the
model; those the design does not vary stay at their base value) and a
descriptor (what the design says about the sample: the columns of its table).

- `OAT(params, levels)`: spec section 7's plan, one parameter at one level
  (p_i = i/100 * p0) with the others at base; id "PARAM@LEVEL".
- `Morris(problem, trajectories, num_levels, seed)`: SALib's Morris
  trajectories (r (D + 1) runs); `analyze` gives mu, mu_star (with its
  bootstrap confidence interval) and sigma per parameter.
- `Sobol(problem, samples, seed)`: Saltelli's extension of the Sobol' sequence
  (SALib.sample.sobol, scrambled, with second order: N (2D + 2) runs);
  `analyze` gives S1, ST (with bootstrap intervals) and S2.

The id of a global sample is its row in SALib's matrix, which the seed fixes:
the same design always gives the same samples, so a store is checked against
the design and resumed.

Sampling and estimators are SALib's; nothing here estimates an index itself.
An estimator needs complete groups of runs (a Morris trajectory, a Saltelli
block of one base sample): a group with a failed or missing run is left out and
counted, and the indices come from the complete groups (fewer of them: wider
intervals), never from filled-in numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

CONF_LEVEL = 0.95  # of every interval reported
RESAMPLES = 1000  # bootstrap resamples for the intervals (SALib's default is 100)
DEFAULT_RANGE = (50.0, 150.0)  # percent of the base value
MAX_LEVEL_PCT = 100_000  # 1000 x the base value: beyond any study, and keeps plans finite
MORRIS_LEVELS = 4  # grid levels of Morris' trajectories (SALib's default)
MAX_RUNS = 10_000_000  # a design larger than this is a typo, not a study


_NO_VALUE = object()


class ArgumentError(ValueError):
    """A bad value of one argument of a study, named as Python names it.

    `argument`: the name (params, levels, bounds, range, trajectories, samples, seed,
    method); `problem`: what is wrong; `value`: the value given, where the message shows
    it. ``str()`` is ``"ARGUMENT=VALUE: PROBLEM"`` (``"ARGUMENT: PROBLEM"`` without a
    value), in Python's terms; `cli()` the same in the command line's (``--ARGUMENT
    VALUE: PROBLEM``).

    Example
    -------
    >>> str(ArgumentError("seed", "need a whole number from 0 to 9", -1))
    'seed=-1: need a whole number from 0 to 9'
    >>> ArgumentError("seed", "need a whole number from 0 to 9", -1).cli()
    '--seed -1: need a whole number from 0 to 9'
    """

    def __init__(self, argument: str, problem: str, value=_NO_VALUE):
        self.argument, self.problem, self.value = argument, problem, value
        given = value is not _NO_VALUE
        super().__init__(f"{argument}={value!r}: {problem}" if given
                         else f"{argument}: {problem}")

    def cli(self, option: str | None = None) -> str:
        """The message naming the command line's option (default ``--ARGUMENT``)."""
        option = option or f"--{self.argument}"
        value = "" if self.value is _NO_VALUE else f" {self.value}"
        return f"{option}{value}: {self.problem}"

    def __reduce__(self):
        return type(self), (self.argument, self.problem, self.value)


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


# -- the problem of a global design ------------------------------------------------------

@dataclass(frozen=True)
class Problem:
    """The parameters a global design varies, each uniformly between its bounds."""

    names: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]

    def __post_init__(self):
        if not self.names:
            raise ArgumentError("params", "a global design needs at least one parameter")
        if len(self.names) != len(self.bounds):
            raise ArgumentError("bounds", f"{len(self.names)} parameters but "
                                          f"{len(self.bounds)} bounds")
        for name, (low, high) in zip(self.names, self.bounds):
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise ArgumentError("bounds", f"parameter {name!r}: ({low:g}, {high:g}) must "
                                              "be finite with low < high")

    @classmethod
    def from_ranges(cls, names: Sequence[str], base: Mapping[str, float],
                    range_pct: tuple[float, float] = DEFAULT_RANGE,
                    bounds: Mapping[str, tuple[float, float]] | None = None,
                    validate: Callable[[str, float], float] | None = None) -> "Problem":
        """Bounds `range_pct` percent of each base value, `bounds` (absolute) where given.

        `validate(name, value)` (the model's) checks both ends against the parameter's
        allowed range; the ranges are intervals, so every point between is allowed too.
        """
        bounds = dict(bounds or {})
        unknown = sorted(set(bounds) - set(names), key=str)
        if unknown:
            raise ArgumentError("bounds", f"{unknown[0]!r} is not one of the parameters varied "
                                          f"({', '.join(names)})")
        range_pct = _pair("range", range_pct)
        out = []
        for name in names:
            if name in bounds:
                low, high = _pair("bounds", bounds[name], name)
                argument, given = "bounds", f"({low:g}, {high:g})"
            else:
                p0 = base[name]
                if p0 == 0:
                    raise ArgumentError("bounds", f"parameter {name!r} has base value 0, so a "
                                                  "range in percent of it is empty: give its "
                                                  "bounds")
                low, high = sorted((range_pct[0] / 100 * p0, range_pct[1] / 100 * p0))
                argument = "range"
                given = f"({range_pct[0]:g}, {range_pct[1]:g}) % of the base {p0:g}"
            if not low < high:
                raise ArgumentError(argument, f"parameter {name!r}: {given} gives low {low:g} "
                                              f">= high {high:g}; need low < high")
            if validate is not None:
                for end in (low, high):
                    try:
                        validate(name, end)
                    except ValueError as exc:
                        raise ArgumentError(argument, f"{exc} (from {given})") from None
            out.append((float(low), float(high)))
        return cls(tuple(names), tuple(out))

    def salib(self) -> dict:
        return {"num_vars": len(self.names), "names": list(self.names),
                "bounds": [list(b) for b in self.bounds]}

    def record(self) -> dict:
        return {"params": list(self.names), "bounds": [list(b) for b in self.bounds]}


def _pair(argument: str, value, name: str | None = None) -> tuple[float, float]:
    """(low, high) from a pair of finite real numbers; ArgumentError naming `argument` (and
    the parameter) otherwise."""
    where = f"parameter {name!r}: " if name is not None else ""
    try:
        low, high = value
    except (TypeError, ValueError):
        raise ArgumentError(argument, f"{where}{value!r:.60} is not a pair (low, high) of "
                                      "numbers") from None
    if not all(isinstance(x, (int, float, np.integer, np.floating))
               and not isinstance(x, bool) and math.isfinite(x) for x in (low, high)):
        raise ArgumentError(argument, f"{where}{value!r:.60} is not a pair (low, high) of "
                                      "finite numbers")
    return float(low), float(high)


def parse_range(text: str) -> tuple[float, float]:
    """'50:150' (percent of the base value) -> (50.0, 150.0)."""
    low, sep, high = text.partition(":")
    try:
        if not sep:
            raise ValueError
        low_f, high_f = float(low), float(high)
    except ValueError:
        raise ValueError(f"--range {text!r}: expected LOW:HIGH in percent of the base value, "
                         "e.g. 50:150") from None
    if not (math.isfinite(low_f) and math.isfinite(high_f) and 0 <= low_f < high_f):
        raise ValueError(f"--range {text!r}: need 0 <= LOW < HIGH (percent of the base value)")
    return low_f, high_f


def parse_bounds(texts: Sequence[str]) -> dict[str, tuple[float, float]]:
    """['k_rs=2e5:6e5', ...] -> {'k_rs': (2e5, 6e5), ...}."""
    out = {}
    for text in texts:
        name, sep, rest = text.partition("=")
        low, sep2, high = rest.partition(":")
        name = name.strip()
        try:
            if not (sep and sep2 and name):
                raise ValueError
            pair = (float(low), float(high))
        except ValueError:
            raise ValueError(f"--bounds {text!r}: expected NAME=LOW:HIGH, e.g. "
                             "k_rs=2e5:6e5") from None
        if name in out:
            raise ValueError(f"--bounds {name}: given twice")
        if not (math.isfinite(pair[0]) and math.isfinite(pair[1]) and pair[0] < pair[1]):
            raise ValueError(f"--bounds {text!r}: parameter {name!r} needs finite "
                             "LOW < HIGH")
        out[name] = pair
    return out


# -- global designs ----------------------------------------------------------------------

def _samples(design, base: Mapping[str, float]) -> list[Sample]:
    names = design.problem.names
    out = []
    for i, row in enumerate(design.matrix):
        values = {n: float(x) for n, x in zip(names, row)}
        out.append(Sample(str(i), {**base, **values}, values))
    return out


def _complete(outputs, group: int) -> np.ndarray:
    """Which groups of `group` consecutive runs have every output (no NaN)."""
    y = np.asarray(outputs, dtype=float).reshape(-1, group)
    return np.isfinite(y).all(axis=1)


def _check_count(what: str, n: int, low: int, high: int) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not low <= n <= high:
        raise ArgumentError(what, f"need a whole number from {low} to {high}", n)
    return int(n)


@dataclass(frozen=True)
class Morris:
    """Morris' elementary effects on `trajectories` random trajectories (SALib)."""

    problem: Problem
    trajectories: int = 20
    num_levels: int = MORRIS_LEVELS
    seed: int = 0

    method = "morris"
    INDICES = ("mu_star", "mu_star_conf", "sigma", "mu")

    def __post_init__(self):
        d = len(self.problem.names)
        _check_count("trajectories", self.trajectories, 2, MAX_RUNS // (d + 1))
        _check_count("num_levels", self.num_levels, 2, 1000)
        _check_count("seed", self.seed, 0, 2**32 - 1)

    @cached_property
    def matrix(self) -> np.ndarray:
        from SALib.sample import morris

        return morris.sample(self.problem.salib(), self.trajectories,
                             num_levels=self.num_levels, seed=self.seed)

    def size(self) -> int:
        return self.trajectories * (len(self.problem.names) + 1)

    def group_size(self) -> int:
        return len(self.problem.names) + 1  # one trajectory

    def samples(self, base: Mapping[str, float]) -> list[Sample]:
        return _samples(self, base)

    def record(self) -> dict:
        return {"method": self.method, **self.problem.record(),
                "trajectories": self.trajectories, "num_levels": self.num_levels,
                "seed": self.seed}

    def analyze(self, outputs) -> dict:
        """Indices from the outputs in sample order (NaN where failed or missing)."""
        from SALib.analyze import morris

        keep = _complete(outputs, self.group_size())
        result = {"groups": int(keep.size), "complete": int(keep.sum()), "indices": None}
        if keep.sum() < 2:  # sigma and the interval need two trajectories
            return result
        rows = np.repeat(keep, self.group_size())
        si = morris.analyze(self.problem.salib(), self.matrix[rows],
                            np.asarray(outputs, dtype=float)[rows],
                            num_resamples=RESAMPLES, conf_level=CONF_LEVEL,
                            num_levels=self.num_levels,
                            # a Generator: SALib's bootstrap is then seeded for any seed
                            seed=np.random.default_rng(self.seed))
        result["indices"] = {name: {k: float(si[k][j]) for k in self.INDICES}
                             for j, name in enumerate(self.problem.names)}
        return result


@dataclass(frozen=True)
class Sobol:
    """Sobol' indices from Saltelli's scheme on a scrambled Sobol' sequence (SALib)."""

    problem: Problem
    n: int = 64
    seed: int = 0

    method = "sobol"
    INDICES = ("S1", "S1_conf", "ST", "ST_conf")

    def __post_init__(self):
        d = len(self.problem.names)
        n = _check_count("samples", self.n, 2, MAX_RUNS // (2 * d + 2))
        if n & (n - 1):
            below = 1 << (n.bit_length() - 1)
            raise ArgumentError("samples", "the Sobol' sequence keeps its balance only for a "
                                           f"power of 2 (e.g. {below} or {2 * below})", n)
        _check_count("seed", self.seed, 0, 2**32 - 1)

    @cached_property
    def matrix(self) -> np.ndarray:
        from SALib.sample import sobol

        return sobol.sample(self.problem.salib(), self.n, calc_second_order=True,
                            scramble=True, seed=self.seed)

    def size(self) -> int:
        return self.n * self.group_size()

    def group_size(self) -> int:
        return 2 * len(self.problem.names) + 2  # one base sample's block (A, AB, BA, B)

    def samples(self, base: Mapping[str, float]) -> list[Sample]:
        return _samples(self, base)

    def record(self) -> dict:
        return {"method": self.method, **self.problem.record(), "samples": self.n,
                "second_order": True, "seed": self.seed}

    def analyze(self, outputs) -> dict:
        """Indices from the outputs in sample order (NaN where failed or missing)."""
        from SALib.analyze import sobol

        keep = _complete(outputs, self.group_size())
        result = {"groups": int(keep.size), "complete": int(keep.sum()), "indices": None,
                  "S2": None}
        y = np.asarray(outputs, dtype=float)[np.repeat(keep, self.group_size())]
        if keep.sum() < 2:
            return result
        if np.ptp(y) == 0:  # a constant output has no variance to apportion
            result["constant"] = float(y[0])
            return result
        si = sobol.analyze(self.problem.salib(), y, calc_second_order=True,
                           num_resamples=RESAMPLES, conf_level=CONF_LEVEL,
                           seed=np.random.default_rng(self.seed))  # seeded for any seed
        names = self.problem.names
        result["indices"] = {name: {k: float(si[k][j]) for k in self.INDICES}
                             for j, name in enumerate(names)}
        result["S2"] = {f"{a},{b}": {"S2": float(si["S2"][i][j]),
                                     "S2_conf": float(si["S2_conf"][i][j])}
                        for i, a in enumerate(names) for j, b in enumerate(names) if i < j}
        return result


METHODS = {"morris": Morris, "sobol": Sobol}


def from_record(record: dict):
    """The global design a store's provenance describes."""
    problem = Problem(tuple(record["params"]), tuple(tuple(b) for b in record["bounds"]))
    if record["method"] == "morris":
        return Morris(problem, record["trajectories"], record["num_levels"], record["seed"])
    if record["method"] == "sobol":
        return Sobol(problem, record["samples"], record["seed"])
    raise ValueError(f"unknown design method {record['method']!r}")
