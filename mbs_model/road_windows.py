"""A sampled road profile inside the tire laws: each wheel's window of spline pieces
(`RoadWindows`), kept current by Exudyn's pre-step function, and its size (`window_size`)."""

from __future__ import annotations

import functools
import math

import numpy as np

from firetruck_core.road import ProfileRoad, SineRoad

from .runs import SolveFailed

# Why windows: Exudyn's symbolic expressions index a vector by an
# integer constant only, so a law cannot look up the spline piece under its wheel. Instead a
# Python pre-step function (Exudyn calls it once per step with the step's end time; measured
# 0.25 us per call) keeps per wheel a window of consecutive spline pieces, from the one
# under the wheel at the step's start on, each in a named vector, and the law picks its piece
# by comparing s with the pieces' ends: every RK stage and Newton iteration reads the exact
# spline (firetruck_core.ProfileRoad.coefficients), and the vectors change only when the
# wheel runs off its window (every few steps). One vector per piece: in Exudyn 1.13.6 a
# recorded expression that reads an element of a named vector of more than 6 entries
# crashes the process (free(): invalid pointer, measured), one of 6 works.
PIECE = 6  # numbers per piece: end, base, c0, c1, c2, c3 (z = c0 + c1 x + ..., x = s - base)
MIN_WINDOW = 4  # pieces: one step at 2.5 ms and 60 m/s on a 0.05 m profile touches 4


def window_size(road: SineRoad | ProfileRoad, speed: float, h_max: float) -> int:
    """Pieces per wheel window for steps up to `h_max`; 0 on the sine road.

    A power of two (a balanced comparison tree), at least the pieces one step can touch.

    Parameters
    ----------
    road : SineRoad or ProfileRoad
        The run's road.
    speed : float
        m/s.
    h_max : float
        The largest step a run takes (s).

    Returns
    -------
    int
        Pieces per window, at least MIN_WINDOW; 0 for the sine.

    Examples
    --------
    >>> from firetruck_core import nominal
    >>> from firetruck_core.road import parse_road
    >>> window_size(parse_road("iso8608:C", 1).road(nominal()), 60.0, 2.5e-3)
    4
    """
    if isinstance(road, SineRoad):
        return 0
    need = math.ceil(speed * h_max / road.spacing) + 1
    size = MIN_WINDOW
    while size < need:
        size *= 2
    return size


@functools.lru_cache(maxsize=4)
def _pieces(road: ProfileRoad, size: int) -> list[list[float]]:
    """The extended profile's pieces as rows (end, base, c0, c1, c2, c3), padded by `size`
    copies of the last so that a window from any piece fits; once per road and window size
    (~16 MB for a generated road, shared by the systems)."""
    n = road.z.size
    table = np.zeros((n + 1 + size, PIECE))
    knots = road.start + road.spacing * np.arange(n)
    table[0] = (road.start, road.start, road.z[0], 0.0, 0.0, 0.0)
    table[1:n, 0], table[1:n, 1], table[1:n, 2:] = knots[1:], knots[:-1], road.coefficients
    table[n:] = (math.inf, road.end, float(road.elevation(road.end)), 0.0, 0.0, 0.0)
    return table.tolist()


class RoadWindows:
    """The spline pieces under the two wheels, kept current by Exudyn's pre-step function.

    Pieces of the extended profile: 0 = flat before its start (z of the first sample),
    1 .. n-1 = the spline's intervals, n = flat after its end (z of the last sample), as
    firetruck_core.ProfileRoad evaluates it. A window of `size` pieces starts at the piece
    under the wheel at the earliest time the step can need, min(previous step's end,
    t - h); it is moved when the wheel reaches the end of its last piece.

    Parameters
    ----------
    size : int
        Pieces per window (`window_size`).
    vectors : dict
        The force laws' values (`Truck.P`): "road_front", "road_rear" hold each wheel's
        window, `size` exudyn.symbolic Vectors each (symbolic) or the rows themselves.
    symbolic : bool
        Whether `vectors` holds exudyn.symbolic Vectors (set in place) or plain rows.

    Examples
    --------
    >>> from firetruck_core import nominal
    >>> from firetruck_core.road import parse_road
    >>> p, P = nominal(), {}
    >>> windows = RoadWindows(4, P, symbolic=False)
    >>> windows.set_road(parse_road("iso8608:C", 1).road(p), p.v_ms, p.L)
    >>> windows.begin(1e-3)  # windows for the first step, from t = 0
    >>> len(P["road_front"]), len(P["road_rear"])
    (4, 4)
    """

    def __init__(self, size: int, vectors: dict, symbolic: bool):
        self.size, self.vectors, self.symbolic = size, vectors, symbolic
        self.h = self.t_prev = self.t_valid = 0.0

    def set_road(self, road: ProfileRoad, speed: float, wheelbase: float) -> None:
        self.speed, self.offsets = speed, {"road_front": 0.0, "road_rear": wheelbase}
        self.table = _pieces(road, self.size)
        self.start, self.spacing, self.n = road.start, road.spacing, road.z.size

    def piece(self, s: float) -> int:
        if s < self.start:
            return 0
        return min(int((s - self.start) / self.spacing) + 1, self.n)

    def begin(self, h: float) -> None:
        """Before a run with steps up to h from t = 0 (the solver evaluates t = 0 first)."""
        need = math.ceil(self.speed * h / self.spacing) + 1
        if need > self.size:
            raise SolveFailed(f"a step of {h:g} s at {self.speed:g} m/s crosses {need} pieces of "
                              f"the {self.spacing:g} m road profile; this system's window holds "
                              f"{self.size} (built for smaller steps)")
        self.h, self.t_prev = h, 0.0
        self.cover(0.0, h)

    def pre_step(self, mbs, t: float) -> bool:
        if t >= self.t_valid:
            self.cover(min(self.t_prev, t - self.h), t)
        self.t_prev = t
        return True

    def cover(self, t_low: float, t_high: float) -> None:
        """Windows that hold both wheels' pieces over [t_low, t_high]."""
        valid = math.inf
        for name, offset in self.offsets.items():
            first = self.piece(self.speed * t_low - offset)
            if self.piece(self.speed * t_high - offset) >= first + self.size:
                raise SolveFailed(f"a step to t = {t_high:g} s crosses more than {self.size} "
                                  "pieces of the road profile")
            window = self.table[first: first + self.size]
            if self.symbolic:
                for vector, piece in zip(self.vectors[name], window):
                    vector.SetVector(piece)
            else:
                self.vectors[name] = window
            end = window[-1][0]  # the last piece's end
            valid = min(valid, (end + offset) / self.speed)
        self.t_valid = valid
