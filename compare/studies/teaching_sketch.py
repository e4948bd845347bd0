"""Free-body sketches of the quarter car and of the truck, drawn by code (matplotlib).

Side view, driving to the right as docs/truck.gif draws it: the truck's front axle on the
right at a ahead of the centre of mass, the rear on the left at b behind it. Heights are
measured up; a force in a spring-damper is positive in tension; phi > 0 is nose down
(D_sf = x_m - x_f - a phi). Written to docs/teaching/free-body-*.png by the teaching command
and shown in docs/model.md and the notebook.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from compare.reports.figures import save

INK, MASS, ROAD = "0.15", "#cfe2f3", "0.45"


def _spring_damper(ax, x, y0, y1, label, width=0.16, damper=True):
    """A spring (zigzag, left) and a damper (pot, right) side by side from y0 up to y1
    (the spring alone: damper=False)."""
    ax.plot([x, x], [y0, y0 + 0.06], color=INK, lw=1.2)
    ax.plot([x, x], [y1 - 0.06, y1], color=INK, lw=1.2)
    ax.plot([x - width, x + width], [y0 + 0.06] * 2, color=INK, lw=1.2)
    ax.plot([x - width, x + width], [y1 - 0.06] * 2, color=INK, lw=1.2)
    zig = np.linspace(y0 + 0.06, y1 - 0.06, 12)
    ax.plot(x - width + 0.06 * (np.arange(12) % 2 * 2 - 1) * (np.arange(12) % 11 > 0),
            zig, color=INK, lw=1.2)
    mid = (y0 + y1) / 2
    ax.text(x + width + 0.14, mid, label, va="center", fontsize=10)
    if not damper:
        ax.plot([x - width, x - width], [y0 + 0.06, y1 - 0.06], alpha=0)
        return
    ax.plot([x + width] * 2, [y0 + 0.06, mid - 0.05], color=INK, lw=1.2)
    ax.plot([x + width - 0.07, x + width - 0.07, x + width + 0.07, x + width + 0.07],
            [mid + 0.06, mid - 0.08, mid - 0.08, mid + 0.06], color=INK, lw=1.2)
    ax.plot([x + width - 0.05, x + width + 0.05], [mid - 0.02] * 2, color=INK, lw=2)
    ax.plot([x + width] * 2, [mid - 0.02, y1 - 0.06], color=INK, lw=1.2)


def _mass(ax, x, y, w, h, text):
    ax.add_patch(_rect((x - w / 2, y - h / 2), w, h))
    ax.text(x, y, text, ha="center", va="center", fontsize=11)


def _rect(xy, w, h):
    from matplotlib.patches import Rectangle

    return Rectangle(xy, w, h, facecolor=MASS, edgecolor=INK, lw=1.4)


def _up_arrow(ax, x, y, text):
    """A coordinate: an arrow up from its datum, named."""
    ax.annotate("", xy=(x, y + 0.3), xytext=(x, y),
                arrowprops=dict(arrowstyle="-|>", color="tab:red", lw=1.4))
    ax.text(x + 0.05, y + 0.2, text, color="tab:red", fontsize=11)


def _road(ax, x0, x1, label):
    xs = np.linspace(x0, x1, 200)
    ax.plot(xs, 0.04 * np.sin(2 * np.pi * xs / 1.6), color=ROAD, lw=2)
    ax.text(x1, -0.1, label, ha="right", va="top", fontsize=10, color=ROAD)


def quarter_car(ax=None):
    """The quarter car: m_s on a power-law spring-damper (k_s, s, c_s, d) on m_u on a tire
    k_t on the road z(t); coordinates z_s, z_u up; F_s, F_t positive in tension.

    Parameters
    ----------
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes

    Example
    -------
    >>> ax = quarter_car()   # doctest: +SKIP
    """
    ax = _axes(ax, (5.5, 6.0))
    _road(ax, -1.0, 1.0, "road z(t) = A sin(omega t)")
    _spring_damper(ax, 0.0, 0.03, 0.85, "tire k_t (a spring only)\n(F_t, tension > 0)",
                   damper=False)
    _mass(ax, 0.0, 1.0, 0.9, 0.3, "m_u (wheel)")
    _spring_damper(ax, 0.0, 1.15, 2.05, "k_s |D|^s, c_s |D'|^d\n(F_s, tension > 0)")
    _mass(ax, 0.0, 2.3, 1.2, 0.5, "m_s (quarter body)")
    _up_arrow(ax, -0.85, 2.15, "z_s")
    _up_arrow(ax, -0.75, 0.85, "z_u")
    ax.text(0.0, 2.75, "m_s z_s'' = -F_s      m_u z_u'' = F_s - F_t\nD = z_s - z_u",
            ha="center", fontsize=10)
    ax.set_xlim(-1.2, 1.9)
    ax.set_ylim(-0.3, 3.05)
    ax.set_title("the quarter car (no gravity; heights from the unloaded position)")
    return ax


def truck(ax=None, a: float = 3.486, b: float = 0.613):
    """The half truck: body m, J (x_m, phi at the centre of mass), axles m_f at a ahead
    and m_r at b behind, suspensions and tires, road inputs u_f(t), u_r(t) = u_f(t - L/v).

    Parameters
    ----------
    ax : matplotlib.axes.Axes, optional
    a, b : float
        The centre of mass to the front and to the rear axle [m] (drawn to scale).

    Returns
    -------
    matplotlib.axes.Axes

    Example
    -------
    >>> ax = truck()   # doctest: +SKIP
    """
    ax = _axes(ax, (10.0, 5.6))
    xf, xr = a, -b
    _road(ax, xr - 1.5, xf + 1.5, "")
    ax.text(xr - 1.5, -0.12, "road: u_r(t) = u_f(t - L/v)", va="top", fontsize=10, color=ROAD)
    for x, axle, road, susp, tire in ((xf, "m_f", "u_f", "k_fs, s_fs, c_fs, d_fs", "k_ft, s_ft, c_ft"),
                                      (xr, "m_r", "u_r", "k_rs, s_rs, c_rs, d_rs", "k_rt, s_rt, c_rt")):
        _spring_damper(ax, x, 0.03, 0.85, ("F_tf: " if axle == "m_f" else "F_tr: ") + tire)
        _mass(ax, x, 1.0, 0.8, 0.3, axle)
        _spring_damper(ax, x, 1.15, 2.0, ("F_sf: " if axle == "m_f" else "F_sr: ") + susp)
        _up_arrow(ax, x - 0.8, 0.85, "x_f" if axle == "m_f" else "x_r")
        ax.text(x, -0.22, road, ha="center", va="top", fontsize=10, color="tab:red")
    ax.add_patch(_rect((xr - 1.3, 2.0), xf - xr + 2.3, 0.55))
    ax.text(0.3 * xf, 2.28, "m, J (superstructure)", ha="center", va="center", fontsize=11)
    ax.plot(0, 2.28, "o", color=INK, ms=6)
    _up_arrow(ax, 0.0, 2.55, "x_m")
    # phi > 0 nose down: a clockwise arrow in this picture (front on the right)
    from matplotlib.patches import FancyArrowPatch

    ax.add_patch(FancyArrowPatch((-0.55, 2.95), (0.55, 2.95), connectionstyle="arc3,rad=-0.4",
                                 arrowstyle="-|>", mutation_scale=14, color="tab:red", lw=1.4))
    ax.text(0.65, 3.05, "phi > 0: nose down\n(front point moves by x_m - a phi)",
            color="tab:red", fontsize=10, va="bottom")
    for x0, x1, text in ((0, xf, "a"), (xr, 0, "b")):
        ax.annotate("", xy=(x1, -0.45), xytext=(x0, -0.45),
                    arrowprops=dict(arrowstyle="<->", color=INK, lw=1))
        ax.text((x0 + x1) / 2, -0.5, text, ha="center", va="top", fontsize=11)
    ax.plot([0, 0], [-0.55, -0.1], color=INK, lw=0.6, ls=":")
    ax.text(xf + 1.4, 1.0, "driving\ndirection  ->", fontsize=10, ha="center")
    ax.set_xlim(xr - 1.8, xf + 2.2)
    ax.set_ylim(-0.8, 3.8)
    ax.set_title("the half truck: forces in the spring-dampers positive in tension, "
                 "heights up")
    return ax


def _axes(ax, size):
    if ax is not None:
        return ax
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.axis("off")
    return ax


def write(folder: Path, params=None) -> list[Path]:
    """Both sketches as PNGs in `folder` (the truck's a and b from `params`, else nominal).

    Returns
    -------
    list of Path
    """
    from firetruck_core import nominal

    p = params or nominal()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, ax in (("free-body-quarter-car.png", quarter_car()),
                     ("free-body-truck.png", truck(a=p.a, b=p.b))):
        out.append(save(ax.figure, folder / name))
    return out
