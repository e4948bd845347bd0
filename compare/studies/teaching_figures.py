"""The teaching document's figures: both models' x_m'' overlaid, and their difference."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from firetruck_core.files import save_figure

DPI = 90

def _figure(width: float, height: float, rows: int = 1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, 1, squeeze=False).ravel()


def figures(m: dict, folder: Path) -> list[str]:
    folder.mkdir(parents=True, exist_ok=True)
    runs = m["runs"]
    small = runs["analytic small-angle, tight"]["response"]
    exact = runs["analytic exact, tight"]["response"]
    mbs = runs["mbs (checked: h and 2h)"]["response"]
    t = exact.time

    fig, (full, zoom) = _figure(7.5, 4.6, rows=2)
    for ax, keep in ((full, t <= 50), (zoom, (t >= 20) & (t <= 23))):
        ax.plot(t[keep], small.body_acceleration[keep], "-", color="tab:blue", lw=1.0,
                label="analytic ODE, small-angle (the paper's)")
        ax.plot(t[keep], exact.body_acceleration[keep], "-", color="tab:green", lw=1.0,
                label="analytic ODE, exact kinematics")
        ax.plot(t[keep], mbs.body_acceleration[keep], "--", color="tab:red", lw=1.0,
                label="Exudyn MBS")
        ax.set_ylabel("x_m'' [m/s²]", fontsize=8)
        ax.tick_params(labelsize=7)
    full.set_title("body acceleration at nominal parameters (the curves lie on top of "
                   "each other)", fontsize=9)
    zoom.set_title("zoom: 20-23 s", fontsize=9)
    zoom.set_xlabel("t [s]", fontsize=8)
    full.legend(fontsize=7, loc="upper right")
    save_figure(fig, folder / "acceleration.png", dpi=DPI)

    fig, (ax,) = _figure(7.5, 3.0)
    floor = 1e-12  # log axis: exact zeros (t = 0) drawn at the floor
    ax.semilogy(t, np.maximum(np.abs(small.body_acceleration - exact.body_acceleration),
                              floor), color="tab:blue", lw=0.6,
                label="small-angle - exact (modelling: kinematics)")
    ax.semilogy(t, np.maximum(np.abs(mbs.body_acceleration - exact.body_acceleration), floor),
                color="tab:red", lw=0.6, label="MBS - analytic exact (numerics: RK44 step)")
    ax.set_ylim(1e-9, 1e-1)
    ax.set_xlabel("t [s]", fontsize=8)
    ax.set_ylabel("|difference of x_m''| [m/s²]", fontsize=8)
    ax.set_title("where the models differ", fontsize=9)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7, loc="upper right")
    save_figure(fig, folder / "difference.png", dpi=DPI)
    return ["acceleration.png", "difference.png"]
