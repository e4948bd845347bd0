"""Sensitivity indices and fuzzy memberships of the OAT study (spec section 7).

Plain functions on plain data: `analyze(levels, rms)` for one parameter's sweep
(levels in percent, RMS per level or None where the run failed), and
`analyze_table(rows, ...)` for a store's whole table. The spec defines them on the
RMS; any other output (`--output rms_wk`, a user model's value) takes its place
in the same formulas (the results keep the key "rms" for the analysed output).

Definitions (spec section 7), with what the spec leaves open made explicit:

- SI_i = 100 * |RMS(p_{i+1}) - RMS(p_i)| / RMS(p_i): percent change of RMS per
  1 % change of the parameter. For a plan with steps of s % (s > 1, a quick
  look) it is divided by s, so it still means "per 1 %"; at the paper's 1 %
  steps it is exactly the spec's formula.
- A step with a failed (or missing) endpoint has no SI: it is excluded from the
  memberships and counted in `failed`.
- RMS(p_i) = 0 makes the formula undefined: SI = 0 if RMS(p_{i+1}) is 0 too
  (nothing changed), else SI = inf (an infinite relative change: set 4).
- Sets: 1 SI <= 0.1, 2 0.1 < SI <= 0.6, 3 0.6 < SI < 2, 4 SI >= 2, compared
  exactly as computed (SI exactly 0.1 is set 1, 0.6 set 2, 2 set 4).
- Membership in a set = its share of the steps with an SI (they sum to 1);
  None when no step has one. SI worst = the largest SI.
- The most sensitive parameter has the largest set-4 membership (ties: the
  larger SI worst, then plan order); there is none when every SI is 0 (e.g. all
  RMS zero, A = 0: nothing moves, so nothing is sensitive).
- Uncertain steps: with each run's relative RMS error estimate e (the store's
  `error_estimate`), the true RMS is taken to lie in RMS (1 +- e); a step is
  uncertain when the SI over those intervals spans more than one set, i.e. its
  set could change within the error bars. Steps with an endpoint without an
  estimate are not judged (counted as such).
- The ranking of all parameters (to set beside a global method's) orders them
  by their memberships from set 4 down, then SI worst.
"""

from __future__ import annotations

import math

from firetruck_core.response import WITH_RESULT

SETS = (1, 2, 3, 4)
SET_NAMES = {1: "not sensitive", 2: "moderately sensitive", 3: "sensitive",
             4: "extremely sensitive"}
THRESHOLDS = (0.1, 0.6, 2.0)  # the boundaries of the sets, in SI


def fuzzy_set(si: float) -> int:
    """The set (1-4) an SI falls in; boundaries exactly as in spec section 7."""
    if si <= 0.1:
        return 1
    if si <= 0.6:
        return 2
    if si < 2.0:
        return 3
    return 4


def step_si(rms_i: float, rms_next: float, step_pct: int = 1) -> float:
    """SI of one step from RMS(p_i) to RMS(p_{i+1}), the levels `step_pct` percent apart.

    |RMS(p_i)| in the denominator: an RMS is never negative, but a user model's output
    (which takes the RMS's place) can be.
    """
    if rms_i == 0:
        return 0.0 if rms_next == 0 else math.inf
    si = 100 * abs(rms_next - rms_i) / abs(rms_i) / step_pct
    if math.isinf(si) and math.isfinite(rms_i) and math.isfinite(rms_next):
        # outputs near the largest float (1e308): the difference or 100 x it overflowed;
        # halved, the two and their difference stay finite
        si = abs(rms_next / 2 - rms_i / 2) / abs(rms_i) * 200 / step_pct
    return si


def analyze(levels, rms) -> dict:
    """SI per step, sets, memberships and SI worst of one parameter's sweep.

    `levels`: increasing percents; `rms`: the RMS at each level, None where failed.
    """
    if len(levels) != len(rms):
        raise ValueError(f"{len(levels)} levels but {len(rms)} RMS values")
    si = []
    for i in range(len(levels) - 1):
        a, b = rms[i], rms[i + 1]
        si.append(None if a is None or b is None
                  else step_si(a, b, levels[i + 1] - levels[i]))
    sets = [None if x is None else fuzzy_set(x) for x in si]
    valid = [x for x in si if x is not None]
    counts = [sets.count(k) for k in SETS]
    return {
        "levels": list(levels), "rms": list(rms), "si": si, "sets": sets,
        "si_worst": max(valid) if valid else None,
        "membership": [c / len(valid) for c in counts] if valid else None,
        "counts": counts,
        "failed": len(si) - len(valid),  # steps excluded for a failed endpoint
        "failed_runs": sum(1 for x in rms if x is None),
        "steps": len(si),
    }


def outputs_by_run(rows, column: str = "rms") -> dict:
    """{(model, param, level_pct): the output in `column`, None where the run failed} (an
    uncertain run's output is a result: its wider error bar is in its error estimate)."""
    return {(r["model"], r["param"], r["level_pct"]):
            r[column] if r["status"] in WITH_RESULT else None for r in rows}


def analyze_table(rows, models, params, levels, column: str = "rms") -> dict:
    """{model: {param: analyze(...)}} of a results table (rows as in compare.store), of the
    output in `column` (the spec's RMS, or another metric the store holds).

    Runs missing from the table count as failed (a partial sweep is reported,
    with the gaps excluded, not filled in).
    """
    y = outputs_by_run(rows, column)
    return {m: {p: analyze(levels, [y.get((m, p, level)) for level in levels])
                for p in params}
            for m in models}


def dominant_set(membership) -> int | None:
    """The set with the largest membership (the lower set on ties)."""
    if membership is None:
        return None
    return SETS[max(range(4), key=lambda k: (membership[k], -k))]


def ranking(results: dict) -> list[str]:
    """The OAT fuzzy ranking, most sensitive first: by membership in set 4, then set 3,
    then set 2, then SI worst (ties: plan order); parameters with no SI at all last."""
    order = list(results)

    def key(p):
        r = results[p]
        if r["membership"] is None:
            return (1, 0, 0, 0, 0, order.index(p))
        m = r["membership"]
        return (0, -m[3], -m[2], -m[1], -r["si_worst"], order.index(p))

    return sorted(order, key=key)


def most_sensitive(results: dict) -> str | None:
    """The parameter with the largest set-4 membership (ties: larger SI worst, plan order);
    None when no step has an SI above 0."""
    scored = [(r["membership"][3], r["si_worst"], -i, p)
              for i, (p, r) in enumerate(results.items()) if r["membership"] is not None]
    best = max(scored, default=None)
    return best[3] if best and best[1] > 0 else None


def si_bounds(rms_i: float, rms_next: float, err_i: float, err_next: float,
              step_pct: int = 1) -> tuple[float, float]:
    """The smallest and largest SI of a step when each RMS lies within RMS (1 +- err).

    SI is 100 |r - 1| / step with r = RMS(p_i+1) / RMS(p_i), so its extremes over the box are
    at the box's corners r_low = lowest next / highest this, r_high = highest next / lowest
    this, and its minimum is 0 when r = 1 lies between them.
    """
    low_i, high_i = max(rms_i * (1 - err_i), 0.0), rms_i * (1 + err_i)
    low_next, high_next = max(rms_next * (1 - err_next), 0.0), rms_next * (1 + err_next)
    corners = (step_si(high_i, low_next, step_pct), step_si(low_i, high_next, step_pct))
    crosses = low_next <= high_i and low_i <= high_next  # some r = 1 inside the box
    return (0.0 if crosses else min(corners)), max(corners)


def uncertain_steps(rows, models, params, levels, column: str = "rms") -> dict:
    """The steps whose fuzzy set could change within the runs' error estimates (of the
    output in `column`).

    Returns {"steps": [{model, param, level_pct, level_next, si, si_low, si_high, sets}...],
    "judged": steps with both error estimates, "not_judged": steps with an SI but an
    endpoint without one}.
    """
    by_key = {(r["model"], r["param"], r["level_pct"]): r for r in rows
              if r["status"] in WITH_RESULT}
    found, judged, not_judged = [], 0, 0
    for m in models:
        for p in params:
            for a, b in zip(levels, levels[1:]):
                ra, rb = by_key.get((m, p, a)), by_key.get((m, p, b))
                if ra is None or rb is None:
                    continue  # no SI: a failed or missing run
                if ra.get("error_estimate") is None or rb.get("error_estimate") is None:
                    not_judged += 1
                    continue
                judged += 1
                low, high = si_bounds(ra[column], rb[column], ra["error_estimate"],
                                      rb["error_estimate"], b - a)
                if fuzzy_set(low) != fuzzy_set(high):
                    found.append({"model": m, "param": p, "level_pct": a, "level_next": b,
                                  "si": step_si(ra[column], rb[column], b - a),
                                  "si_low": low, "si_high": high,
                                  "sets": [fuzzy_set(low), fuzzy_set(high)]})
    return {"steps": found, "judged": judged, "not_judged": not_judged}
