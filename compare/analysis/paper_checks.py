"""How far a study reproduces the paper: distance to its Table 2 and its headline findings.

Plain functions on the per-parameter results of `compare.analysis.sensitivity.analyze`
({param: {"membership": [...], "si": [...], "sets": [...], "levels": [...]}}).

- `membership_distance`: the objective used throughout: the mean absolute
  difference between our four memberships and the paper's, over the parameters
  that have memberships (a perfect reproduction is 0, the worst 0.5).
- `trivial_baselines`: the same distance for tables that know nothing about the
  truck (every parameter "not sensitive"; every membership the paper's column
  median). An objective is only worth something below these.
- `check_findings`: each headline finding of the paper (spec section 8) checked
  with our numbers.
"""

from __future__ import annotations

import statistics

from compare.analysis.paper import TABLE2
from compare.analysis.sensitivity import SET_NAMES, most_sensitive

# The parameters the paper calls "not sensitive at all" (masses of the axles,
# inertia, tire damping, front damper coefficient and exponent, front tire exponent).
NOT_SENSITIVE = ("m_f", "m_r", "J", "c_ft", "c_rt", "c_fs", "d_fs", "s_ft")

# The ranges the paper names: (param, set, low, high, text); None = open end;
# values in the parameter set's units (v in km/h).
NAMED_RANGES = (
    ("m", 4, None, 1500.0, "m extremely sensitive below 1500 kg"),
    ("k_rs", 3, 150e3, 250e3, "k_rs sensitive in 150-250 kN/m"),
    ("k_rt", 4, None, 140e3, "k_rt extremely sensitive below 140 kN/m"),
    ("k_rt", 3, 140e3, 800e3, "k_rt sensitive from 140 up to 800 kN/m"),
    ("a", 3, 1.5, 1.9, "a sensitive in 1.5-1.9 m"),
    ("v", 4, 66.0, 77.0, "v extremely sensitive in 66-77 km/h"),
    ("v", 3, 30.0, 66.0, "v sensitive in 30-66 km/h"),
    ("lambda", 4, None, 7.0, "lambda extremely sensitive below 7 m"),
    ("A", 4, 2.4e-3, 2.6e-3, "A extremely sensitive in 2.4-2.6 mm"),
)


def membership_distance(memberships: dict) -> float | None:
    """Mean |ours - paper| over parameters x 4 sets; `memberships`: {param: [m1..m4] or None}."""
    diffs = [abs(ours[k] - TABLE2[p][1][k])
             for p, ours in memberships.items() if ours is not None and p in TABLE2
             for k in range(4)]
    return sum(diffs) / len(diffs) if diffs else None


def trivial_baselines(params=None) -> dict[str, float]:
    """The distance of tables that know nothing about the truck, over `params` (those of
    Table 2 among them; None: all of Table 2), so that they stand beside a distance over
    the same parameters. The column median is the paper's over all its parameters: what a
    table that knows only the paper's overall distribution would say."""
    names = [p for p in (TABLE2 if params is None else params) if p in TABLE2]
    column_median = [statistics.median(TABLE2[p][1][k] for p in TABLE2) for k in range(4)]
    return {
        "every parameter 'not sensitive' [1, 0, 0, 0]": membership_distance(
            {p: [1.0, 0.0, 0.0, 0.0] for p in names}),
        f"every parameter the paper's column median {column_median}": membership_distance(
            {p: column_median for p in names}),
    }


def _in_range(lo_value, hi_value, low, high) -> bool:
    return (low is None or lo_value >= low * (1 - 1e-12)) and \
           (high is None or hi_value <= high * (1 + 1e-12))


def check_findings(results: dict, base: dict) -> list[dict]:
    """Each headline finding of the paper: what it says, what we find, whether we agree.

    `results`: {param: analyze(...)}; `base`: the study's base parameter values
    (level i of parameter p is i/100 * base[p]). Only the findings about parameters that
    were run are checked; a study of some of Table 2's parameters checks the comparisons
    among those ("among the N parameters run").
    """
    with_membership = {p: r for p, r in results.items() if r["membership"] is not None}
    findings = []
    among = ("" if all(p in results for p in TABLE2)
             else f" (among the {len(results)} parameters run)")

    if "s_rs" in results:
        ours = most_sensitive(with_membership)
        findings.append({
            "finding": "s_rs is the most sensitive parameter (largest set-4 membership, 0.7)"
                       + among,
            "ours": f"{ours} (set 4: {with_membership[ours]['membership'][3]:.3g}); "
                    f"s_rs set 4: {_m(with_membership, 's_rs', 3)}" if ours else "no results",
            "agrees": ours == "s_rs"})

    if "v" in results:
        all_four = [p for p, r in with_membership.items()
                    if all(x > 0 for x in r["membership"])]
        findings.append({
            "finding": "v is the only parameter with membership in all four sets" + among,
            "ours": ", ".join(all_four) or "none",
            "agrees": all_four == ["v"]})

    for p in NOT_SENSITIVE:
        if p not in results:
            continue
        findings.append({
            "finding": f"{p} is not sensitive at all (set 1 membership 1)",
            "ours": f"set 1: {_m(with_membership, p, 0)}, SI worst {_si(results, p)}",
            "agrees": p in with_membership and with_membership[p]["membership"][0] == 1.0})

    findings += [_range_finding(results[p], base[p], k, low, high, text)
                 for p, k, low, high, text in NAMED_RANGES if p in results]

    if "lambda" in results:
        findings.append({"finding": "lambda: SI up to 220 (text) or 135 (Table 2)",
                         "ours": f"SI worst {_si(results, 'lambda')}",
                         "agrees": _close_order(results["lambda"]["si_worst"], 135, 220)})
    return findings


def _range_finding(r: dict, p0: float, k: int, low, high, text: str) -> dict:
    """A range the paper names (`NAMED_RANGES`): the share of the steps in set k inside it,
    against the share outside."""
    values = [lvl / 100 * p0 for lvl in r["levels"]]
    inside = [s for i, s in enumerate(r["sets"]) if s is not None
              and _in_range(values[i], values[i + 1], low, high)]
    outside = [s for i, s in enumerate(r["sets"]) if s is not None
               and not _in_range(values[i], values[i + 1], low, high)]
    share_in = inside.count(k) / len(inside) if inside else None
    share_out = outside.count(k) / len(outside) if outside else None
    return {
        "finding": text,
        "ours": ((f"{_pct(share_in)} of the {len(inside)} steps in the range are "
                  f"{SET_NAMES[k]}" if inside else "no step of the study with an SI lies in "
                                                     "the range")
                 + (f"; {_pct(share_out)} of the steps outside it" if outside
                    else "; none outside it")),
        # the claim holds if most of the range is in the set, and more so than elsewhere
        "agrees": share_in is not None and share_in >= 0.5
                  and (share_out is None or share_in > share_out)}


NO_SI = "none (no step with an SI)"


def _m(results, p, k) -> str:
    """Membership k of p; `results` holds the parameters with memberships."""
    return f"{results[p]['membership'][k]:.3g}" if p in results else NO_SI


def _si(results, p) -> str:
    x = results.get(p, {}).get("si_worst")
    return NO_SI if x is None else f"{x:.3g}"


def _pct(x) -> str:
    return "n/a" if x is None else f"{100 * x:.0f} %"


def _close_order(x, low, high) -> bool:
    """Within a factor 2 of the published range [low, high]."""
    return x is not None and low / 2 <= x <= high * 2
