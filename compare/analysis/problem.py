"""The problem of a global design: the parameters to vary, their bounds, their groups; and
the errors of a study's arguments (`ArgumentError`: Python's names, `cli()` the command
line's)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
DEFAULT_RANGE = (50.0, 150.0)  # percent of the base value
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


# -- the problem of a global design ------------------------------------------------------

@dataclass(frozen=True)
class Problem:
    """The parameters a global design varies, each uniformly between its bounds; `groups`
    (SALib's: the group of each parameter, in parameter order) makes the design's factors
    the groups, whose members move together."""

    names: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    groups: tuple[str, ...] | None = None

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
        if self.groups is not None:
            _check_groups(self.names, self.groups)

    @property
    def labels(self) -> tuple[str, ...]:
        """The design's factors: the groups (in order of their first member), or the
        parameters."""
        return tuple(dict.fromkeys(self.groups)) if self.groups else self.names

    @property
    def members(self) -> dict[str, tuple[str, ...]]:
        """Each factor's parameters (a parameter alone without groups)."""
        if not self.groups:
            return {n: (n,) for n in self.names}
        return {g: tuple(n for n, h in zip(self.names, self.groups) if h == g)
                for g in self.labels}

    @classmethod
    def from_ranges(cls, names: Sequence[str], base: Mapping[str, float],
                    range_pct: tuple[float, float] = DEFAULT_RANGE,
                    bounds: Mapping[str, tuple[float, float]] | None = None,
                    validate: Callable[[str, float], float] | None = None,
                    groups=None) -> "Problem":
        """Bounds `range_pct` percent of each base value, `bounds` (absolute) where given;
        `groups` as for `assign_groups`.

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
        return cls(tuple(names), tuple(out), assign_groups(tuple(names), groups))

    def salib(self) -> dict:
        out = {"num_vars": len(self.names), "names": list(self.names),
               "bounds": [list(b) for b in self.bounds]}
        if self.groups:
            out["groups"] = list(self.groups)
        return out

    def record(self) -> dict:
        out = {"params": list(self.names), "bounds": [list(b) for b in self.bounds]}
        if self.groups:
            out["groups"] = list(self.groups)
        return out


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


def _check_groups(names: tuple[str, ...], groups: tuple[str, ...]) -> None:
    if len(groups) != len(names):
        raise ArgumentError("groups", f"{len(groups)} group names for {len(names)} parameters "
                                      "(SALib's groups give the group of each parameter)")
    for g in groups:
        if not isinstance(g, str) or not g.strip() or g != g.strip() or "," in g:
            raise ArgumentError("groups", f"group name {g!r} must be a non-empty name "
                                          "without blanks at its ends or commas")
    if len(set(groups)) < 2:
        raise ArgumentError("groups", "one group of every parameter varied is no grouping "
                                      "(SALib needs two or more groups)")
    for g in set(groups):
        if g in names and groups[names.index(g)] != g:
            raise ArgumentError("groups", f"group {g!r} has the name of parameter {g!r}, "
                                          f"which is in group {groups[names.index(g)]!r}: "
                                          "rename the group")


def assign_groups(names: tuple[str, ...], groups) -> tuple[str, ...] | None:
    """The group of each parameter from `groups`: None (no groups), SALib's list (a group
    name per parameter), or a mapping group -> member parameters (a parameter in no group
    is a group of its own, under its name). None when every group is one parameter under
    its own name (that is no grouping)."""
    if groups is None:
        return None
    if isinstance(groups, Mapping):
        of = {}
        for g, members in groups.items():
            if isinstance(members, str):
                raise ArgumentError("groups", f"group {g!r} is a string; give a list of "
                                              "parameter names")
            members = list(members)
            if not members:
                raise ArgumentError("groups", f"group {g!r} has no parameters")
            if g in names and g not in members:  # it would absorb that parameter, ungrouped
                raise ArgumentError("groups", f"group {g!r} has the name of parameter {g!r}, "
                                              "which is not in it: rename the group")
            for p in members:
                if p not in names:
                    raise ArgumentError("groups", f"{p!r} of group {g!r} is not one of the "
                                                  f"parameters varied ({', '.join(names)})")
                if p in of:
                    raise ArgumentError("groups", f"parameter {p!r} is in group {of[p]!r} and "
                                                  f"in group {g!r}; a parameter is in one group")
                of[p] = g
        out = tuple(of.get(n, n) for n in names)
    elif isinstance(groups, (str, bytes)) or not isinstance(groups, Sequence):
        raise ArgumentError("groups", "expected a mapping group -> parameters or SALib's "
                                      f"list of a group per parameter; got "
                                      f"{type(groups).__name__}")
    else:
        out = tuple(groups)
    if list(out) == list(names):
        return None
    _check_groups(names, out)
    return out


def parse_groups(text: str) -> dict[str, tuple[str, ...]]:
    """'front=k_fs,c_fs;rear=k_rs,c_rs' -> {'front': ('k_fs', 'c_fs'), 'rear': (...)}."""
    out = {}
    for part in text.split(";"):
        if not part.strip():
            continue
        name, sep, members = part.partition("=")
        name = name.strip()
        listed = tuple(m.strip() for m in members.split(",") if m.strip())
        if not (sep and name and listed):
            raise ValueError(f"--groups {text!r}: expected NAME=PARAM,PARAM;NAME=PARAM,..., "
                             "e.g. front=k_fs,c_fs;rear=k_rs,c_rs (or a FILE.toml with a "
                             "[groups] table, or truck)")
        if name in out:
            raise ValueError(f"--groups: group {name!r} is given twice")
        out[name] = listed
    if not out:
        raise ValueError(f"--groups {text!r}: no group given")
    return out


def groups_from_toml(text: str, where: str) -> dict[str, tuple[str, ...]]:
    """A [groups] table (NAME = ["PARAM", ...]) of a TOML file's text; ValueError naming
    `where` otherwise."""
    import tomllib

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{where}: not TOML ({exc})") from None
    table = data.get("groups")
    if not isinstance(table, dict) or not table:
        raise ValueError(f"{where}: expected a [groups] table of NAME = [\"PARAM\", ...]")
    out = {}
    for name, members in table.items():
        if not (isinstance(members, list) and members
                and all(isinstance(m, str) and m.strip() for m in members)):
            raise ValueError(f"{where}: groups.{name} must be a list of parameter names")
        out[name] = tuple(m.strip() for m in members)
    return out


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
