"""What is measured on a response: the spec's RMS of the body acceleration (section 5)."""

from __future__ import annotations

import numpy as np

# Samples at t >= t_start - T_START_SLACK count as "from t_start on": grid times are
# multiples of dt computed in floating point.
T_START_SLACK = 1e-9


def rms(values: np.ndarray) -> float:
    """Root mean square, spec section 5: sqrt(sum(a_i**2) / n)."""
    return float(np.sqrt(np.mean(np.square(values))))


def rms_of(time_s: np.ndarray, acceleration: np.ndarray, t_start: float = 0.0) -> float:
    """RMS of the samples at t >= t_start (all of them for t_start = 0)."""
    return rms(acceleration[time_s >= t_start - T_START_SLACK])
