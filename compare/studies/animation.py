"""The truck riding the road, as an animated GIF: the ODE and the MBS overlaid.

    python -m compare animate --out docs/truck.gif [--seconds S] [--fps N] [--exaggerate K]

Side view, driving to the right. The axles sit at +a (front) and -b (rear) of the body's
centre of mass, to scale; the wheel radius, the heights and the outline of the body are
an illustration (the model has no such dimensions). The motion is what the two models
computed, with every vertical displacement (heave, pitch, axles, road) multiplied by
the exaggeration factor, which the title states: the real motion is a few centimetres
on a truck about 7 m long. The analytic ODE is drawn filled, the Exudyn MBS as a dashed
outline on top; below, x_m'' of both against time, with the current time marked.

Rendered with matplotlib (Agg canvas, no pyplot: the caller's backend is left alone)
and written by Pillow, one shared palette for all frames.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from firetruck_core import OutputGrid, ParameterSet, Response
from firetruck_core.files import atomic_path, make_dir

from compare.api import parameters, simulate

WHEEL_RADIUS = 0.55  # m, illustration
COM_HEIGHT = 1.6  # m above the road at rest, illustration
# The superstructure's outline relative to its centre of mass (m): tank and body, then
# the cab over the front axle. Illustration, except that it spans both axles.
BODY_OUTLINE = np.array([(-3.0, -0.35), (2.5, -0.35), (2.5, -0.45), (4.2, -0.45),
                         (4.4, 0.55), (3.9, 0.95), (2.5, 0.95), (2.5, 1.25),
                         (-3.0, 1.25), (-3.0, -0.35)])
SPRING_TOP = -0.35  # m, where the suspensions meet the body, relative to the centre of mass
FPS_RANGE = (1, 50)
MAX_FRAMES = 2000  # a GIF is for looking at, not for data
ODE_STYLE = dict(color="tab:blue", lw=1.4)
MBS_STYLE = dict(color="tab:red", lw=1.4, ls="--")


class RunFailed(Exception):
    """A model's run ended `failed`: there is nothing to draw (the reason is the message)."""


def check_options(seconds: float, fps: int, exaggeration: float) -> None:
    """ValueError naming the option and its allowed range."""
    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0):
        raise ValueError(f"seconds = {seconds!r} must be finite and > 0")
    if not (isinstance(fps, int) and FPS_RANGE[0] <= fps <= FPS_RANGE[1]):
        raise ValueError(f"fps = {fps!r} must be a whole number from {FPS_RANGE[0]} "
                         f"to {FPS_RANGE[1]}")
    if seconds * fps > MAX_FRAMES:
        raise ValueError(f"seconds x fps = {seconds * fps:g} frames; at most {MAX_FRAMES}")
    if not (isinstance(exaggeration, (int, float)) and math.isfinite(exaggeration)
            and 1 <= exaggeration <= 100):
        raise ValueError(f"exaggeration = {exaggeration!r} must be in [1, 100]")


DPI_RANGE, SIZE_RANGE = (40, 300), (3.0, 20.0)  # dots per inch; inches of the width
SIZE = (6.4, 4.0)  # inches, width x height: the default GIF, 512 x 320 px at 80 dpi


def parse_size(text: str) -> tuple[float, float]:
    """"WxH" in inches -> (W, H); ValueError naming --size otherwise."""
    try:
        width, height = (float(v) for v in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"--size {text!r}: give WIDTHxHEIGHT in inches, e.g. 12.8x7.2") from None
    return width, height


def check_picture(dpi: float, size: tuple[float, float]) -> None:
    """ValueError naming --dpi or --size and the allowed range (the figure rules: no
    picture less than a third as tall as it is wide)."""
    if not (isinstance(dpi, (int, float)) and DPI_RANGE[0] <= dpi <= DPI_RANGE[1]):
        raise ValueError(f"dpi = {dpi!r} must be in [{DPI_RANGE[0]}, {DPI_RANGE[1]}]")
    width, height = size
    if not (SIZE_RANGE[0] <= width <= SIZE_RANGE[1] and SIZE_RANGE[0] / 3 <= height
            and width / 3 <= height <= width * 2):
        raise ValueError(f"size = {width:g}x{height:g} in: the width must be in "
                         f"[{SIZE_RANGE[0]:g}, {SIZE_RANGE[1]:g}] in and the height from a "
                         "third of it to twice it")


def run_both(params: ParameterSet, seconds: float, kinematics: str | None = None
             ) -> tuple[Response, Response]:
    """The analytic ODE (its default kinematics unless given) and the MBS over `seconds`."""
    grid = OutputGrid(t_end=math.ceil(seconds / 0.01) * 0.01)
    runs = (simulate("analytic", params, kinematics=kinematics, grid=grid),
            simulate("mbs", params, grid=grid))
    for r in runs:
        if not r.ok:
            raise RunFailed(f"the {r.model} run failed: {r.reason}")
    return runs


def _picture(r: Response, i: int, p: ParameterSet, k: float) -> dict[str, np.ndarray]:
    """Polylines (x, y) of the truck at sample i, vertical displacements times k.

    A body point (xi, eta) from the centre of mass is at rest at (xi, COM_HEIGHT + eta).
    Pitch phi > 0 lowers the front (the model's D_sf = x_m - x_f - a*phi), so in this
    picture, front to the right, the body turns by -phi.
    """
    x_m, phi, x_f, x_r = r.states[i, :4]
    c, s = math.cos(-phi), math.sin(-phi)

    def body(points):
        xi, eta = points[:, 0], points[:, 1]
        dy = x_m + xi * s + eta * (c - 1.0)  # true vertical displacement of a rigid point
        return np.column_stack([xi * c - eta * s, COM_HEIGHT + eta + k * dy])

    angle = np.linspace(0.0, 2.0 * math.pi, 33)
    circle = WHEEL_RADIUS * np.column_stack([np.cos(angle), np.sin(angle)])
    front = circle + (p.a, WHEEL_RADIUS + k * x_f)
    rear = circle + (-p.b, WHEEL_RADIUS + k * x_r)
    tops = body(np.array([(p.a, SPRING_TOP), (-p.b, SPRING_TOP)]))
    springs = [np.array([wheel_centre, top]) for wheel_centre, top in
               zip(((p.a, WHEEL_RADIUS + k * x_f), (-p.b, WHEEL_RADIUS + k * x_r)), tops)]
    return {"body": body(BODY_OUTLINE), "front wheel": front, "rear wheel": rear,
            "front spring": springs[0], "rear spring": springs[1]}


def _road(p: ParameterSet, t: float, xs: np.ndarray, k: float) -> np.ndarray:
    """Road height (times k) under picture position xs at time t: the front wheel (xs = a)
    is at s = v t, so the point at xs is s = v t + xs - a (the rear wheel s = v t - L)."""
    s = p.v_ms * t + xs - p.a
    return k * p.A * np.sin(2.0 * math.pi * s / p["lambda"])


def frames(ode: Response, mbs: Response, seconds: float, fps: int, exaggeration: float,
           dpi: float = 80, size: tuple[float, float] = SIZE):
    """The GIF's frames as RGB arrays, one every 1/fps s of simulated time (real time),
    `size` inches at `dpi` (fonts scale with the width)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    p, t = ode.params, ode.time
    samples = np.unique(np.rint(np.arange(0.0, seconds + 1e-9, 1.0 / fps)
                                / (t[1] - t[0])).astype(int))
    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    grow = size[0] / SIZE[0]  # fonts grow with the picture
    canvas = FigureCanvasAgg(fig)
    scene, trace = fig.subplots(2, 1, height_ratios=(2.6, 1.0))
    xs = np.linspace(-p.b - 3.6, p.a + 1.8, 200)
    scene.set_xlim(xs[0], xs[-1])
    top = COM_HEIGHT + BODY_OUTLINE[:, 1].max()
    scene.set_ylim(-0.6 - exaggeration * p.A, top + 0.4 + exaggeration * 0.06)
    scene.set_aspect("equal")
    scene.set_xlabel("position from the centre of mass [m] (front axle at +a, rear at -b, "
                     "to scale)", fontsize=7 * grow)
    scene.tick_params(labelsize=6 * grow)
    scene.set_title(f"{p.name}: v = {p.v:g} km/h, A = {p.A:g} m, lambda = {p['lambda']:g} m"
                    f" | vertical motion x{exaggeration:g}", fontsize=8 * grow)
    road, = scene.plot([], [], color="0.3", lw=1.5)
    kinematics = f"ODE ({ode.kinematics})"
    shapes = {}
    for r, style, label in ((ode, ODE_STYLE, kinematics), (mbs, MBS_STYLE, "MBS (Exudyn)")):
        shapes[r.model] = {name: scene.plot([], [], **style, label=label if
                                            name == "body" else None)[0]
                           for name in ("body", "front wheel", "rear wheel",
                                        "front spring", "rear spring")}
    body_fill = scene.fill([], [], color="tab:blue", alpha=0.15)[0]
    scene.legend(fontsize=7 * grow, loc="upper left", ncols=2)
    clock = scene.text(0.99, 0.03, "", transform=scene.transAxes, ha="right", va="bottom",
                       fontsize=7 * grow, family="monospace")

    shown = t <= seconds + 1e-9
    trace.plot(t[shown], ode.body_acceleration[shown], **{**ODE_STYLE, "lw": 1.0},
               label=kinematics)
    trace.plot(t[shown], mbs.body_acceleration[shown], **{**MBS_STYLE, "lw": 1.0},
               label="MBS")
    trace.set_xlabel("time [s]", fontsize=7 * grow)
    trace.set_ylabel("body acceleration [m/s²]", fontsize=7 * grow)
    trace.tick_params(labelsize=6 * grow)
    cursor = trace.axvline(0.0, color="0.3", lw=0.8)

    for i in samples:
        road.set_data(xs, _road(p, t[i], xs, exaggeration))
        for r in (ode, mbs):
            for name, xy in _picture(r, i, p, exaggeration).items():
                shapes[r.model][name].set_data(xy[:, 0], xy[:, 1])
        body_fill.set_xy(_picture(ode, i, p, exaggeration)["body"])
        cursor.set_xdata([t[i], t[i]])
        clock.set_text(f"t = {t[i]:5.2f} s   |x_m'' MBS - ODE| = "
                       f"{abs(mbs.body_acceleration[i] - ode.body_acceleration[i]):.1e} m/s²")
        canvas.draw()
        yield np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def write_gif(images, out: Path, fps: int) -> None:
    """Frames to a looping GIF with one palette (taken from the first frame)."""
    from PIL import Image

    images = iter(images)
    first = Image.fromarray(next(images)).quantize(colors=48, method=Image.Quantize.MEDIANCUT)
    rest = [Image.fromarray(a).quantize(palette=first, dither=Image.Dither.NONE)
            for a in images]
    make_dir(out.parent)
    with atomic_path(out) as tmp:  # a failed write never leaves half a GIF
        first.save(tmp, format="GIF", save_all=True, append_images=rest,
                   duration=round(1000 / fps), loop=0, optimize=True)


def animate(out: str | Path, params: ParameterSet | dict | None = None, *,
            seconds: float = 8.0, fps: int = 12, exaggeration: float = 10.0,
            kinematics: str | None = None, dpi: float = 80,
            size: tuple[float, float] = SIZE) -> Path:
    """Simulate both models over `seconds` and write the GIF to `out`; returns its path.

    `size` (width, height in inches) at `dpi`: 80 dpi and 6.4 x 4 in by default, e.g.
    dpi=150, size=(12.8, 7.2) for a 1920 x 1080 projector. ValueError for bad options
    (before any run); RunFailed when a model's run fails.
    """
    check_options(seconds, fps, exaggeration)
    check_picture(dpi, size)
    params = parameters(params)
    ode, mbs = run_both(params, seconds, kinematics)
    out = Path(out)
    write_gif(frames(ode, mbs, seconds, fps, exaggeration, dpi, size), out, fps)
    return out
