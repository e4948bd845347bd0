"""The one markdown helper of the reports and study pages: numbers, fractions, tables."""

from __future__ import annotations

import math


def number(x, digits: int = 4) -> str:
    """A number in a table: `digits` significant digits; "–" for none (or NaN), "inf" for
    infinity.

    Parameters
    ----------
    x : float or None
        The value.
    digits : int
        Significant digits.

    Returns
    -------
    str

    Example
    -------
    >>> number(0.000123456, 3), number(None), number(float("inf"))
    ('0.000123', '–', 'inf')
    """
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def fraction(x) -> str:
    """A membership or share in [0, 1] to three decimals; "–" for none.

    Parameters
    ----------
    x : float or None

    Returns
    -------
    str

    Example
    -------
    >>> fraction(0.70449)
    '0.704'
    """
    return "–" if x is None else f"{x:.3f}"


def table(header, rows) -> list[str]:
    """A markdown table as lines.

    Parameters
    ----------
    header : sequence of str
        Column titles.
    rows : iterable of sequences
        Cells (each turned into text with str).

    Returns
    -------
    list of str

    Example
    -------
    >>> table(["a", "b"], [[1, 2]])
    ['| a | b |', '|---|---|', '| 1 | 2 |']
    """
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(map(str, r)) + " |" for r in rows]
