"""What the explorer computes (`python -m compare explore`, the page in compare/studies/explore.py).

    python -m compare explore [--port N] [--show]

serves a page on http://127.0.0.1:N/ (Panel, the optional extra `explore`: ``pip install
-e .[explore]``; the page is compare/studies/explore.py). Sliders, grouped (`GROUPS`)
and named in words, set the 20 vehicle parameters, the road (amplitude, wavelength) and the
speed; after each change both models run a 10 s record (`RECORD`) and the page shows the
output chosen in a drop-down (`OUTPUTS`) of both overlaid, a ghost of the nominal or the
previous point, their difference, the road's excitation frequency beside the modes, and
the agreement: the relative difference of the RMS, against the MBS's own error estimate.
A value outside its slider's range (sent over the websocket, not bounded by the slider) is
refused with a message before it reaches a model (`refused`). Ctrl-C exits 130. The analytic model
runs with exact kinematics by default, so the difference is the numerics only; switch it
to small-angle to see the modelling difference (about phi_max**2 / 2) appear.

One process serves every browser tab, one run at a time (the Exudyn system is the process's
one, re-parameterised in place). The exponent sliders stop at 0.8: below about 0.6 the
force laws' slope at zero needs the models' stiff paths (seconds to minutes a run).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from firetruck_core import OutputGrid, nominal
from firetruck_core.metrics import wk_weighted
from firetruck_core.parameters import SPEC_BY_NAME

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


GROUPS = (  # the slider groups, each with its parameters (plain names beside the symbols)
    ("road and speed", ROAD), ("masses", ("m", "J", "m_f", "m_r")),
    ("springs", ("k_fs", "k_rs")), ("dampers", ("c_fs", "c_rs")),
    ("tires", ("k_ft", "k_rt", "c_ft", "c_rt")), ("geometry", ("a", "b")),
    ("exponents", ("s_fs", "s_rs", "s_ft", "s_rt", "d_fs", "d_rs")))
OUTPUTS = {  # the plotted output: label -> the series of a Response
    "body acceleration x_m'' [m/s²]": lambda r: r.body_acceleration,
    "body pitch phi [rad]": lambda r: r.state("phi"),
    "body heave x_m [m]": lambda r: r.state("x_m"),
    "front suspension deflection D_sf [m]": lambda r: r.deflections().D_sf.to_numpy(),
    "rear suspension deflection D_sr [m]": lambda r: r.deflections().D_sr.to_numpy(),
    "front tire deflection D_tf [m]": lambda r: r.deflections().D_tf.to_numpy(),
    "rear tire deflection D_tr [m]": lambda r: r.deflections().D_tr.to_numpy(),
    "front tire force F_tf [N]": lambda r: r.forces().F_tf.to_numpy(),
    "rear tire force F_tr [N]": lambda r: r.forces().F_tr.to_numpy(),
    "Wk-weighted body acceleration (ISO 2631-1) [m/s²]":
        lambda r: wk_weighted(r.body_acceleration, RECORD.dt),
}


def label_of(name: str) -> str:
    """A slider's label: the plain name, the symbol and the unit."""
    spec = SPEC_BY_NAME[name]
    return f"{spec.meaning} ({name}) [{spec.unit}]"


def refused(values: dict) -> list[str]:
    """Why each value that cannot go to the models is refused (empty: all fine): not a
    number, or outside its slider's range. What a page sends over its websocket is not
    bounded by the slider it came from."""
    problems = []
    for name, value in values.items():
        if name not in SPEC_BY_NAME:
            problems.append(f"{name}: not a parameter")
            continue
        low, high, _ = slider_range(name)
        if not (isinstance(value, (int, float)) and math.isfinite(value)
                and low <= value <= high):
            problems.append(f"{name} = {value!r} is outside its slider's range "
                            f"[{low:g}, {high:g}]")
    return problems


def series(update: "Update", model: str, output: str) -> np.ndarray:
    """The plotted output of one model's run (NaN where it failed)."""
    r = update.responses.get(model)
    if r is None or not r.ok:
        return np.full(RECORD.n_samples, math.nan)
    return np.asarray(OUTPUTS[output](r), dtype=float)


def road_and_modes(values: dict) -> str:
    """The excitation frequency v / lambda beside the modes (analytic, linearised under
    gravity at this point), markdown."""
    p = nominal().replace(values)
    f_road = p.v_ms / p["lambda"]
    try:
        m = api.modes("analytic", p, gravity=True)["analytic"]
        modes = ", ".join(f"{n} {f:.2f} Hz" for n, f in zip(m["names"], m["frequencies_hz"]))
    except ValueError as exc:
        modes = f"not available here ({exc})"
    return (f"road excitation f = v / lambda = **{f_road:.2f} Hz**; modes (linearised "
            f"under gravity): {modes}")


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
    responses: dict = field(default_factory=dict)  # model -> Response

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
        declared = "; ".join(
            f"{m}: " + ", ".join(f"{k} {v:.4g}" for k, v in (r.metrics or {}).items())
            for m, r in self.responses.items() if r.ok)
        outputs = f" The outputs the models declare: {declared}." if declared else ""
        return (f"RMS of x_m'': {rms}{pitch}. Run times ({RECORD.t_end:g} s record): "
                f"{walls}.{outputs}")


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
                  walls=walls, reasons=reasons, responses=runs)
