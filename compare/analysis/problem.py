"""The problem of a global design: the parameters to vary, their bounds, their groups; and
the errors of a study's arguments (`ArgumentError`: Python's names, `cli()` the command
line's)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
DEFAULT_RANGE = (50.0, 150.0)  # percent of the base value
from compare.errors import ArgumentError  # noqa: F401 (this module's errors, for its callers)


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
