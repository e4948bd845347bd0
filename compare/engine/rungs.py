"""What every rung of the verification ladder is: a `Rung` record (name, measured, tolerance,
passed, detail), whether it is one of a truck's six rungs (compare.engine.truck_rungs), of
any model or pair (compare.engine.model_rungs) or the order rung (compare.engine.order_rung).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Rung:
    """One rung's outcome. `criterion` says how measured is compared with tolerance."""

    name: str
    measured: float
    tolerance: float
    passed: bool
    detail: str
    criterion: str = "<="
    simulated_s: float = 0.0  # longest simulated time this rung used
    wall_s: float = 0.0

    def __post_init__(self):  # numpy scalars in, plain JSON-ready values out
        self.measured, self.tolerance = float(self.measured), float(self.tolerance)
        self.passed = bool(self.passed)

    def line(self) -> str:
        verdict = "PASS" if self.passed else "FAIL"
        return (f"{verdict}  {self.name:<13} measured {self.measured:.3g}  tolerance "
                f"{self.criterion} {self.tolerance:.3g}  ({self.simulated_s:g} s simulated, "
                f"{self.wall_s:.1f} s): {self.detail}")
