"""`python -m compare explore`: both trucks on a local page, with a slider for every parameter.

    python -m compare explore [--port N] [--show]

serves a page on http://127.0.0.1:N/ (Panel, the optional extra `explore`: ``pip install
-e .[explore]``). Sliders set the 20 vehicle parameters, the road (amplitude, wavelength)
and the speed; after each change both models run a 10 s record (`RECORD`) and the page
shows their body accelerations x_m'' overlaid, their difference, and the agreement: the
relative difference of the RMS, against the MBS's own error estimate. The analytic model
runs with exact kinematics by default, so the difference is the numerics only; switch it
to small-angle to see the modelling difference (about phi_max**2 / 2) appear.

One process serves every browser tab, one run at a time (the Exudyn system is the process's
one, re-parameterised in place). The exponent sliders stop at 0.8: below about 0.6 the
force laws' slope at zero needs the models' stiff paths (seconds to minutes a run).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from firetruck_core import OutputGrid, nominal
from firetruck_core.parameters import SPEC_BY_NAME, VEHICLE_NAMES

from compare import api

RECORD = OutputGrid(t_end=10.0, dt=0.01)  # what every update simulates
ROAD = ("v", "lambda", "A")  # shown first: what a driver changes
EXPONENT_RANGE = (0.8, 3.0)  # the exponent sliders (see the module docstring)
SCALE_RANGE = (0.3, 2.0)  # other sliders: this x nominal
SPEED_RANGE = (5.0, 150.0)  # km/h
WAVELENGTH_RANGE = (1.0, 60.0)  # m
AMPLITUDE_RANGE = (0.001, 0.06)  # m
SLIDER_STEPS = 200  # steps across each slider


def slider_range(name: str) -> tuple[float, float, float]:
    """(start, end, step) of the slider of parameter `name`."""
    value = nominal()[name]
    kind = SPEC_BY_NAME[name].kind
    if name == "v":
        low, high = SPEED_RANGE
    elif name == "lambda":
        low, high = WAVELENGTH_RANGE
    elif name == "A":
        low, high = AMPLITUDE_RANGE
    elif kind == "exponent":
        low, high = EXPONENT_RANGE
    else:
        low, high = SCALE_RANGE[0] * value, SCALE_RANGE[1] * value
    step = float(f"{(high - low) / SLIDER_STEPS:.1g}")
    return low, high, step


@dataclass
class Update:
    """One update of the page: both models at one point."""

    time: np.ndarray | None
    analytic: np.ndarray | None  # x_m'' (m/s^2)
    mbs: np.ndarray | None
    rms: dict  # model -> RMS of x_m'' (None: failed)
    agreement: float | None  # |RMS_mbs - RMS_analytic| / RMS_analytic
    series: float | None  # max |x_m''_mbs - x_m''_analytic| (m/s^2)
    estimate: float | None  # the MBS's own relative error estimate of its RMS
    phi_max: float | None  # rad, largest pitch of the analytic run
    walls: dict  # model -> wall time of its run (s)
    reasons: dict  # model -> why it failed ("" when ok)

    def summary(self) -> str:
        """The agreement line the page shows (markdown)."""
        if self.agreement is None:
            why = "; ".join(f"{m}: {r}" for m, r in self.reasons.items() if r)
            return f"**agreement: -** ({why or 'no road: A = 0'})"
        estimate = ("" if self.estimate is None
                    else f"; the MBS's own error estimate {self.estimate:.1e}")
        return (f"**agreement: {self.agreement:.2e}** (relative RMS difference; x_m'' "
                f"series at most {self.series:.1e} m/s²{estimate})")

    def details(self) -> str:
        """RMS values, pitch, run times (markdown)."""
        rms = ", ".join(f"{m} {v:.6g} m/s²" if v is not None else f"{m} failed"
                        for m, v in self.rms.items())
        walls = ", ".join(f"{m} {w:.2f} s" for m, w in self.walls.items())
        pitch = ("" if self.phi_max is None else
                 f"; pitch up to {self.phi_max:.3g} rad (phi²/2 = {self.phi_max ** 2 / 2:.1e})")
        return f"RMS of x_m'': {rms}{pitch}. Run times ({RECORD.t_end:g} s record): {walls}."


def compute(values: dict | None = None, kinematics: str = "exact",
            gravity: bool = False) -> Update:
    """Both models at `values` (changes over nominal) on the 10 s record.

    Parameters
    ----------
    values : dict, optional
        Parameter name -> value (v in km/h); missing ones nominal.
    kinematics : {"exact", "small-angle"}
        Of the analytic model (the MBS is exact).
    gravity : bool
        Both models with gravity and static pre-load.

    Returns
    -------
    Update
    """
    runs, walls = {}, {}
    for model, options in (("analytic", {"kinematics": kinematics}), ("mbs", {})):
        start = time.perf_counter()
        runs[model] = api.simulate(model, values or {}, grid=RECORD, gravity=gravity, **options)
        walls[model] = time.perf_counter() - start
    a, m = runs["analytic"], runs["mbs"]
    rms = {k: (r.rms if r.ok else None) for k, r in runs.items()}
    reasons = {k: ("" if r.ok else r.reason) for k, r in runs.items()}
    both = a.ok and m.ok
    agreement = series = None
    if both and a.rms > 0:
        agreement = abs(m.rms - a.rms) / a.rms
        series = float(np.max(np.abs(m.body_acceleration - a.body_acceleration)))
    estimate = m.solver.get("accuracy", {}).get("rms_estimate_rel") if m.ok else None
    return Update(time=a.time if a.ok else (m.time if m.ok else None),
                  analytic=a.body_acceleration if a.ok else None,
                  mbs=m.body_acceleration if m.ok else None, rms=rms, agreement=agreement,
                  series=series, estimate=estimate,
                  phi_max=float(np.max(np.abs(a.state("phi")))) if a.ok else None,
                  walls=walls, reasons=reasons)


def _nan_series(update: Update, which: str) -> np.ndarray:
    n = RECORD.n_samples
    values = getattr(update, which)
    return np.full(n, math.nan) if values is None else values


def _sliders(p):
    """A slider per road and vehicle parameter, at its value in `p`."""
    import panel as pn

    sliders = {}
    for name in ROAD + VEHICLE_NAMES:
        spec = SPEC_BY_NAME[name]
        start, end, step = slider_range(name)
        sliders[name] = pn.widgets.FloatSlider(
            name=f"{name} [{spec.unit}]", start=start, end=end, step=step, value=p[name],
            format="0[.][000]", sizing_mode="stretch_width",
            css_classes=[f"slider-{name}"])
    return sliders


def _plots(t):
    """The series' data source, the response figure (both models) and their difference."""
    from bokeh.models import ColumnDataSource
    from bokeh.plotting import figure

    source = ColumnDataSource(data={"t": t, "analytic": np.zeros_like(t),
                                    "mbs": np.zeros_like(t), "difference": np.zeros_like(t)},
                              name="series")
    response = figure(height=300, sizing_mode="stretch_width", x_axis_label="t [s]",
                      y_axis_label="x_m'' [m/s²]", title="body acceleration x_m''",
                      name="response")
    response.line("t", "analytic", source=source, color="#1f77b4", line_width=2,
                  legend_label="analytic ODE")
    response.line("t", "mbs", source=source, color="#d62728", line_width=1.5,
                  line_dash="dashed", legend_label="Exudyn MBS")
    response.legend.location = "top_right"
    difference = figure(height=220, sizing_mode="stretch_width", x_axis_label="t [s]",
                        y_axis_label="MBS - ODE [m/s²]",
                        title="their difference, x_m''(MBS) - x_m''(ODE)", name="difference",
                        x_range=response.x_range)
    difference.line("t", "difference", source=source, color="#2ca02c", line_width=1)
    return source, response, difference


def app():
    """The page: sliders, the two plots, the agreement (a Panel layout, one per session)."""
    import panel as pn

    p = nominal()
    sliders = _sliders(p)
    kinematics = pn.widgets.RadioButtonGroup(name="kinematics of the ODE",
                                             options=["exact", "small-angle"], value="exact")
    gravity = pn.widgets.Checkbox(name="gravity (static pre-load)", value=False)
    reset = pn.widgets.Button(name="nominal", button_type="default")
    t = RECORD.times()
    source, response, difference = _plots(t)
    agreement = pn.pane.Markdown("", css_classes=["agreement"], name="agreement")
    details = pn.pane.Markdown("", css_classes=["details"])

    def refresh(*_):
        values = {n: s.value for n, s in sliders.items()}
        u = compute(values, kinematics.value, gravity.value)
        a, m = _nan_series(u, "analytic"), _nan_series(u, "mbs")
        source.data = {"t": t, "analytic": a, "mbs": m, "difference": m - a}
        agreement.object = u.summary()
        details.object = u.details()

    def to_nominal(_):
        for name, s in sliders.items():
            s.value = p[name]

    for s in sliders.values():
        s.param.watch(refresh, "value_throttled")
    kinematics.param.watch(refresh, "value")
    gravity.param.watch(refresh, "value")
    reset.on_click(lambda event: (to_nominal(event), refresh()))
    refresh()

    intro = pn.pane.Markdown(
        "### One truck, two models\nEvery change runs the hand-written ODE and the Exudyn "
        f"multibody model over {RECORD.t_end:g} s. With exact kinematics the two differ by "
        "their solvers' errors only; small-angle adds the modelling difference.")
    controls = pn.Column(
        intro, kinematics, gravity, reset, "#### road and speed",
        *(sliders[n] for n in ROAD),
        pn.Accordion(("vehicle parameters", pn.Column(*(sliders[n] for n in VEHICLE_NAMES))),
                     active=[]),
        width=360)
    return pn.Row(controls, pn.Column(agreement, pn.pane.Bokeh(response),
                                      pn.pane.Bokeh(difference), details,
                                      sizing_mode="stretch_width"),
                  sizing_mode="stretch_width")


def serve(port: int = 5006, show: bool = False, address: str = "127.0.0.1") -> None:
    """Serve the page on http://ADDRESS:PORT/ until interrupted (blocks).

    Both models are run once first (numba's machine code, the Exudyn system), so that the
    first change on the page takes what every later one takes.
    """
    try:
        import panel as pn
    except ImportError:
        raise RuntimeError("the explorer needs Panel: pip install -e .[explore] "
                           "(or pip install panel)") from None
    start = time.perf_counter()
    compute()
    print(f"models ready in {time.perf_counter() - start:.1f} s", flush=True)
    server = pn.serve(app, port=port, address=address, show=show, start=False,
                      title="fire truck: ODE and MBS",
                      websocket_origin=[f"{address}:{port}", f"localhost:{port}"])
    print(f"serving on http://{address}:{port}/  (Ctrl-C stops)", flush=True)
    server.start()
    server.io_loop.start()
