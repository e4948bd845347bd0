"""`python -m compare explore`: both trucks on a local page, with a slider for every parameter.

    python -m compare explore [--port N] [--show]

The page (Panel): grouped sliders with plain names, the plotted output chosen
from a drop-down, a ghost of the nominal or the previous curve, the road's excitation
frequency beside the modes, a presentation size for a 1920 x 1080 projector, and every
value that reaches the server checked before it reaches the models (the page says why a
value was refused; the plot keeps the last accepted point)."""

from __future__ import annotations

import time

import numpy as np

from firetruck_core import nominal

from compare.studies.explore_runs import (  # noqa: F401 (the explorer's names, here too)
    GROUPS, OUTPUTS, RECORD, ROAD, Update, compute, label_of, refused,
    road_and_modes, series, slider_range)

GHOSTS = ("no ghost", "ghost: the nominal point", "ghost: the previous point")
SIZES = {  # plot heights (px) and fonts: the laptop, and a 1920 x 1080 projector
    False: {"response": 300, "difference": 220, "font": "10pt", "title": "11pt",
            "controls": 380, "text": "14px"},
    True: {"response": 520, "difference": 300, "font": "18pt", "title": "20pt",
           "controls": 520, "text": "22px"},
}
FIRST_OUTPUT = next(iter(OUTPUTS))


def _sliders(p):
    """A slider per road and vehicle parameter, at its value in `p`, named in words."""
    import panel as pn

    sliders = {}
    for _, names in GROUPS:
        for name in names:
            start, end, step = slider_range(name)
            sliders[name] = pn.widgets.FloatSlider(
                name=label_of(name), start=start, end=end, step=step, value=p[name],
                format="0[.][000]", sizing_mode="stretch_width",
                css_classes=[f"slider-{name}"])
    return sliders


def _plots(t):
    """The series' data source, the response figure (both models, the ghost) and the
    difference figure; returns them and the legend items (their labels change)."""
    from bokeh.models import ColumnDataSource, Legend, LegendItem
    from bokeh.plotting import figure

    zeros = np.zeros_like(t)
    source = ColumnDataSource(data={"t": t, "analytic": zeros, "mbs": zeros,
                                    "difference": zeros, "ghost": zeros * np.nan},
                              name="series")
    response = figure(height=300, sizing_mode="stretch_width", x_axis_label="time [s]",
                      y_axis_label=FIRST_OUTPUT, title=FIRST_OUTPUT, name="response")
    ghost = response.line("t", "ghost", source=source, color="#9e9e9e", line_width=4,
                          alpha=0.6, name="ghost")
    analytic = response.line("t", "analytic", source=source, color="#1f77b4", line_width=2)
    mbs = response.line("t", "mbs", source=source, color="#1f77b4", line_width=1.5,
                        line_dash="dashed")
    items = {"analytic": LegendItem(label="analytic ODE (exact kinematics)",
                                    renderers=[analytic]),
             "mbs": LegendItem(label="Exudyn MBS (exact kinematics)", renderers=[mbs]),
             "ghost": LegendItem(label="no ghost", renderers=[ghost])}
    response.add_layout(Legend(items=list(items.values()), name="legend"), "right")
    difference = figure(height=220, sizing_mode="stretch_width", x_axis_label="time [s]",
                        y_axis_label="MBS - ODE", title="their difference, MBS - ODE",
                        name="difference", x_range=response.x_range)
    difference.line("t", "difference", source=source, color="#17becf", line_width=1)
    return source, response, difference, items


def _resize(figures, panes, widgets, controls, presentation: bool) -> None:
    size = SIZES[presentation]
    response, difference = figures
    response.height, difference.height = size["response"], size["difference"]
    for fig in figures:
        fig.title.text_font_size = size["title"]
        for axis in (fig.xaxis[0], fig.yaxis[0]):
            axis.axis_label_text_font_size = axis.major_label_text_font_size = size["font"]
    response.legend[0].label_text_font_size = size["font"]
    for pane in panes:
        pane.styles = {"font-size": size["text"]}
    widget_css = [f":host {{ font-size: {size['text']}; --bokeh-font-size: {size['text']}; }}"]
    for widget in widgets:
        widget.stylesheets = widget_css
    controls.width = size["controls"]


def app():
    """The page (a Panel layout, one per session)."""
    import panel as pn

    p = nominal()
    sliders = _sliders(p)
    kinematics = pn.widgets.RadioButtonGroup(name="kinematics of the ODE",
                                             options=["exact", "small-angle"], value="exact")
    gravity = pn.widgets.Checkbox(name="gravity (static pre-load)", value=False)
    output = pn.widgets.Select(name="plotted output", options=list(OUTPUTS),
                               value=FIRST_OUTPUT, css_classes=["output"])
    ghost = pn.widgets.Select(name="compare with", options=list(GHOSTS), value=GHOSTS[1],
                              css_classes=["ghost"])
    presentation = pn.widgets.Checkbox(name="presentation size (1920 x 1080 projector)",
                                       value=False, css_classes=["presentation"])
    reset = pn.widgets.Button(name="nominal", button_type="default")
    t = RECORD.times()
    source, response, difference, items = _plots(t)
    agreement = pn.pane.Markdown("", css_classes=["agreement"], name="agreement")
    message = pn.pane.Markdown("", css_classes=["message"])
    frequencies = pn.pane.Markdown("", css_classes=["frequencies"])
    details = pn.pane.Markdown("", css_classes=["details"])
    state = {"accepted": {n: s.value for n, s in sliders.items()}, "current": None,
             "nominal": None, "previous": None}

    def draw(*_):
        u = state["current"]
        if u is None:
            return
        a, m = (series(u, model, output.value) for model in ("analytic", "mbs"))
        which = {GHOSTS[1]: "nominal", GHOSTS[2]: "previous"}.get(ghost.value)
        other = state[which] if which else None
        g = series(other, "analytic", output.value) if other else np.full_like(t, np.nan)
        source.data = {"t": t, "analytic": a, "mbs": m, "difference": m - a, "ghost": g}
        response.title.text = response.yaxis[0].axis_label = output.value
        unit = output.value.rsplit("[", 1)[-1].rstrip("]")
        difference.yaxis[0].axis_label = f"MBS - ODE [{unit}]"
        items["analytic"].label = {"value": f"analytic ODE ({kinematics.value} kinematics)"}
        items["ghost"].label = {"value": f"{which} point (analytic)" if which else "no ghost"}

    def refresh(*_):
        values = {n: s.value for n, s in sliders.items()}
        problems = refused(values)
        if problems:  # the models never see it; the sliders go back to the last accepted
            message.object = ("**refused:** " + "; ".join(problems)
                              + ". The plot shows the last accepted point.")
            for name, value in state["accepted"].items():
                if sliders[name].value != value:
                    sliders[name].value = value
            return
        try:
            u = compute(values, kinematics.value, gravity.value)
        except ValueError as exc:  # a combination the models refuse (one line, no trace)
            message.object = f"**refused:** {exc}. The plot shows the last accepted point."
            return
        message.object = ""
        state["accepted"], state["previous"] = values, state["current"]
        state["current"] = u
        if state["nominal"] is None:
            state["nominal"] = u
        agreement.object = u.summary()
        details.object = u.details()
        frequencies.object = road_and_modes(values)
        draw()

    def to_nominal(_):
        for name, s in sliders.items():
            s.value = p[name]

    for s in sliders.values():
        s.param.watch(refresh, "value_throttled")
    for widget in (kinematics, gravity):
        widget.param.watch(refresh, "value")
    output.param.watch(draw, "value")
    ghost.param.watch(draw, "value")
    reset.on_click(lambda event: (to_nominal(event), refresh()))
    refresh()

    intro = pn.pane.Markdown(
        "### One truck, two models\nEvery change runs the hand-written ODE and the Exudyn "
        f"multibody model over {RECORD.t_end:g} s. With exact kinematics the two differ by "
        "their solvers' errors only; small-angle adds the modelling difference.")
    groups = pn.Accordion(*((title, pn.Column(*(sliders[n] for n in names)))
                            for title, names in GROUPS), active=[0], toggle=False)
    controls = pn.Column(intro, presentation, output, ghost, kinematics, gravity, reset, groups,
                         width=SIZES[False]["controls"])
    panes = (intro, agreement, message, frequencies, details)
    widgets = (*sliders.values(), presentation, output, ghost, kinematics, gravity, reset)
    presentation.param.watch(lambda event: _resize((response, difference), panes, widgets,
                                                   controls, event.new), "value")
    return pn.Row(controls, pn.Column(agreement, message, frequencies, pn.pane.Bokeh(response),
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
    server.start()
    stopped = _stop_on_signals(server.io_loop)  # Panel installs its own SIGINT handler
    print(f"serving on http://{address}:{port}/  (Ctrl-C stops)", flush=True)
    server.io_loop.start()
    if stopped:
        raise KeyboardInterrupt(stopped[0])  # the command exits 130, as documented


def _stop_on_signals(io_loop) -> list[str]:
    """Ctrl-C and SIGTERM stop the server's loop (the caller then raises KeyboardInterrupt);
    returns the list the signal's name is put in."""
    import signal

    stopped: list[str] = []

    def handler(signum, frame):
        stopped.append(signal.Signals(signum).name)
        io_loop.add_callback_from_signal(io_loop.stop)

    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            signal.signal(sig, handler)
    return stopped
