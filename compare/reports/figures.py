"""The one figure helper of the reports: units as math, readable ticks, panel grids.

Figures are for a reader: every axis labelled with its unit, tick labels that do not run
together (engineering notation: 300 k, not 300000), the nominal value marked. Panel
functions take `ax=` and return the Axes (a new figure when None); grid figures are built
from them.
"""

from __future__ import annotations

import contextlib
import math
import re

DPI = 150  # readable on a slide; 300 for print (dpi=)
DIMENSIONLESS = ("", "-", "–", "1")


def math_unit(unit: str | None) -> str:
    """A unit as matplotlib mathtext: "N/m^s_rs" -> $\\mathrm{N/m}^{s_{rs}}$.

    Parameters
    ----------
    unit : str or None
        A unit as the spec writes it (``^`` an exponent, ``_`` a subscript).

    Returns
    -------
    str
        Mathtext for an axis label ("" for none or a dimensionless one).

    Example
    -------
    >>> math_unit("N/(m/s)^d_fs")
    '$\\\\mathrm{N/(m/s)}^{d_{fs}}$'
    >>> math_unit("kg")
    'kg'
    """
    if unit is None or unit.strip() in DIMENSIONLESS:
        return ""
    if "^" not in unit:
        return unit
    base, exponent = unit.split("^", 1)
    exponent = re.sub(r"_(\w+)", r"_{\1}", exponent)
    return f"$\\mathrm{{{base}}}^{{{exponent}}}$"


def label(name: str, unit: str | None) -> str:
    """An axis label: the name and its unit in brackets (none for a dimensionless one).

    Parameters
    ----------
    name : str
        What the axis shows.
    unit : str or None
        Its unit (`math_unit`).

    Returns
    -------
    str

    Example
    -------
    >>> label("k_rs", "N/m^s_rs")
    'k_rs [$\\\\mathrm{N/m}^{s_{rs}}$]'
    """
    shown = math_unit(unit)
    return f"{name} [{shown}]" if shown else name


def readable_ticks(ax, axis: str = "x", magnitude: float = 1.0) -> None:
    """Tick labels that do not run together: few of them, and for values of 1e4 and more
    engineering notation (300k, not 300000; small values keep plain decimals, since a
    prefix such as m would read as a unit).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    axis : {"x", "y"}
    magnitude : float
        A typical value on the axis (its base value).

    Example
    -------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> readable_ticks(plt.figure().add_subplot(), "x", 3e5)
    """
    from matplotlib.ticker import EngFormatter, MaxNLocator

    which = ax.xaxis if axis == "x" else ax.yaxis
    which.set_major_locator(MaxNLocator(4))
    if abs(magnitude) >= 1e4:
        which.set_major_formatter(EngFormatter(sep=""))


def new_axes(ax=None):
    """`ax`, or the Axes of a new figure (pyplot's, so that it shows in a notebook).

    Parameters
    ----------
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes

    Example
    -------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> new_axes().get_figure() is not None
    True
    """
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.figure(layout="constrained").add_subplot()


def grid(n: int, width: float = 3.4, height: float = 2.8):
    """A figure of `n` panels, at most 4 a row (unused cells hidden), off pyplot.

    Parameters
    ----------
    n : int
        Panels.
    width, height : float
        Inches per panel.

    Returns
    -------
    (Figure, list of Axes)

    Example
    -------
    >>> fig, axes = grid(5)
    >>> len(axes)
    5
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ncols = min(4, n)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    FigureCanvasAgg(fig)  # Agg, whatever pyplot's backend is
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, list(axes[:n])


def styled(style: str | None):
    """A context in which figures take matplotlib style `style` (None: as they are).

    Parameters
    ----------
    style : str, optional
        A matplotlib style name (``"seaborn-v0_8-paper"``, ``"grayscale"``...).

    Returns
    -------
    context manager

    Example
    -------
    >>> with styled(None):
    ...     pass
    """
    if style is None:
        return contextlib.nullcontext()
    import matplotlib.pyplot as plt

    return plt.style.context(style)
