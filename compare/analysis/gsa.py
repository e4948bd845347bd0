"""Global sensitivity indices of a study's table, their agreement, and OAT beside them.

Plain functions on plain data (a store's record and rows, as in compare.store):

- `analyze(record, rows)`: per model, the design's indices (SALib, see
  compare.analysis.designs) from the outputs in sample order, failed and missing runs
  left out with the groups (trajectories, blocks) they belong to, and counted;
  and their convergence on growing subsets of the runs.
- `ranking(indices, method)`: parameters (or groups) from most to least influential
  by the method's main index: ST (Sobol', eFAST: the share of the variance a
  parameter takes part in, interactions included), mu_star (Morris: the mean
  absolute elementary effect over the range), delta (the expected shift of the
  output's distribution) or the median KS distance (PAWN).
- `warnings(...)`: one line per thing a practitioner must not read past: an index
  negative or a share above 1 beyond its interval, ST below S1 beyond the
  intervals, an interval wider than its index, an index that has not settled.
- `agreement(a, b, method)`: model b against model a (the reference): index
  differences, whether they lie within the combined intervals, the two rankings
  and their rank correlations (Spearman's rho, Kendall's tau).
- `versus_oat(indices, oat_results, method)`: the global ranking beside the OAT
  fuzzy ranking (compare.analysis.sensitivity.ranking) of the same parameters: rank
  correlations and the parameters on which they disagree (one ranking puts it in
  the top half, the other in the bottom half). `oat_within(...)` gives the OAT
  results on the levels inside the global bounds only, so that the two methods
  can also be compared over the same ranges.
"""

from __future__ import annotations

import math

import numpy as np

from firetruck_core.response import WITH_RESULT

from compare.analysis import designs

from compare.analysis import methods
from compare.analysis.sensitivity import analyze as oat_analyze
from compare.analysis.sensitivity import outputs_by_run
from compare.analysis.sensitivity import ranking as oat_ranking

MAIN_INDEX = {m: d.MAIN for m, d in methods.METHODS.items()}
CONF = {i: c for d in methods.METHODS.values() for i, c in d.INTERVALS.items()}
# The indices two models' agreement compares, per method (each with its interval).
AGREE = {m: tuple(d.INTERVALS) for m, d in methods.METHODS.items()}


def outputs(record: dict, rows, model: str, column: str = "output") -> np.ndarray:
    """The model's outputs (in `column`) in sample order; NaN where the run failed or is
    missing."""
    design = methods.from_record(record["design"])
    y = np.full(design.size(), np.nan)
    for r in rows:
        if r["model"] == model and r["status"] in WITH_RESULT:
            y[int(r["sample"])] = r[column]
    return y


def analyze(record: dict, rows, column: str = "output") -> dict:
    """{model: {"indices": {param: {...}} or None, "groups", "complete", "S2"?, ...}} of the
    output in `column` (the model's own, or another metric the store holds)."""
    design = methods.from_record(record["design"])
    rows = list(rows)
    out = {}
    for m in record["plan"]["models"]:
        y = outputs(record, rows, m, column)
        result = design.analyze(y)
        result["convergence"] = (design.convergence(y, result) if result["indices"]
                                 else None)
        result["failed"] = sum(1 for r in rows if r["model"] == m and r["status"] == "failed")
        result["uncertain"] = sum(1 for r in rows if r["model"] == m
                                  and r["status"] == "uncertain")
        result["missing"] = design.size() - sum(1 for r in rows if r["model"] == m)
        out[m] = result
    return out


def ranking(indices: dict, method: str) -> list[str]:
    """Parameters by the main index, largest first (ties, and an index that is not a number,
    last: in the design's parameter order)."""
    key = MAIN_INDEX[method]
    order = list(indices)

    def rank(p):
        x = indices[p][key]
        return (x is None or not math.isfinite(x), -(x if x is not None and math.isfinite(x)
                                                    else 0), order.index(p))

    return sorted(order, key=rank)


def _ranks(order: list[str]) -> dict[str, int]:
    return {p: i + 1 for i, p in enumerate(order)}


def rank_correlation(order_a: list[str], order_b: list[str]) -> dict:
    """Spearman's rho and Kendall's tau of two orderings of the same parameters (None for
    fewer than three: no correlation to speak of)."""
    from scipy import stats

    if sorted(order_a) != sorted(order_b):
        raise ValueError("the two rankings are of different parameters")
    if len(order_a) < 3:
        return {"spearman": None, "kendall": None}
    ra, rb = _ranks(order_a), _ranks(order_b)
    x, y = [ra[p] for p in order_a], [rb[p] for p in order_a]
    return {"spearman": float(stats.spearmanr(x, y).statistic),
            "kendall": float(stats.kendalltau(x, y).statistic)}


def agreement(a: dict, b: dict, method: str, names: tuple[str, str]) -> dict | None:
    """Model b's indices against model a's ({param: {...}} each; None if either has none)."""
    if a is None or b is None:
        return None
    common = [p for p in a if p in b]  # (an eFAST curve with a failed run has no indices)
    if not common:
        return None
    a, b = {p: a[p] for p in common}, {p: b[p] for p in common}
    keys = AGREE[method]
    order_a, order_b = ranking(a, method), ranking(b, method)
    ra, rb = _ranks(order_a), _ranks(order_b)
    params = {}
    for p in a:
        entry = {"rank": [ra[p], rb[p]]}
        for k in keys:
            diff = b[p][k] - a[p][k]
            both = math.hypot(a[p][CONF[k]], b[p][CONF[k]])  # NaN (none): not within
            entry[k] = [a[p][k], b[p][k]]
            entry[f"{k}_diff"] = diff
            entry[f"{k}_within_conf"] = abs(diff) <= both
        params[p] = entry
    main = MAIN_INDEX[method]
    return {
        "models": list(names),
        "index": main,
        "ranking": [order_a, order_b],
        **rank_correlation(order_a, order_b),
        "same_top": order_a[0] == order_b[0],
        "max_abs_diff": {k: max(abs(params[p][f"{k}_diff"]) for p in a) for k in keys},
        "within_conf": {k: sum(params[p][f"{k}_within_conf"] for p in a) for k in keys},
        "params": params,
    }


def versus_oat(indices: dict, oat_results: dict, method: str) -> dict | None:
    """The global ranking beside the OAT fuzzy ranking of the parameters both studied."""
    if indices is None:
        return None
    common = [p for p in indices if p in oat_results
              and oat_results[p]["membership"] is not None]
    if not common:
        return None
    global_order = [p for p in ranking(indices, method) if p in common]
    oat_order = [p for p in oat_ranking(oat_results) if p in common]
    rg, ro = _ranks(global_order), _ranks(oat_order)
    half = len(common) / 2
    params = {p: {"global_rank": rg[p], "oat_rank": ro[p],
                  "disagree": (rg[p] <= half) != (ro[p] <= half)} for p in common}
    return {"params_compared": common, "global": global_order, "oat": oat_order,
            **rank_correlation(global_order, oat_order),
            "disagree": [p for p in global_order if params[p]["disagree"]],
            "params": params}


def oat_within(oat_provenance: dict, oat_rows, bounds: dict[str, tuple[float, float]],
               column: str = "rms") -> dict:
    """{model: {param: sensitivity.analyze(...)}} of an OAT store (its output in `column`) on
    the levels whose values lie within `bounds` (the global design's), for the parameters
    both have (at least two such levels)."""
    plan, base = oat_provenance["plan"], oat_provenance["parameter_set"]["values"]
    y = outputs_by_run(oat_rows, column)
    out = {}
    for m in plan["models"]:
        out[m] = {}
        for p in plan["params"]:
            if p not in bounds:
                continue
            low, high = bounds[p]
            levels = [L for L in plan["levels"]
                      if low <= designs.level_value(base[p], L) <= high]
            if len(levels) >= 2:
                out[m][p] = oat_analyze(levels, [y.get((m, p, L)) for L in levels])
    return out


def _fmt(x) -> str:
    return "nan" if x is None or not math.isfinite(x) else f"{x:.3g}"


def _listed(items: list[str], most: int = 6) -> str:
    shown = ", ".join(items[:most])
    return shown + (f" and {len(items) - most} more" if len(items) > most else "")


def warnings(method: str, results: dict) -> list[str]:
    """What must not be read past in a study's indices, one line each (empty: nothing).

    `results`: {model: analyze's result}. Per model and index: an index negative beyond its
    interval (x + conf < 0: estimator noise that large says the sample is too small), a
    share of the variance (S1, ST, delta, PAWN's KS) above 1 beyond its interval, ST below
    S1 beyond the intervals (ST + its conf < S1 - its conf: impossible for the true
    indices), an interval wider than its index (not distinguishable from 0 at this size),
    and an index whose estimate from half the runs on lies outside its final interval
    (not settled).
    """
    design = methods.METHODS[method]
    out = []
    for m, r in results.items():
        ind = r["indices"]
        left_out = r.get("groups", 0) - r.get("complete", 0)
        if left_out > 0:
            unit = design.UNIT[1 if left_out > 1 else 0].split(" (")[0]
            out.append(f"{m}: {left_out} of {r['groups']} {unit} left out for failed or "
                       f"missing runs: the indices come from the {r['complete']} complete ones")
        if not ind:
            continue
        for index, conf in design.INTERVALS.items():
            rows = [(p, v[index], v[conf]) for p, v in ind.items()
                    if v.get(index) is not None and v.get(conf) is not None
                    and math.isfinite(v[index]) and math.isfinite(v[conf])]
            negative = [f"{p} ({_fmt(x)} ± {_fmt(c)})" for p, x, c in rows if x + c < 0]
            if negative:
                out.append(f"{m}: {index} negative beyond its interval for {_listed(negative)}"
                           ": estimator noise that large means too few samples")
            above = [f"{p} ({_fmt(x)} ± {_fmt(c)})" for p, x, c in rows
                     if index in design.SHARES and x - c > 1]
            if above:
                out.append(f"{m}: {index} above 1 beyond its interval for {_listed(above)}: "
                           "a share is at most 1, so too few samples")
            wide = [f"{p} ({_fmt(x)} ± {_fmt(c)})" for p, x, c in rows if c > abs(x)]
            if wide:
                out.append(f"{m}: the interval of {index} is wider than the index for "
                           f"{_listed(wide)}: not distinguishable from 0 at this size")
        if {"S1", "ST"} <= set(design.INTERVALS):
            below = [f"{p} (ST {_fmt(v['ST'])} ± {_fmt(v['ST_conf'])}, S1 {_fmt(v['S1'])} ± "
                     f"{_fmt(v['S1_conf'])})" for p, v in ind.items()
                     if v["ST"] + v["ST_conf"] < v["S1"] - v["S1_conf"]]
            if below:
                out.append(f"{m}: ST below S1 beyond the intervals for {_listed(below)}: "
                           "impossible for the true indices, so too few samples")
        conv = r.get("convergence")
        if conv:
            for index in design.CONVERGENCE:
                loose = [p for p, s in conv["settled"].items() if s[index] is False]
                if loose:
                    out.append(f"{m}: {index} has not settled for {_listed(loose)} (from "
                               f"half the {conv['unit'].split(' (')[0]} on, an estimate lies "
                               "outside the final interval or changes by more than the "
                               "intervals): add samples")
    return out
