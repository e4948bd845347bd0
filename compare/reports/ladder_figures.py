"""The verification ladder's evidence on disk: the per-point table (`verify --csv`) and two
figures (`verify --plots DIR`), on the caller's Axes.

- `series_panel`: the worst point's time series of two models, and `difference_panel` their
  difference, in the output's unit;
- `points_panel`: each sampled point's difference against its threshold (relative or
  absolute, as the agreement rung judged it).

A ladder in, files out, never a model run: the series come with the `Ladder`.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from firetruck_core.files import make_dir, save_figure, write_text

from compare.reports import figures as figures_

SERIES_PNG, POINTS_PNG = "worst_series.png", "points.png"


def write_csv(rows: list[dict], path) -> Path:
    """The per-point table as CSV (atomically): one row per point, the union of the keys.

    Parameters
    ----------
    rows : list of dict
        `Ladder.to_json()["points"]`.
    path : str or Path

    Returns
    -------
    Path
    """
    columns = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else (repr(v) if isinstance(v, float) else v)
                         for k, v in row.items()})
    write_text(path, buffer.getvalue())
    return Path(path)


def series_panel(series: dict, unit: str | None = None, name: str = "output", ax=None):
    """Each model's time series at one point (the first solid, the others dashed).

    Parameters
    ----------
    series : dict
        model name -> (t, y).
    unit : str, optional
        The series' unit.
    name : str
        What the series is.
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = figures_.new_axes(ax)
    for (model, (t, y)), style in zip(series.items(), ("-", "--", ":", "-.")):
        ax.plot(t, y, style, lw=1.2, label=model)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(figures_.label(name, unit))
    figures_.legend(ax)
    return ax


def difference_panel(series: dict, unit: str | None = None, ax=None):
    """Each model's series minus the first's, at one point.

    Parameters
    ----------
    series : dict
        model name -> (t, y); the first is the reference.
    unit : str, optional
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = figures_.new_axes(ax)
    (ref, (t0, y0)), *others = series.items()
    for model, (t, y) in others:
        ax.plot(t, np.asarray(y) - np.asarray(y0), lw=1.0, label=f"{model} - {ref}")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(figures_.label("difference", unit))
    figures_.legend(ax)
    return ax


def points_panel(rows: list[dict], ax=None):
    """Each sampled point's difference against its threshold (log scale), per model.

    Parameters
    ----------
    rows : list of dict
        The per-point table (`difference:MODEL`, `threshold:MODEL`, `basis:MODEL`).
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = figures_.new_axes(ax)
    others = [k.removeprefix("difference:") for k in (rows[0] if rows else {})
              if k.startswith("difference:")]
    for model in others:
        x = [r["point"] for r in rows]
        d = [r[f"difference:{model}"] for r in rows]
        thr = [r[f"threshold:{model}"] for r in rows]
        shown = [max(v, 1e-300) if v is not None and math.isfinite(v) else np.nan for v in d]
        ax.plot(x, shown, "o", label=f"{model}: difference")
        ax.plot(x, [np.nan if t is None else t for t in thr], "_", ms=14, mew=2,
                label=f"{model}: threshold")
    from matplotlib.ticker import MaxNLocator

    ax.set_yscale("log")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("sampled point (0 = nominal)")
    ax.set_ylabel("difference (relative or absolute)")
    figures_.legend(ax)
    return ax


def write_plots(rows: list[dict], series: dict, directory, unit: str | None = None,
                name: str = "output", dpi: float = 150) -> list[Path]:
    """`points.png` (differences against thresholds) and, where the models give series,
    `worst_series.png` (the worst point's series and their difference) into `directory`.

    Parameters
    ----------
    rows : list of dict
    series : dict
        model name -> (t, y) at the worst point (may be empty).
    directory : str or Path
    unit, name : str, optional
        The series' unit and name.
    dpi : float

    Returns
    -------
    list of Path
    """
    figures_.configure()
    from matplotlib.figure import Figure

    directory = make_dir(directory)
    written = []
    if len(series) >= 2:
        fig = Figure(figsize=(7.0, 5.0), layout="constrained")
        top, bottom = fig.subplots(2, 1, sharex=True)
        series_panel(series, unit, f"series ({name})", ax=top)
        top.set_title("the worst sampled point")
        difference_panel(series, unit, ax=bottom)
        written.append(save_figure(fig, Path(directory) / SERIES_PNG, dpi=dpi))
    fig = Figure(figsize=(7.0, 3.5), layout="constrained")
    points_panel(rows, ax=fig.subplots())
    written.append(save_figure(fig, Path(directory) / POINTS_PNG, dpi=dpi))
    return written


def write_ladder_csv(result, path) -> Path:
    """The ladder's per-point table (`Ladder.to_json()["points"]`) as a CSV file.

    Parameters
    ----------
    result : compare.engine.verification.Ladder
        A ladder of models of yours.
    path : str or Path

    Returns
    -------
    Path

    Example
    -------
    >>> write_ladder_csv(ladder("quarter_car.ode:model,quarter_car.mbs:model"),
    ...                  "points.csv")   # doctest: +SKIP
    """
    return write_csv(result.to_json()["points"], path)


def write_ladder_plots(result, directory, dpi: float = 150) -> list:
    """The worst point's series of the models with their difference (where they give
    series), and each point's difference against its threshold, as PNG files.

    Parameters
    ----------
    result : compare.engine.verification.Ladder
    directory : str or Path
    dpi : float

    Returns
    -------
    list of Path

    Example
    -------
    >>> write_ladder_plots(ladder("quarter_car.ode:model,quarter_car.mbs:model"),
    ...                    "plots")   # doctest: +SKIP
    """
    target = getattr(result.models[0], "target", None)
    outputs = getattr(target, "outputs", None)
    unit = (outputs.get(result.output) if isinstance(outputs, Mapping) and result.output
            else getattr(target, "output_unit", None))
    name = result.output or getattr(target, "output", None) or "output"
    return write_plots(result.to_json()["points"], result.worst_series(),
                                      directory, unit if isinstance(unit, str) else None,
                                      str(name), dpi)
