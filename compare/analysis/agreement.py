"""Agreement of two models on the same plan, from their `sensitivity.analyze` results.

Model `a` is the reference (the analytic model when both run); differences are b - a.

- Per level: the relative RMS difference |RMS_b - RMS_a| / RMS_a (None where
  either run failed; 0 if both RMS are 0, inf if only RMS_a is).
- Per step: the SI difference SI_b - SI_a and whether both steps fall in the
  same fuzzy set (None where either step has no SI).
- Per parameter: the largest |membership_b - membership_a| over the four sets,
  the dominant set (largest membership) of each and whether they agree, and the
  share of steps in the same set.
- Overall: the share of all steps (with an SI in both models) in the same set,
  the largest RMS difference and the parameter where it is (`worst_output_param`), and
  the worst parameter (largest membership difference; ties: the larger SI difference,
  then plan order).
"""

from __future__ import annotations

import math

from compare.analysis.sensitivity import dominant_set

# A relative output difference that can move an SI by a whole set threshold: an error e per
# run moves an SI by at most about 200 e, and the smallest threshold is 0.1. Above it the
# report flags the pair: the two models do not answer the study's question alike.
FLAG_RTOL = 5e-4


def relative_difference(a: float | None, b: float | None) -> float | None:
    if a is None or b is None:
        return None
    if a == 0:
        return 0.0 if b == 0 else math.inf
    return abs(b - a) / abs(a)


def _difference(a: float | None, b: float | None) -> float | None:
    if a is None or b is None:
        return None
    if a == b:  # also inf == inf, which would otherwise give nan
        return 0.0
    return b - a


def _max(values):
    values = [v for v in values if v is not None]
    return max(values) if values else None


def compare_param(a: dict, b: dict) -> dict:
    """Agreement of one parameter's two sweeps (same levels)."""
    if a["levels"] != b["levels"]:
        raise ValueError("the two sweeps have different levels")
    rms_rel = [relative_difference(x, y) for x, y in zip(a["rms"], b["rms"])]
    si_diff = [_difference(x, y) for x, y in zip(a["si"], b["si"])]
    same = [None if x is None or y is None else x == y for x, y in zip(a["sets"], b["sets"])]
    compared = [s for s in same if s is not None]
    if a["membership"] is None or b["membership"] is None:
        membership_diff = None
    else:
        membership_diff = max(abs(y - x) for x, y in zip(a["membership"], b["membership"]))
    dom_a, dom_b = dominant_set(a["membership"]), dominant_set(b["membership"])
    return {
        "rms_rel_diff": rms_rel, "si_diff": si_diff, "same_set": same,
        "max_rms_rel_diff": _max(rms_rel),
        "max_abs_si_diff": _max(abs(d) for d in si_diff if d is not None),
        "max_membership_diff": membership_diff,
        "dominant": [dom_a, dom_b],
        "dominant_agrees": None if dom_a is None or dom_b is None else dom_a == dom_b,
        "same_set_fraction": sum(compared) / len(compared) if compared else None,
        "steps_compared": len(compared),
    }


def agreement(results_a: dict, results_b: dict, names: tuple[str, str]) -> dict:
    """Agreement of two models' {param: analyze(...)} results over the same parameters."""
    if list(results_a) != list(results_b):
        raise ValueError("the two models were swept over different parameters")
    per_param = {p: compare_param(results_a[p], results_b[p]) for p in results_a}
    same = [s for r in per_param.values() for s in r["same_set"] if s is not None]
    scored = [(r["max_membership_diff"], r["max_abs_si_diff"] or 0.0, -i, p)
              for i, (p, r) in enumerate(per_param.items())
              if r["max_membership_diff"] is not None]
    largest = _max(r["max_rms_rel_diff"] for r in per_param.values())
    by_output = [(r["max_rms_rel_diff"], -i, p) for i, (p, r) in enumerate(per_param.items())
                 if r["max_rms_rel_diff"] is not None]
    return {
        "models": list(names),
        "same_set_fraction": sum(same) / len(same) if same else None,
        "steps_compared": len(same),
        "max_rms_rel_diff": largest,
        "flagged": largest is not None and largest > FLAG_RTOL,
        "flag_rtol": FLAG_RTOL,
        "worst_param": max(scored)[3] if scored else None,
        # where the largest output difference is (the worst parameter by membership can be
        # another: a large difference on a flat response moves no set)
        "worst_output_param": max(by_output)[2] if by_output else None,
        "params": per_param,
    }
