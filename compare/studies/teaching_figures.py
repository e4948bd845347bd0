"""The teaching document's figures: both models' body acceleration overlaid, and their
difference, drawn by the project's figure rules (compare.reports.figures)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from compare.reports.figures import (COLOURS, MODEL_STYLES, legend_outside, plain_numbers,
                                     save)


def _figure(width: float, height: float, rows: int = 1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, 1, squeeze=False).ravel()


RUNS = (  # (run, label, model style): one quantity, so one colour; the models by line style
    ("analytic small-angle, tight", "analytic ODE, small-angle (the paper's)",
     "analytic small-angle"),
    ("analytic exact, tight", "analytic ODE, exact kinematics", "analytic exact"),
    ("mbs (checked: h and 2h)", "Exudyn MBS (exact kinematics)", "mbs"),
)


def figures(m: dict, folder: Path) -> list[str]:
    """acceleration.png and difference.png from the measured runs `m`, into `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    runs = m["runs"]
    exact = runs["analytic exact, tight"]["response"]
    t = exact.time

    fig, (full, zoom) = _figure(10, 5.6, rows=2)
    for ax, keep in ((full, t <= 50), (zoom, (t >= 20) & (t <= 23))):
        for run, text, model in RUNS:
            r = runs[run]["response"]
            ax.plot(t[keep], r.body_acceleration[keep], MODEL_STYLES[model], lw=1.4,
                    color=COLOURS["body acceleration"], label=text)
        ax.set_ylabel("body acceleration [m/s²]")
        plain_numbers(ax)
    full.set_title("body acceleration at nominal parameters (the curves lie on top of "
                   "each other)")
    zoom.set_title("zoom: 20-23 s")
    zoom.set_xlabel("time [s]")
    legend_outside(full)
    save(fig, folder / "acceleration.png")

    fig, (ax,) = _figure(10, 4.0)
    floor = 1e-12  # log axis: exact zeros (t = 0) drawn at the floor
    small = runs["analytic small-angle, tight"]["response"]
    mbs = runs["mbs (checked: h and 2h)"]["response"]
    ax.semilogy(t, np.maximum(np.abs(small.body_acceleration - exact.body_acceleration),
                              floor), color=COLOURS["kinematics"], lw=0.8,
                label="small-angle - exact\n(modelling: kinematics)")
    ax.semilogy(t, np.maximum(np.abs(mbs.body_acceleration - exact.body_acceleration), floor),
                color=COLOURS["numerics"], lw=0.8,
                label="MBS - analytic exact\n(numerics: RK44 step)")
    ax.set_ylim(1e-9, 1e-1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|difference of body\nacceleration| [m/s²]")
    ax.set_title("where the models differ")
    legend_outside(ax)
    save(fig, folder / "difference.png")
    return ["acceleration.png", "difference.png"]
