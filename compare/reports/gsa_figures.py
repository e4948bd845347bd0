"""The global report's figures, on the caller's Axes: the indices (the mu*-sigma plane of
Morris, bars of the others), their convergence over growing subsets, Sobol's S2 heatmap."""

from __future__ import annotations

import math

from compare.analysis import gsa, methods
from compare.reports import figures as figures_

MARKERS = ("o", "s", "^", "D")
PAWN_NOISE = 1.36  # the two-sample KS distance at 95 % is about 1.36 / sqrt(n) for n per slice
METHOD_NAME = methods.METHOD_NAMES


def design_title(record: dict) -> str:
    """A figure's title: the method, its size and seed."""
    size = (f"r = {record['trajectories']}" if record["method"] == "morris"
            else f"N = {record['samples']}")
    return f"{METHOD_NAME[record['method']]} (SALib), {size}, seed {record['seed']}"


def _new_axes(figsize):
    figures_.configure()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)  # Agg, whatever pyplot's backend is
    return fig.subplots()


def _models(report: dict, model: str | None) -> dict:
    """The results to draw: all models', or `model`'s (KeyError naming the models)."""
    results = report["results"]
    if model is None:
        return results
    if model not in results:
        raise KeyError(f"model {model!r} is not in this study ({', '.join(results)})")
    return {model: results[model]}


def _factor_list(report: dict) -> list[str]:
    prov = report["provenance"]["design"]
    return list(report["groups"]) if report["groups"] else list(prov["params"])


def _unit_text(report: dict) -> str:
    unit = report.get("unit")
    return f" [{unit}]" if unit and unit != "1" else ""


def _place_labels(ax, points: list[tuple[float, float, str]], fontsize: float = 7) -> None:
    """Label each point near it without overlapping another label, a point or the axes'
    edge: the first free place on rings of growing distance around the point (a leader
    line from the farther ones); a label that fits nowhere goes beside its point."""
    fig = ax.figure
    fig.canvas.draw()  # limits and transforms as drawn
    to_px = ax.transData.transform
    frame = ax.get_window_extent()
    scale = fig.dpi / 72
    marks = [tuple(to_px((x, y))) for x, y, _ in points]
    directions = [(1, 0.6), (1, -1.4), (-1, 0.6), (-1, -1.4), (0.2, 1.6), (0.2, -2.4),
                  (1, 1.6), (-1, 1.6), (1, -2.4), (-1, -2.4)]
    rings = (4, 10, 18, 28, 40, 55, 75, 100)
    placed = []
    for (x, y, text), (px, py) in sorted(zip(points, marks), key=lambda t: (-t[1][1], t[1][0])):
        w, h = 0.62 * fontsize * len(text) * scale, fontsize * 1.25 * scale
        choice = None
        for r in rings:
            for ux, uy in directions:
                dx, dy = ux * r, uy * r * 0.7
                left = px + dx * scale - (w if ux < 0 else 0)
                bottom = py + dy * scale
                box = (left, bottom, left + w, bottom + h)
                inside = (box[0] >= frame.x0 + 2 and box[2] <= frame.x1 - 2
                          and box[1] >= frame.y0 + 2 and box[3] <= frame.y1 - 2)
                clash = any(not (box[2] < b[0] or box[0] > b[2] or box[3] < b[1]
                                 or box[1] > b[3]) for b in placed)
                covers = any(box[0] - 3 <= mx <= box[2] + 3 and box[1] - 3 <= my <= box[3] + 3
                             for mx, my in marks)
                if inside and not clash and not covers:
                    choice = (dx, dy, box, r)
                    break
            if choice:
                break
        if choice is None:
            choice = (4, 3, (px, py, px + w, py + h), 4)
        dx, dy, box, r = choice
        placed.append(box)
        ax.annotate(text, (x, y), fontsize=fontsize, xytext=(dx, dy),
                    textcoords="offset points", ha="right" if dx < 0 else "left",
                    va="bottom",
                    arrowprops=dict(arrowstyle="-", lw=0.4, color="grey",
                                    shrinkA=0, shrinkB=2) if r > 10 else None)


def _plot_morris(report: dict, ax, results: dict) -> None:
    factors = _factor_list(report)
    if any(not math.isfinite(r["indices"][p]["sigma"]) for r in results.values()
           if r["indices"] for p in factors):
        # SALib gives sigma of a group of one parameter only: mu* alone, as bars
        _plot_bars(report, ax, results, "morris")
        figures_.legend(ax, fontsize=8)
        return
    right, top, points = 0.0, 0.0, []
    for (m, r), marker in zip(results.items(), MARKERS):
        if r["indices"] is None:
            continue
        x = [r["indices"][p]["mu_star"] for p in factors]
        y = [r["indices"][p]["sigma"] for p in factors]
        xerr = [r["indices"][p]["mu_star_conf"] for p in factors]
        ax.errorbar(x, y, xerr=xerr, fmt=marker, ms=5, lw=0.8, capsize=2, label=m,
                    mfc="none" if marker != "o" else None)
        points += [(xi, yi, p) for p, xi, yi in zip(factors, x, y)
                   if math.isfinite(xi) and math.isfinite(yi)]
        right = max(right, max((a + b for a, b in zip(x, xerr)
                                if math.isfinite(a) and math.isfinite(b)), default=0.0))
        top = max(top, max((v for v in y if math.isfinite(v)), default=0.0))
    right, top = right * 1.08 or 1.0, top * 1.12 or 1.0
    for ratio, what in ((0.1, "near linear"), (0.5, "monotonic"), (1.0, "nonlinear or "
                                                                          "interacting")):
        end = min(right, top / ratio)  # where the line leaves the axes
        ax.plot([0, end], [0, ratio * end], ls=":", color="grey", lw=0.8)
        ax.annotate(f"σ/μ* = {ratio:g} ({what})", (end, ratio * end), fontsize=7,
                    color="grey", ha="right", va="top" if end == top / ratio else "bottom",
                    xytext=(-2, -2 if end == top / ratio else 2), textcoords="offset points")
    unit = _unit_text(report)
    ax.set_xlabel(f"μ*: mean |elementary effect| over the range{unit}, ± 95 %")
    ax.set_ylabel(f"σ: spread of the elementary effects{unit}")
    ax.set_xlim(0, right)
    ax.set_ylim(0, top)
    figures_.legend(ax, fontsize=8, loc="upper left")
    _place_labels(ax, points)


# Per method: the bars (index, hatch) of its index figure, and the axis label.
BARS = {"morris": ((("mu_star", ""),), "μ*: mean |elementary effect| over the range{unit}, ± "
                                        "95 % (SALib's σ: of single parameters only)"),
        "sobol": ((("S1", ""), ("ST", "//")), "Sobol' index (share of the variance), ± 95 %"),
        "fast": ((("S1", ""), ("ST", "//")), "eFAST index (share of the variance), ± 95 %"),
        "delta": ((("delta", ""), ("S1", "//")), "delta and S1, ± 95 %"),
        "pawn": ((("median", ""),), "PAWN: median KS distance, ± 95 %")}


def _plot_bars(report: dict, ax, results: dict, method: str | None = None) -> None:
    import numpy as np

    method, factors = method or report["method"], _factor_list(report)
    bars, label = BARS[method]
    label = label.format(unit=_unit_text(report))
    x = np.arange(len(factors))
    n_bars = max(1, sum(r["indices"] is not None for r in results.values())) * len(bars)
    width = 0.8 / n_bars
    k = 0
    for m, r in results.items():
        if r["indices"] is None:
            continue
        ind = r["indices"]
        for index, hatch in bars:
            conf = methods.METHODS[method].INTERVALS[index]
            value = [ind[p][index] if p in ind else float("nan") for p in factors]
            err = [ind[p][conf] if p in ind else float("nan") for p in factors]
            pos = x + (k - (n_bars - 1) / 2) * width
            ax.bar(pos, value, width, yerr=err, capsize=2, hatch=hatch, alpha=0.8,
                   label=f"{m} {index}" if len(results) > 1 or len(bars) > 1 else m)
            if method == "pawn":
                ax.vlines(pos, [ind[p]["minimum"] if p in ind else np.nan for p in factors],
                          [ind[p]["maximum"] if p in ind else np.nan for p in factors],
                          color="grey", lw=0.8, label="minimum to maximum over the slices"
                          if k == 0 else None)
            k += 1
    if method == "pawn":  # the KS distance of a slice against the whole, without effect
        record = report["provenance"]["design"]
        noise = PAWN_NOISE * math.sqrt(record["slices"] / record["samples"])
        ax.axhline(noise, ls="--", color="grey", lw=0.8,
                   label=f"without effect: up to {noise:.2f} (95 %)")
    ax.set_xticks(x, factors, rotation=60 if len(factors) > 6 else 0, fontsize=8)
    ax.set_ylabel(label)
    ax.axhline(0, color="black", lw=0.6)


def plot_indices(report: dict, ax=None, model: str | None = None):
    """The method's index figure on `ax` (a new Figure's if None), returned: the mu*-sigma
    plane (Morris, in the output's unit, each factor labelled beside its point), or bars of
    the indices with their 95 % intervals (Sobol', eFAST: S1 and ST; delta: delta and S1;
    PAWN: the median KS distance, its range over the slices as a line); every model's, or
    `model`'s."""
    method = report["method"]
    if ax is None:
        n = len(_factor_list(report)) * max(1, len(_models(report, model)))
        ax = _new_axes((7.5, 5.5) if method == "morris" else (max(6.0, 0.45 * n), 4.5))
    results = _models(report, model)
    if method == "morris":
        _plot_morris(report, ax, results)
    else:
        _plot_bars(report, ax, results)
        figures_.legend(ax, fontsize=8)
    ax.set_title(f"{design_title(report['provenance']['design'])}; output {report['output']}",
                 fontsize=9)
    return ax


def figure(report: dict):
    """The method's index figure (`plot_indices`, all models) as a matplotlib Figure."""
    return plot_indices(report).figure


def has_convergence(report: dict) -> bool:
    return any(r["convergence"] for r in report["results"].values())


def has_s2(report: dict) -> bool:
    return report["method"] == "sobol" and any(r.get("S2") for r in report["results"].values())


def plot_convergence(report: dict, ax=None, model: str | None = None,
                     index: str | None = None):
    """Each factor's `index` (default the method's main one) against the number of samples
    (trajectories, base samples) it was recomputed from, with its 95 % interval, on `ax` (a
    new Figure's if None), returned; `model` (default the first) whose runs."""
    method = report["method"]
    design = methods.METHODS[method]
    if not design.CONVERGENCE:
        raise ValueError(f"{METHOD_NAME[method]} has no convergence figure: each index needs "
                         "its parameter's whole search curve")
    index = index or (design.MAIN if design.MAIN in design.CONVERGENCE
                      else design.CONVERGENCE[0])
    if index not in design.CONVERGENCE:
        raise ValueError(f"index {index!r}: the convergence of {METHOD_NAME[method]} is of "
                         f"{', '.join(design.CONVERGENCE)}")
    model = model or report["provenance"]["plan"]["models"][0]
    result = _models(report, model)[model]
    if ax is None:
        ax = _new_axes((7.0, 4.5))
    conv = result["convergence"]
    if conv is None:
        ax.set_title(f"{model}: no indices", fontsize=9)
        return ax
    conf = design.INTERVALS[index]
    order = gsa.ranking(result["indices"], method)
    sizes = conv["sizes"]
    for i, f in enumerate(order):
        s = conv["indices"][f]
        shift = 1 + 0.03 * (i - (len(order) - 1) / 2)  # spread the factors' bars apart
        y = [float("nan") if v is None else v for v in s[index]]
        err = [0.0 if c is None else c for c in s[conf]]
        settled = conv["settled"][f][index]
        ax.errorbar([n * shift for n in sizes], y, yerr=err, marker="o", ms=3, lw=1,
                    capsize=2, label=f + (" (not settled)" if settled is False else ""),
                    ls="-" if settled is not False else "--")
    ax.set_xscale("log", base=2)
    ax.set_xticks(sizes, [str(n) for n in sizes])
    ax.set_xlabel(f"{conv['unit'].split(' (')[0]} the index is computed from (the first of "
                  "the runs made)")
    ax.set_ylabel(f"{index}{_unit_text(report) if method == 'morris' else ''}, ± 95 %")
    ax.axhline(0, color="black", lw=0.6)
    figures_.legend(ax, fontsize=7, ncol=2 if len(order) > 8 else 1)
    ax.set_title(f"Convergence of {index}: {model}; "
                 f"{design_title(report['provenance']['design'])}", fontsize=9)
    return ax


def convergence_figure(report: dict):
    """The convergence of the main index (`plot_convergence`) of the first model, as a
    Figure."""
    return plot_convergence(report).figure


def plot_s2(report: dict, ax=None, model: str | None = None):
    """Sobol's second-order indices S2 of every pair as a heatmap on `ax` (a new Figure's if
    None), returned; each cell gives S2, bold where it is beyond its 95 % interval from 0;
    the diagonal is empty. `model` (default the first)."""
    import numpy as np

    if report["method"] != "sobol":
        raise ValueError(f"second-order indices are Sobol's; this study is "
                         f"{METHOD_NAME[report['method']]}")
    model = model or report["provenance"]["plan"]["models"][0]
    result = _models(report, model)[model]
    factors = _factor_list(report)
    n = len(factors)
    if ax is None:
        side = max(4.0, 0.5 * n + 2)
        ax = _new_axes((side + 1, side))
    s2 = np.full((n, n), np.nan)
    clear = np.zeros((n, n), dtype=bool)
    for key, v in (result.get("S2") or {}).items():
        a, b = key.split(",")
        i, j = factors.index(a), factors.index(b)
        s2[i, j] = s2[j, i] = v["S2"]
        clear[i, j] = clear[j, i] = abs(v["S2"]) > v["S2_conf"]
    finite = np.abs(s2[np.isfinite(s2)])
    top = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    image = ax.imshow(s2, cmap="RdBu_r", vmin=-top, vmax=top)
    ax.figure.colorbar(image, ax=ax, label="S2 (share of the variance)", shrink=0.8)
    ax.set_xticks(range(n), factors, rotation=60 if n > 6 else 0, fontsize=8)
    ax.set_yticks(range(n), factors, fontsize=8)
    if n <= 12:
        for i in range(n):
            for j in range(n):
                if np.isfinite(s2[i, j]):
                    ax.text(j, i, f"{s2[i, j]:.2f}", ha="center", va="center", fontsize=7,
                            fontweight="bold" if clear[i, j] else "normal",
                            color="white" if abs(s2[i, j]) > 0.6 * top else "black")
    ax.set_title(f"Second-order S2 (bold: beyond its 95 % interval from 0): {model}",
                 fontsize=9)
    return ax


def s2_figure(report: dict):
    """The S2 heatmap (`plot_s2`) of the first model, as a Figure."""
    return plot_s2(report).figure
