"""The OAT report's figures: each parameter's output and SI per step, on the caller's Axes.

Panel functions (`rms_panel`, `si_panel`) take `ax=` and return the Axes; `rms_figure` and
`si_figure` draw every parameter of a study in one Figure; `figures` writes them into a
store (`figure_files`: rms.png and si.png for the trucks' default output, OUTPUT.png and
si-OUTPUT.png for another).
"""

from __future__ import annotations

import math
from pathlib import Path

from firetruck_core.files import save_figure

from compare.analysis.designs import level_value
from compare.analysis.sensitivity import THRESHOLDS
from compare.reports import figures as figures_
from compare.reports.outputs import report_file, unit_of, value_figure

RMS_PNG, SI_PNG = "rms.png", "si.png"  # the figures of the trucks' default output, rms
STYLES = ("-", "--", ":", "-.")  # the reference solid, then dashed...: visible where they coincide


def _values(prov: dict, param: str, levels) -> list[float]:
    p0 = prov["parameter_set"]["values"][param]
    return [level_value(p0, level) for level in levels]


def output_label(report: dict) -> str:
    """The output axis' label: the output's declared name (RMS for the spec's) and unit."""
    d = report["described"]
    if d["name"] == "output" and not report["trucks"]:  # a model that declares no name
        own = report["provenance"]["settings"][report["provenance"]["plan"]["models"][0]]
        return figures_.label(own.get("output", "output"), d["unit"] or None)
    return figures_.label(d["symbol"], d["unit"] or None)


def _axis(ax, report: dict, param: str, percent: bool) -> None:
    """The parameter axis: its label and unit (or % of the base value), readable ticks, the
    base value marked."""
    base = report["provenance"]["parameter_set"]["values"][param]
    if percent:
        ax.set_xlabel(f"{param} [% of the base value]", fontsize=8)
    else:
        ax.set_xlabel(figures_.label(param, unit_of(param, report)), fontsize=8)
        figures_.readable_ticks(ax, "x", base)
    ax.axvline(100.0 if percent else base, color="grey", lw=0.7, ls=":", label="base value")
    ax.tick_params(labelsize=7)


def _lines(report: dict, param: str):
    """(model, line style, its results for `param`) per model, the reference first."""
    models = report["provenance"]["plan"]["models"]
    return [(m, STYLES[i % len(STYLES)], report["results"][m][param])
            for i, m in enumerate(models)]


def rms_panel(report: dict, param: str, ax=None, *, percent: bool = False):
    """The output against one parameter's value, every model overlaid, failed runs marked.

    Parameters
    ----------
    report : dict
        `build`'s report.
    param : str
        A parameter of the study.
    ax : matplotlib.axes.Axes, optional
        Where to draw (a new figure if None).
    percent : bool
        x in percent of the base value instead of the value in its unit.

    Returns
    -------
    matplotlib.axes.Axes

    Example
    -------
    >>> ax = rms_panel(build("results/quick"), "k_rs")   # doctest: +SKIP
    """
    ax = figures_.new_axes(ax)
    lines = _lines(report, param)
    exponent = _exponent([y for _, _, r in lines for y in r["rms"] if y is not None])
    for m, style, r in lines:
        x = r["levels"] if percent else _values(report["provenance"], param, r["levels"])
        ax.plot(x, [float("nan") if y is None else y / 10.0 ** exponent for y in r["rms"]],
                style, label=m, lw=1.2)
        bad = [xi for xi, y in zip(x, r["rms"]) if y is None]
        if bad:
            ax.plot(bad, [0] * len(bad), "x", color="red", ms=3,
                    transform=ax.get_xaxis_transform(), label=f"{m} failed")
    _axis(ax, report, param, percent)
    ax.set_ylabel(output_label(report) + (f", in units of 1e{exponent}" if exponent else ""),
                  fontsize=8)
    return ax


# matplotlib's tick locator overflows on data near the largest float (it multiplies the
# limits: "arange: cannot compute length" at 1e308), so outputs beyond this are drawn scaled
LARGEST_DRAWN = 1e100


def _exponent(values) -> int:
    """0, or the power of ten the output axis is drawn in where |values| pass LARGEST_DRAWN."""
    largest = max((abs(v) for v in values), default=0.0)
    return int(math.floor(math.log10(largest))) if largest > LARGEST_DRAWN else 0


def si_panel(report: dict, param: str, ax=None, *, percent: bool = False):
    """SI per step against the step's start value, the set thresholds drawn.

    Parameters
    ----------
    report, param, ax, percent
        As for `rms_panel`.

    Returns
    -------
    matplotlib.axes.Axes

    Example
    -------
    >>> ax = si_panel(build("results/quick"), "k_rs")   # doctest: +SKIP
    """
    ax = figures_.new_axes(ax)
    for m, style, r in _lines(report, param):
        starts = r["levels"][:-1]  # a step drawn at its start p_i
        x = starts if percent else _values(report["provenance"], param, starts)
        ax.plot(x, [float("nan") if s is None else min(s, 1e6) for s in r["si"]], style,
                label=m, lw=1.0)
    for threshold in THRESHOLDS:
        ax.axhline(threshold, color="grey", lw=0.7, ls="--")
    ax.set_yscale("symlog", linthresh=0.01)  # SI spans 0 to 100s: linear near 0
    ax.set_ylim(bottom=0)
    _axis(ax, report, param, percent)
    ax.set_ylabel(f"SI [% of {report['described']['symbol']} per 1 % step]", fontsize=8)
    return ax


# A figure of every parameter grows with the study (1000 parameters: 2040 x 105000 px and
# minutes to draw), so past MAX_PANELS it shows the most sensitive and says so.
MAX_PANELS = 24  # 6 rows of 4


def shown_params(report: dict, limit: int = MAX_PANELS) -> list[str]:
    """The parameters the figures draw: all of the study's, or past `limit` the `limit`
    with the largest SI of any model (most sensitive first; ties in the plan's order).

    Parameters
    ----------
    report : dict
        `build`'s report.
    limit : int
        The most panels a figure draws.

    Returns
    -------
    list of str

    Example
    -------
    >>> shown_params(build("results/quick"))   # doctest: +SKIP
    """
    params = list(report["provenance"]["plan"]["params"])
    if len(params) <= limit:
        return params

    def worst(p):  # the largest SI of any model, failed steps and models left out
        values = [r[p]["si_worst"] for r in report["results"].values()
                  if p in r and r[p]["si_worst"] is not None]
        return max(values, default=-1.0)

    return sorted(params, key=lambda p: -worst(p))[:limit]


def _figure(report: dict, panel, *, percent: bool, legend_title: str | None = None):
    params, shown = report["provenance"]["plan"]["params"], shown_params(report)
    fig, axes = figures_.grid(len(shown))
    for ax, p in zip(axes, shown):
        panel(report, p, ax, percent=percent)
        ax.set_title(p, fontsize=9)
    figures_.legend(axes[0], fontsize=7, title=legend_title, title_fontsize=7)
    if len(shown) < len(params):
        fig.suptitle(f"the {len(shown)} most sensitive of {len(params)} parameters (largest "
                     f"SI of any model); {len(params) - len(shown)} left out, report.md has "
                     "every one", fontsize=9)
    return fig


def rms_figure(report: dict, *, percent: bool = False):
    """`rms_panel` for every parameter of the study, in one Figure.

    Parameters
    ----------
    report : dict
        `build`'s report.
    percent : bool
        x in percent of the base value.

    Returns
    -------
    matplotlib.figure.Figure

    Example
    -------
    >>> fig = rms_figure(build("results/quick"))   # doctest: +SKIP
    """
    return _figure(report, rms_panel, percent=percent)


def si_figure(report: dict, *, percent: bool = False):
    """`si_panel` for every parameter of the study, in one Figure.

    Parameters
    ----------
    report : dict
        `build`'s report.
    percent : bool
        x in percent of the base value.

    Returns
    -------
    matplotlib.figure.Figure

    Example
    -------
    >>> fig = si_figure(build("results/quick"))   # doctest: +SKIP
    """
    return _figure(report, si_panel, percent=percent,
                   legend_title=f"sets at SI = {', '.join(f'{t:g}' for t in THRESHOLDS)}")


def figure_files(report: dict) -> tuple[str, str]:
    """The files of the report's two figures: the output against each parameter, named by
    the output (`outputs.value_figure`: rms.png for the trucks' RMS), and the SI per step,
    si.png for the store's default output and si-OUTPUT.png for another."""
    return value_figure(report), report_file(SI_PNG, report)


def figures(report: dict, directory, *, dpi: float = figures_.DPI,
            style: str | None = None) -> list[Path]:
    """Write the two figures (`figure_files`) into `directory` (atomically), at `dpi`, in
    `style`."""
    paths = []
    with figures_.styled(style):
        for name, make in zip(figure_files(report), (rms_figure, si_figure)):
            paths.append(Path(directory) / name)
            save_figure(make(report), paths[-1], dpi=dpi, close=False)
    return paths
