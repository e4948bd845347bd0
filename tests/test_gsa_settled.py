"""Global designs that say how settled they are (#33): Morris trajectories left out for
failed runs are said, the convergence columns say from how many complete trajectories they
come, "settled" asks that the last subsets' changes lie within their intervals, and
outputs of 1e160 or 1e-170 give the indices of the unscaled function.

Truths: models_for_tests:linear (sum a_i x_i: elementary effects a_i (hi - lo) exactly)
and its multiples; a hand-made series of estimates for the settled rule.
"""

import numpy as np
import pytest

from compare.analysis import designs, gsa
from compare.analysis.problem import Problem

BOUNDS = {"x1": (0.0, 1.0), "x2": (0.0, 1.0), "x3": (0.0, 1.0)}
A = np.array([1.0, -2.0, 4.0])


def _design(method, **size):
    problem = Problem(tuple(BOUNDS), tuple(BOUNDS.values()))
    return {"morris": designs.Morris, "sobol": designs.Sobol}[method](problem, **size)


def _outputs(design, scale=1.0):
    return scale * (design.matrix @ A + 0.3 * design.matrix[:, 0] * design.matrix[:, 1])


@pytest.mark.parametrize("scale", [1e160, 1e-170])
@pytest.mark.parametrize("method, size", [("morris", {"trajectories": 8}),
                                          ("sobol", {"n": 64})])
def test_huge_and_tiny_outputs_give_the_unscaled_indices(method, size, scale):
    design = _design(method, **size)
    plain = design.analyze(_outputs(design))["indices"]
    scaled = design.analyze(_outputs(design, scale))["indices"]
    per_unit = scale if method == "morris" else 1.0  # elementary effects carry the unit
    # to rounding of the largest index (x3's exact effects have an interval of ~1e-16)
    tol = 1e-9 * per_unit * max(abs(v) for x in plain.values() for v in x.values())
    for p in plain:
        for k, v in plain[p].items():
            assert scaled[p][k] == pytest.approx(v * per_unit, rel=1e-9, abs=tol), (p, k)
    assert any(v["mu_star" if method == "morris" else "ST"] > 0 for v in scaled.values())


def test_a_jump_on_the_last_subset_is_not_settled():
    """mu* 0.07, 0.08 then 1.61 with a last interval of 2: inside the final interval, but
    the last change is far beyond the intervals before it."""
    assert designs._settled([0.07, 0.08, 1.61], [0.01, 0.01, 2.0]) is False
    assert designs._settled([1.0, 1.01, 1.0], [0.05, 0.04, 0.03]) is True


def test_morris_with_failed_trajectories_says_so():
    design = _design("morris", trajectories=8)
    y = _outputs(design)
    y[(design.trajectories - 1) * 4 + 1] = np.nan  # a run of the last trajectory failed
    result = design.analyze(y)
    result["convergence"] = design.convergence(y, result)
    assert result["complete"] == 7 and result["groups"] == 8
    conv = result["convergence"]
    assert conv["sizes"][-1] == 8 and conv["complete"][-1] == 7
    warnings = gsa.warnings("morris", {"m": {**result, "failed": 1, "missing": 0}})
    assert any("1 of 8 trajectory left out" in w for w in warnings), warnings
