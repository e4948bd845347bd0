"""Records as plain JSON values (dataclasses, tuples, non-finite floats)."""

from __future__ import annotations

import dataclasses
import json
import math


def _same(x: float) -> float:
    return x


def jsonable(value, nonfinite=_same):
    """`value` as plain JSON values: dataclasses as dicts, tuples as lists, keys as strings.

    Parameters
    ----------
    value : object
        A dataclass, mapping, sequence or JSON scalar (numpy scalars and arrays too).
    nonfinite : callable
        What a float that is not finite becomes (default: kept, as Python's json writes
        and reads it back: a store's settings, whose identity must not change);
        `null_nonfinite` and `text_infinity` are the reports' choices.

    Returns
    -------
    object
        Plain dicts, lists, strings, numbers, booleans and None.

    Raises
    ------
    TypeError
        Something JSON cannot hold.

    Example
    -------
    >>> jsonable({"a": (1, float("inf"))}, text_infinity)
    {'a': [1, 'inf']}
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    if isinstance(value, dict):
        return {str(k): jsonable(v, nonfinite) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v, nonfinite) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # numpy
        return jsonable(value.tolist(), nonfinite)
    if isinstance(value, float) and not math.isfinite(value):
        return nonfinite(value)
    return json.loads(json.dumps(value))


def null_nonfinite(x: float) -> None:
    """NaN or infinity as null (a measurement that does not exist: a rung whose run failed).

    Parameters
    ----------
    x : float
        A non-finite float.

    Returns
    -------
    None

    Example
    -------
    >>> null_nonfinite(float("nan")) is None
    True
    """
    return None


def text_infinity(x: float) -> str | None:
    """Infinity as "inf" / "-inf" (an infinite SI, a step from RMS 0, is a result); NaN as
    null.

    Parameters
    ----------
    x : float
        A non-finite float.

    Returns
    -------
    str or None

    Example
    -------
    >>> text_infinity(float("-inf"))
    '-inf'
    """
    return None if math.isnan(x) else "inf" if x > 0 else "-inf"
