"""The one figure helper of the reports: units as math, readable ticks, panel grids.

Figures are for a reader: every axis labelled with its unit, tick labels that do not run
together (engineering notation: 300 k, not 300000), the nominal value marked. Panel
functions take `ax=` and return the Axes (a new figure when None); grid figures are built
from them.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import stat
import sys
import tempfile
from pathlib import Path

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
    configure()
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
    configure()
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


# --- matplotlib, quietly ------------------------------------------------------------
#
# Matplotlib for the reports' figures, quietly: where it keeps its files, and the legend.
#
# Matplotlib keeps a config and a cache directory (on Linux `~/.config/matplotlib` and
# `~/.cache/matplotlib`, or `$XDG_CONFIG_HOME`, `$XDG_CACHE_HOME`). Where they cannot be
# created or written (a read-only or missing HOME, as on a batch node or in a container), it
# logs a warning on every import and falls back to a fresh temporary directory. `configure`,
# called before matplotlib is first imported, points `MPLCONFIGDIR` at a private per-user
# directory in the temporary directory instead (`$TMPDIR/matplotlib-UID`, mode 0700; a fresh
# one if that name belongs to someone else or is open to others), as the analytic model does
# for numba's cache. A `MPLCONFIGDIR` that is set is the user's choice and left alone.

def configure() -> str | None:
    """Set MPLCONFIGDIR where matplotlib's default directories cannot be written (before
    matplotlib is imported; afterwards it is too late and nothing is changed). Returns the
    directory set, or None."""
    if "matplotlib" in sys.modules or os.environ.get("MPLCONFIGDIR"):
        return None
    if all(_writable(d) for d in _default_dirs()):
        return None
    directory = _private_dir(Path(tempfile.gettempdir()) / f"matplotlib-{os.getuid()}")
    os.environ["MPLCONFIGDIR"] = str(directory)  # inherited by worker processes
    return str(directory)


def _default_dirs() -> list[Path | None]:
    """The config and cache directories matplotlib would use (None: no home to find)."""
    try:
        home = Path.home()
    except RuntimeError:
        return [None]
    if sys.platform.startswith(("linux", "freebsd")):
        return [Path(os.environ.get("XDG_CONFIG_HOME") or home / ".config") / "matplotlib",
                Path(os.environ.get("XDG_CACHE_HOME") or home / ".cache") / "matplotlib"]
    return [home / ".matplotlib"]


def _writable(directory: Path | None) -> bool:
    """Whether `directory` exists (or can be made) and is writable, as matplotlib checks."""
    if directory is None:
        return False
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return directory.is_dir() and os.access(directory, os.W_OK)


def _private_dir(shared: Path) -> Path:
    """`shared` if it is (or can be made) a directory of ours that nobody else can write;
    else a fresh directory of our own."""
    try:
        shared.mkdir(mode=0o700, exist_ok=True)
        st = shared.lstat()
        if stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() \
                and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
            return shared
    except OSError:
        pass
    return Path(tempfile.mkdtemp(prefix="matplotlib-"))


def legend(ax, **options) -> None:
    """A legend on `ax` if anything on it has a label (matplotlib warns otherwise: a figure
    of a study with no results yet)."""
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(**options)


# --- the rules every figure of the project follows ------------------------------------
#
# A figure must read on a projector: one colour per quantity (whatever model drew it), one
# line style per model (whatever quantity), the legend outside the data, axes labelled in
# words with units (no code names, no offset exponents), at least DPI dots per inch, and no
# figure less than MIN_ASPECT as tall as it is wide. tests/test_figures.py checks the dpi
# and aspect of every committed PNG under docs/.

MIN_ASPECT = 1 / 3  # height / width of a figure, at least
COLOURS = {  # quantity -> colour (matplotlib's tab10, colour-blind friendly in order)
    "body acceleration": "tab:blue", "heave": "tab:blue", "pitch": "tab:orange",
    "front": "tab:green", "rear": "tab:red", "road work": "tab:purple",
    "dissipated": "tab:brown", "kinetic": "tab:pink", "stored": "tab:olive",
    "kinematics": "tab:orange", "numerics": "tab:cyan", "mode": "0.35", "road": "tab:gray",
}
MODEL_STYLES = {  # model -> line style
    "analytic": "-", "analytic exact": "-", "analytic small-angle": ":", "mbs": "--",
    "ours": "-.", "nominal": "-",
}
WORDS = {  # code name -> axis label in words, with its unit
    "x_m": "body heave x_m [m]", "phi": "body pitch phi [rad]", "x_f": "front axle x_f [m]",
    "x_r": "rear axle x_r [m]", "x_m_dot": "body heave rate [m/s]",
    "phi_dot": "pitch rate [rad/s]", "x_f_dot": "front axle velocity [m/s]",
    "x_r_dot": "rear axle velocity [m/s]", "x_m_ddot": "body acceleration [m/s²]",
    "t": "time [s]",
}


def rules(fig) -> None:
    """Check a figure against the rules before it is saved: ValueError when it is flatter
    than MIN_ASPECT.

    Parameters
    ----------
    fig : matplotlib.figure.Figure

    Example
    -------
    >>> from matplotlib.figure import Figure
    >>> rules(Figure(figsize=(8, 4)))
    """
    width, height = fig.get_size_inches()
    if height < MIN_ASPECT * width:
        raise ValueError(f"figure {width:g} x {height:g} in: less than {MIN_ASPECT:.2f} as "
                         "tall as it is wide (a strip cannot be projected)")


def legend_outside(ax, **options) -> None:
    """The legend to the right of the data (or below it: ``where="below"``), never on it.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    **options
        Passed to ``ax.legend`` (``where="below"`` puts it under the axes).

    Example
    -------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> ax = plt.figure().add_subplot(); _ = ax.plot([0, 1], label="x")
    >>> legend_outside(ax)
    """
    where = options.pop("where", "right")
    place = (dict(loc="upper left", bbox_to_anchor=(1.01, 1.0)) if where == "right" else
             dict(loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=3))
    legend(ax, borderaxespad=0.0, frameon=False, **place, **options)


def plain_numbers(ax) -> None:
    """Tick labels as plain numbers: no offset (``+2.6e-1``) and no shared exponent.

    Parameters
    ----------
    ax : matplotlib.axes.Axes

    Example
    -------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> plain_numbers(plt.figure().add_subplot())
    """
    for axis in (ax.xaxis, ax.yaxis):
        formatter = axis.get_major_formatter()
        if hasattr(formatter, "set_useOffset"):
            formatter.set_useOffset(False)
            formatter.set_scientific(False)


def save(fig, path, *, dpi: float = DPI) -> Path:
    """Check `fig` against the rules and save it as PNG at `dpi` (at least DPI).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
    dpi : float

    Returns
    -------
    Path

    Example
    -------
    >>> from matplotlib.figure import Figure
    >>> save(Figure(figsize=(6, 3)), "/tmp/x.png")   # doctest: +SKIP
    """
    from firetruck_core.files import save_figure

    rules(fig)
    if dpi < DPI:
        raise ValueError(f"dpi {dpi:g}: figures are saved at {DPI} dpi or more")
    return save_figure(fig, path, dpi=dpi)


def projector() -> None:
    """Matplotlib's defaults set to the rules, for figures drawn with pyplot (a notebook):
    DPI, fonts that read on a slide, no offset exponents, legends without a frame.

    Example
    -------
    >>> projector()
    """
    configure()
    import matplotlib as mpl

    mpl.rcParams.update({"figure.dpi": DPI, "savefig.dpi": DPI, "font.size": 11,
                         "axes.titlesize": 11, "axes.labelsize": 11, "legend.fontsize": 9,
                         "axes.formatter.useoffset": False, "legend.frameon": False})
