"""The ISO 2631-1 weighting seen through the whole chain: model -> response -> metrics.

Truth: with every force-law exponent 1 (and small-angle kinematics on the analytic model) the
truck is a linear time-invariant system, so on the sine road its body acceleration settles
to a sine of the road's frequency f = v / lambda, and the weighted RMS over the settled part
is the plain RMS times |Wk(f)| (the standard's analog weighting, firetruck_core.metrics.wk).
Measured residual: 2e-4 at most (the window's one extra end sample); a 2 % error in the
frequency would move |Wk| by 3e-3, 1.6e-2 and 1.2e-3 at these three frequencies. The MBS has
exact kinematics only; its pitch angle stays below 1e-2 rad here, so its nonlinearity is far
below the tolerance.
"""

import pytest

import analytic_model
import mbs_model
from firetruck_core import OutputGrid, nominal
from firetruck_core.metrics import wk

EXPONENTS = ("s_fs", "s_rs", "s_ft", "s_rt", "d_fs", "d_rs")
T_SETTLE = 40.0  # s: the slowest linear mode decays by far more than 1e-4 before this

# road wavelengths (m) at the nominal 50 km/h: f = 0.69, 2.2 and 5.6 Hz, across the
# weighting's acceleration-velocity transition and its upward step; their periods (1.44,
# 0.45, 0.18 s) are whole multiples of the 0.01 s grid, so the RMS window can hold whole
# periods (over a fraction of a period the two RMS values would differ by up to ~1e-3)
WAVELENGTHS = (20.0, 6.25, 2.5)


def linear_truck(wavelength):
    return nominal().replace({name: 1.0 for name in EXPONENTS}, **{"lambda": wavelength})


def settled_grid(p, wavelength):
    """The output grid whose samples after T_SETTLE span about 40 s of whole road periods."""
    period = wavelength / p.v_ms
    return OutputGrid(t_end=round(T_SETTLE + round(40.0 / period) * period, 2))


def ratio(response):
    m = response.metrics
    return m["rms_wk"] / m["rms"]


CASES = ([pytest.param(analytic_model, w, id=f"analytic-{w:g}m") for w in WAVELENGTHS]
         + [pytest.param(mbs_model, w, id=f"mbs-{w:g}m", marks=pytest.mark.slow)
            for w in WAVELENGTHS[::2]])


@pytest.mark.parametrize("model, wavelength", CASES)
def test_a_linear_truck_weights_the_road_frequency_by_wk(model, wavelength):
    p = linear_truck(wavelength)
    settings = model.Settings(grid=settled_grid(p, wavelength), rms_t_start=T_SETTLE)
    response = model.simulate(p, settings)
    assert response.ok, response.reason
    assert ratio(response) == pytest.approx(abs(wk(p.v_ms / wavelength)), rel=5e-4)
