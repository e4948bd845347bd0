"""What is simulated, whichever model simulates it: `Scenario`.

Both trucks' Settings (`analytic_model.Settings`, `mbs_model.Settings`) are a Scenario
with their own solver options added (dataclass inheritance), so the fields that say
what is simulated, their defaults and their checks are written once, here.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

from .constants import REAR_ROAD
from .response import OutputGrid
from .road import RoadSpec

# m, m/s: the widest linear core either model accepts (a regularisation, not a new law).
MAX_LINEAR_CORE = 1e-2


@dataclass(frozen=True)
class Scenario:
    """What is simulated: the model options both trucks share, checked on construction.

    Parameters
    ----------
    gravity : bool
        Gravity with static pre-load (every spring at its static deflection, so the zero
        state is the equilibrium); off by default, as in the paper.
    rear_road : str
        "as-written" (the rear wheel sees the road delayed by T_d = L/v from t = 0) or
        "zero-before-delay" (no rear road before T_d); `firetruck_core.REAR_ROAD`.
    grid : OutputGrid
        The output times (default 0 .. 50 s every 0.01 s).
    rms_t_start : float
        Seconds of start-up left out of the RMS and the other metrics, in [0, t_end);
        0 = the spec's whole record.
    linear_core : float
        DELTA in [0, MAX_LINEAR_CORE] (m for deflections, m/s for rates): each force
        law with an exponent below 1 is, inside |x| < DELTA, the straight line through
        0 that meets it at |x| = DELTA; 0 = the spec's laws.
    road : RoadSpec
        The road (`firetruck_core.road.parse_road`): the spec's sine by default, an
        ISO 8608 class or a measured profile.

    Raises
    ------
    ValueError
        A field outside its range or of the wrong kind, naming the field.

    Examples
    --------
    >>> from firetruck_core import Scenario
    >>> Scenario(gravity=True).rear_road
    'as-written'
    >>> Scenario(linear_core=0.1)
    Traceback (most recent call last):
    ...
    ValueError: linear_core = 0.1 must be in [0, 0.01] (m, m/s; 0 = the spec's force laws)
    """

    gravity: bool = False
    rear_road: str = "as-written"
    grid: OutputGrid = field(default_factory=OutputGrid)
    rms_t_start: float = 0.0
    linear_core: float = 0.0
    road: RoadSpec = field(default_factory=RoadSpec)

    def __post_init__(self):
        if not isinstance(self.gravity, bool):
            raise ValueError(f"gravity = {self.gravity!r} must be True or False")
        if self.rear_road not in REAR_ROAD:
            raise ValueError(f"rear_road {self.rear_road!r} is not one of {', '.join(REAR_ROAD)}")
        if not isinstance(self.grid, OutputGrid):
            raise ValueError(f"grid = {self.grid!r} must be a firetruck_core.OutputGrid")
        if not (_finite(self.rms_t_start) and 0 <= self.rms_t_start < self.grid.t_end):
            raise ValueError(f"rms_t_start = {self.rms_t_start!r} must be in "
                             f"[0, t_end = {self.grid.t_end:g}) s")
        if not (_finite(self.linear_core) and 0 <= self.linear_core <= MAX_LINEAR_CORE):
            raise ValueError(f"linear_core = {self.linear_core!r} must be in "
                             f"[0, {MAX_LINEAR_CORE:g}] (m, m/s; 0 = the spec's force laws)")
        if not isinstance(self.road, RoadSpec):
            raise ValueError(f"road = {self.road!r} must be a firetruck_core.road.RoadSpec "
                             "(firetruck_core.road.parse_road('sine' | 'iso8608:CLASS' | "
                             "'csv:FILE'))")


def _finite(value) -> bool:
    """A real number that is finite (a string or None is no number: False, not TypeError)."""
    return isinstance(value, numbers.Real) and math.isfinite(value)
