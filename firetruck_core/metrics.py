"""What is measured on a response: the spec's RMS, the ISO 2631-1 ride-comfort metrics, and
the suspension designer's road holding and rattle space.

- `rms`: the spec's RMS of the body acceleration x_m'' (section 5).
- `rms_wk`, `vdv_wk`: the Wk-weighted RMS and vibration dose value (ISO 2631-1,
  vertical, seated), `crest_wk` the crest factor of the weighted signal (its peak over
  its RMS), `peak` the largest |x_m''|.
- `tire_load_f`, `tire_load_r` (road holding): the RMS of the dynamic tire force over
  the static wheel load of that axle (`suspension_metrics`).
- `travel_f`, `travel_r` (rattle space): the largest |suspension deflection - static| (m).

Every metric has its unit in METRIC_UNITS, read from the one table of the trucks' outputs
(firetruck_core.outputs).

The Wk weighting is the standard's analog transfer function (band limiting 0.4-100 Hz,
acceleration-velocity transition at 12.5 Hz, upward step 2.37/3.35 Hz), applied to the
sampled record in the frequency domain: the record is zero-padded (so the filter's
memory does not wrap round), its FFT multiplied by Wk(j 2 pi f) at every bin, and
transformed back. So the magnitude and phase are the standard's exactly at every
frequency the 0.01 s grid resolves; above the grid's Nyquist frequency (50 Hz) the
record holds nothing to weight. The 100 Hz band limit is kept in the formula (it weighs
50 Hz by 0.97). The metrics are evaluated over the samples at t >= t_start; the filter
sees the whole record, as an instrument switched on at t = 0 would.
"""

from __future__ import annotations

import math

import numpy as np

from firetruck_core import outputs

from .statics import static_deflections, static_forces, static_wheel_loads

# Samples at t >= t_start - T_START_SLACK count as "from t_start on": grid times are
# multiples of dt computed in floating point.
T_START_SLACK = 1e-9
WK_PADDING_S = 20.0  # zero padding: the 0.4 Hz high-pass forgets its input within seconds

# What `metrics_of` gives (from x_m'' alone), what `suspension_metrics` gives (from the
# response's deflections and forces), and all of them: what every truck run records.
ACCELERATION_METRICS = ("rms", "rms_wk", "vdv_wk", "crest_wk", "peak")
SUSPENSION_METRICS = ("tire_load_f", "tire_load_r", "travel_f", "travel_r")
METRICS = ACCELERATION_METRICS + SUSPENSION_METRICS
# The unit of each metric (SI; "1": dimensionless).
METRIC_UNITS = {name: outputs.unit(name) for name in METRICS}  # firetruck_core.outputs' table
# ISO 2631-1 Annex C: likely reactions to the weighted RMS (m/s^2), public transport.
COMFORT_BANDS = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)


def rms(values: np.ndarray) -> float:
    """Root mean square, spec section 5: sqrt(sum(a_i**2) / n).

    Squares of values below about 1e-154 underflow (an RMS of exactly 0, then SI = inf)
    and above 1e154 overflow: outside (1e-150, 1e150) the values are scaled by max |a|
    first. Inside, the plain formula (results stay bit-identical to it).
    """
    a = np.asarray(values, dtype=float)
    scale = float(np.max(np.abs(a))) if a.size else 0.0
    if scale == 0.0 or not math.isfinite(scale) or 1e-150 < scale < 1e150:
        return float(np.sqrt(np.mean(np.square(a))))
    return scale * float(np.sqrt(np.mean(np.square(a / scale))))


def rms_of(time_s: np.ndarray, acceleration: np.ndarray, t_start: float = 0.0) -> float:
    """RMS of the samples at t >= t_start (all of them for t_start = 0)."""
    return rms(acceleration[time_s >= t_start - T_START_SLACK])


def wk(f) -> np.ndarray:
    """ISO 2631-1 frequency weighting Wk at frequencies f (Hz), complex."""
    s = 2j * math.pi * np.asarray(f, dtype=float)

    def w(hz):
        return 2.0 * math.pi * hz

    w1, w2, w3, w4, w5, w6 = w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35)
    q1 = q2 = 1.0 / math.sqrt(2.0)
    q4, q5, q6 = 0.63, 0.91, 0.91
    high_pass = s * s / (s * s + w1 * s / q1 + w1 * w1)
    low_pass = w2 * w2 / (s * s + w2 * s / q2 + w2 * w2)
    transition = (1.0 + s / w3) / (1.0 + s / (q4 * w4) + (s / w4) ** 2)
    upward_step = ((1.0 + s / (q5 * w5) + (s / w5) ** 2) / (1.0 + s / (q6 * w6) + (s / w6) ** 2)
                   * (w5 / w6) ** 2)
    return high_pass * low_pass * transition * upward_step


def wk_weighted(acceleration: np.ndarray, dt: float) -> np.ndarray:
    """The record weighted by Wk (same samples), by FFT of the zero-padded record."""
    n = acceleration.size
    n_fft = 1 << int(math.ceil(math.log2(n + WK_PADDING_S / dt)))
    spectrum = np.fft.rfft(acceleration, n_fft)
    f = np.fft.rfftfreq(n_fft, dt)
    return np.fft.irfft(spectrum * wk(f), n_fft)[:n]


def vdv(values: np.ndarray, dt: float) -> float:
    """Vibration dose value (integral of a**4 dt)**(1/4), m/s^1.75."""
    scale = float(np.max(np.abs(values))) if values.size else 0.0
    if scale == 0.0:
        return 0.0
    return scale * float(np.sum((values / scale) ** 4) * dt) ** 0.25


def metrics_of(time_s: np.ndarray, acceleration: np.ndarray, t_start: float = 0.0) -> dict:
    """The metrics of x_m'' (ACCELERATION_METRICS) over the samples at t >= t_start (a plain
    dict of floats)."""
    keep = time_s >= t_start - T_START_SLACK
    dt = float(time_s[1] - time_s[0])
    weighted = wk_weighted(acceleration, dt)[keep]
    rms_wk = rms(weighted)
    return {"rms": rms(acceleration[keep]), "rms_wk": rms_wk, "vdv_wk": vdv(weighted, dt),
            "crest_wk": float(np.max(np.abs(weighted)) / rms_wk) if rms_wk > 0 else 0.0,
            "peak": float(np.max(np.abs(acceleration[keep])))}


def suspension_metrics(response, t_start: float = 0.0) -> dict:
    """Road holding and rattle space of a run (SUSPENSION_METRICS) over the samples at
    t >= t_start, the samples of its RMS.

    - ``tire_load_f`` = RMS(F_tf - F_tf0) / W_f, ``tire_load_r`` the same at the rear
      (dimensionless). F_tf is the tire's spring-and-damper force of spec section 2,
      k_ft sgn(D_tf) |D_tf|**s_ft + c_ft D_tf' (N, + = tension: the wheel pulling on the
      road), and F_tf0 its value at rest: -W_f with gravity, 0 without (the springs are
      then measured from their unloaded length). So F_tf - F_tf0 is the dynamic tire
      force, + = the wheel unloaded by that much, - = pressed harder; a value of 1 means
      an RMS swing as large as the static load (a real tire would lift off at
      F_tf - F_tf0 = W_f; the model's tire carries tension too).
    - W_f = (m b / L + m_f) g, W_r = (m a / L + m_r) g: the static wheel loads
      (`firetruck_core.statics.static_wheel_loads`: the body's weight split by the lever
      rule, plus the axle's own), with g = 9.81 m/s² whether or not the run has the
      gravity option: the load the wheel carries at rest is the same physical quantity.
    - ``travel_f`` = max |D_sf - D_sf0|, ``travel_r`` = max |D_sr - D_sr0| (m), the
      suspension deflection from static (D_sf0 the static deflection with gravity, 0
      without) as the run's kinematics defines it: D_sf = x_m - x_f - a sin(phi) (exact)
      or - a phi (small-angle), D_sr = x_m - x_r + b sin(phi) (or + b phi).

    The deflections and forces are the response's own (`Response.deflections`,
    `Response.forces`: the spec's laws with the run's options, kinematics and road).

    Parameters
    ----------
    response : firetruck_core.Response
        A run with a result (its time series).
    t_start : float
        Samples at t >= t_start count (the run's `rms_t_start`).

    Returns
    -------
    dict
        ``tire_load_f``, ``tire_load_r``, ``travel_f``, ``travel_r`` (floats).

    Example
    -------
    >>> r = compare.simulate("analytic")                         # doctest: +SKIP
    >>> round(suspension_metrics(r)["travel_r"], 4)              # doctest: +SKIP
    0.0492
    """
    p, solver = response.params, response.solver
    keep = response.time >= t_start - T_START_SLACK
    D = response.deflections(arrays=True)
    F = response.forces(D, arrays=True)
    if solver.get("gravity"):
        D0 = static_deflections(p, float(solver.get("linear_core", 0.0)))
        F0 = static_forces(p)
    else:
        D0 = F0 = (0.0, 0.0, 0.0, 0.0)
    W_f, W_r = static_wheel_loads(p)
    return {"tire_load_f": rms(F["F_tf"][keep] - F0[2]) / W_f,
            "tire_load_r": rms(F["F_tr"][keep] - F0[3]) / W_r,
            "travel_f": float(np.max(np.abs(D["D_sf"][keep] - D0[0]))),
            "travel_r": float(np.max(np.abs(D["D_sr"][keep] - D0[1])))}


def response_metrics(response, t_start: float = 0.0) -> dict:
    """Every metric of METRICS of a run with a result, over the samples at t >= t_start:
    `metrics_of` its x_m'' and `suspension_metrics` of it (what `Response.metrics` holds).

    Parameters
    ----------
    response : firetruck_core.Response
        A run with a result (its time series, its solver record with the run's options).
    t_start : float
        The run's `rms_t_start`.

    Returns
    -------
    dict
        One float per name of METRICS, in that order.

    Example
    -------
    >>> list(response_metrics(compare.simulate("mbs"))) == list(METRICS)  # doctest: +SKIP
    True
    """
    return {**metrics_of(response.time, response.body_acceleration, t_start),
            **suspension_metrics(response, t_start)}


def comfort(rms_wk: float) -> list[str]:
    """The ISO 2631-1 reactions whose band holds `rms_wk` (the bands overlap)."""
    return [name for low, high, name in COMFORT_BANDS if low <= rms_wk < high]
