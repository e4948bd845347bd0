"""The command line's text parsers: option text -> the values the API takes.

Each turns one option's text into a value, or raises ValueError naming the option and what
it allows (`compare.cli.options` makes it a UsageError); the API takes the values, never
the text.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def _max_level() -> int:
    from compare import api  # (lazily: `python -m compare` loads the engine after its signals)

    return api.MAX_LEVEL_PCT


def parse_levels(text: str) -> tuple[int, ...]:
    """'START:STOP:STEP' in whole percent, STOP always included as the last level.

    '1:200:1' -> 1, 2, ..., 200; '1:10:4' -> 1, 5, 9, 10 (the last step is then shorter;
    each SI is divided by its own step, so it keeps its meaning).
    """
    parts = text.split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        start, stop = int(parts[0]), int(parts[1])
        step = int(parts[2]) if len(parts) == 3 else 1
    except ValueError:
        raise ValueError(f"levels {text!r}: expected START:STOP[:STEP] in whole percent, "
                         "e.g. 1:200:1") from None
    if start < 1 or stop < start or step < 1 or stop > _max_level():
        raise ValueError(f"levels {text!r}: need 1 <= START <= STOP <= {_max_level()} "
                         "and STEP >= 1")
    levels = tuple(range(start, stop + 1, step))
    if levels[-1] != stop:
        levels += (stop,)
    if len(levels) < 2:
        raise ValueError(f"levels {text!r}: need at least two levels for one SI step")
    return levels


def parse_param_names(text: str, known=None, model: str | None = None) -> tuple[str, ...]:
    """'k_rs,s_rs' -> ('k_rs', 's_rs'), checked against `known` (the model's names) when
    given."""
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if known is not None:
        from compare import api

        return api.check_param_names(names, known, model)
    return names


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
