"""A quiet run prints nothing but its result line: an unstable MBS step (non-finite connector
forces) is a Diverged run, without a numpy RuntimeWarning on the way.

Truth: IEEE arithmetic (inf - inf is NaN, which numpy warns of unless told otherwise) and
the Diverged contract of `mbs_model.truck.Truck._samples`.
"""

import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from mbs_model.runs import Diverged
from mbs_model.truck import Truck


def _sensors(force: float, n: int = 11, dt: float = 0.01) -> dict:
    """Sensor records of 0.1 s, the front force `force` and the rear one -`force` from
    0.05 s on (inf and -inf: the subtraction is inf - inf)."""
    t = np.arange(n) * dt
    column = np.column_stack([t, np.zeros(n), np.zeros(n), np.zeros(n)])
    front = column.copy()
    front[5:, 2] = force  # the unstable step's forces from t = 0.05 s on
    return {"body_q": column, "body_v": column, "front_q": column[:, :2],
            "rear_q": column[:, :2], "front_v": column[:, :2], "rear_v": column[:, :2],
            "front_force": front, "rear_force": -front, "body_a": column}


@pytest.mark.parametrize("force", [np.inf, np.nan])
def test_non_finite_forces_are_diverged_without_a_warning(force):
    data = _sensors(force)
    fake = SimpleNamespace(sensors={k: k for k in data}, mass=1000.0, gravity=False,
                           mbs=SimpleNamespace(GetSensorStoredData=data.__getitem__))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any RuntimeWarning fails the test
        with pytest.raises(Diverged, match="non-finite state or acceleration at t = 0.05 s"):
            Truck._samples(fake, 0.1, 0.01, "RK44 at h = 5 ms", False)
