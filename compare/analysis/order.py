"""Observed order of accuracy from three solutions under refinement (Roache's grid-convergence
practice, ASME V&V 20; the procedure of Celik et al. 2008, J. Fluids Eng. 130, 078001).

With f_1, f_2, f_4 the output at refinements 1, r, r^2 (here r = 2: the step h, h/2, h/4),
the convergence ratio R = (f_2 - f_4) / (f_1 - f_2) says how the solutions converge:

  0 < R < 1   monotone: the observed order p = ln(1/R) / ln r, the Richardson-extrapolated
              value f_ext = (r^p f_4 - f_2) / (r^p - 1), and the grid convergence index of
              the finest run GCI = Fs |(f_2 - f_4) / f_4| / (r^p - 1) with Fs = 1.25 (three
              levels); in the asymptotic range GCI_coarse / (r^p GCI_fine) is close to 1;
  -1 < R < 0  oscillating: no order (the error changes sign from level to level);
  |R| >= 1    not converging (the differences grow);
  R undefined the two coarse runs agree exactly: the output does not move with the
              discretisation, or moves by round-off only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SAFETY_FACTOR = 1.25  # Fs with three levels (Roache; Celik et al. 2008)
# Differences below this fraction of the output are round-off, not discretisation error.
ROUND_OFF = 1e-13


@dataclass(frozen=True)
class OrderEstimate:
    """What three runs under refinement say of a model's convergence.

    Attributes
    ----------
    values : tuple of float
        f_1, f_2, f_4: the output at refinement 1, r, r^2.
    ratio : float
        The refinement ratio r between neighbouring levels.
    kind : {"monotone", "oscillating", "diverging", "unchanged"}
        How the runs converge (module docstring).
    order : float
        The observed order p (NaN unless monotone).
    extrapolated : float
        The Richardson-extrapolated value (NaN unless monotone).
    gci : float
        The grid convergence index of the finest run, relative (NaN unless monotone).
    asymptotic_ratio : float
        GCI_coarse / (r^p GCI_fine), close to 1 in the asymptotic range (NaN unless
        monotone).
    """

    values: tuple
    ratio: float
    kind: str
    order: float = math.nan
    extrapolated: float = math.nan
    gci: float = math.nan
    asymptotic_ratio: float = math.nan

    @property
    def monotone(self) -> bool:
        """Whether the runs converge monotonically (only then is there an order)."""
        return self.kind == "monotone"

    def describe(self) -> str:
        """One phrase: the order, Richardson value and GCI, or how convergence failed.

        Returns
        -------
        str
        """
        f1, f2, f4 = self.values
        runs = f"outputs {f1:.10g}, {f2:.10g}, {f4:.10g}"
        if self.kind == "monotone":
            return (f"{runs}: observed order {self.order:.3f}, Richardson-extrapolated "
                    f"{self.extrapolated:.10g}, GCI of the finest run {self.gci:.2g}, "
                    f"GCI_coarse/(r^p GCI_fine) = {self.asymptotic_ratio:.4f} (1 in the "
                    "asymptotic range)")
        if self.kind == "oscillating":
            return (f"{runs}: oscillating convergence (the difference changes sign, ratio "
                    f"{(f2 - f4) / (f1 - f2):.3g}): no order can be observed")
        if self.kind == "diverging":
            return (f"{runs}: not converging (the difference grows under refinement, ratio "
                    f"{(f2 - f4) / (f1 - f2):.3g}): no order can be observed")
        return (f"{runs}: the output does not move under refinement beyond round-off: no "
                "order can be observed (refine a coarser base, or the output does not "
                "depend on the discretisation)")


def observed_order(f1: float, f2: float, f4: float, ratio: float = 2.0,
                   safety_factor: float = SAFETY_FACTOR) -> OrderEstimate:
    """The observed order, Richardson value and GCI of three runs under refinement.

    Parameters
    ----------
    f1, f2, f4 : float
        The output at refinement 1, `ratio` and `ratio`**2 (coarse to fine).
    ratio : float
        The refinement ratio r > 1 between neighbouring levels.
    safety_factor : float
        Fs of the GCI (1.25 with three levels).

    Returns
    -------
    OrderEstimate

    Example
    -------
    >>> e = observed_order(1 + 0.01, 1 + 0.0025, 1 + 0.000625)   # error ~ h^2
    >>> e.kind, round(e.order, 6), round(e.extrapolated, 9)
    ('monotone', 2.0, 1.0)
    """
    values = (float(f1), float(f2), float(f4))
    e_coarse, e_fine = f1 - f2, f2 - f4
    scale = max(abs(v) for v in values)
    if abs(e_coarse) <= ROUND_OFF * scale or abs(e_fine) <= ROUND_OFF * scale:
        return OrderEstimate(values, ratio, "unchanged")
    R = e_fine / e_coarse
    if R < 0:
        return OrderEstimate(values, ratio, "oscillating")
    if R >= 1:
        return OrderEstimate(values, ratio, "diverging")
    p = math.log(1 / R) / math.log(ratio)
    rp = ratio ** p
    extrapolated = (rp * f4 - f2) / (rp - 1)
    gci_fine = safety_factor * abs(e_fine / f4) / (rp - 1) if f4 else math.inf
    gci_coarse = safety_factor * abs(e_coarse / f2) / (rp - 1) if f2 else math.inf
    return OrderEstimate(values, ratio, "monotone", p, extrapolated, gci_fine,
                         gci_coarse / (rp * gci_fine))
