"""How two study records differ, in words: the one place that names the first difference
(design, plan, outputs, parameter values, settings: a changed road file or a changed source
file of a model of yours), and how a global design grows.
"""

from __future__ import annotations

from compare.analysis import methods

from .record import is_global
from .tables import table_of


def growth(stored: dict, wanted: dict) -> dict | None:
    """How `wanted` grows the global design `stored` holds ({"key", "from", "to"}: Morris'
    trajectories, Sobol's base samples), or None (the same size, or not a global study)."""
    if not (is_global(stored) and is_global(wanted)):
        return None
    a, b = stored["design"], wanted["design"]
    method = methods.METHODS.get(a["method"])
    if method is None or a["method"] != b["method"] or not method.GROWS:
        return None
    key = method.SIZE_KEY
    return None if a.get(key) == b.get(key) else {"key": key, "from": a[key], "to": b[key]}


def _design_difference(a: dict, b: dict, grow: bool = False) -> str | None:
    """How two global designs differ: method, parameters (named), each parameter's bounds,
    then the rest (groups, levels, seed), then the size; with `grow`, a larger size of a
    design that grows is none (the study grown)."""
    if a.get("method") != b.get("method"):
        return f"design method differs (stored {a.get('method')!r}, requested {b.get('method')!r})"
    if a.get("params") != b.get("params"):
        return _plan_difference("params", a.get("params") or [], b.get("params") or [],
                                "design params differ")
    if a.get("bounds") != b.get("bounds"):
        changed = [f"{p} (stored {list(x)}, requested {list(y)})"
                   for p, x, y in zip(a.get("params") or [], a.get("bounds") or [],
                                      b.get("bounds") or []) if list(x) != list(y)]
        return "design bounds differ for " + "; ".join(changed or ["the parameters"])
    method = methods.METHODS.get(a.get("method"))
    size = method.SIZE_KEY if method is not None else None
    for key in sorted(set(a) | set(b)):
        if key != size and a.get(key) != b.get(key):
            return (f"design {key} differs (stored {_short(a.get(key))}, "
                    f"requested {_short(b.get(key))})")
    if size is None or a.get(size) == b.get(size):
        return None
    old, new = a[size], b[size]
    what = methods.METHODS[a["method"]].UNIT[1].split(" (")[0]
    if not method.GROWS:
        return (f"design {size} differs (stored {old!r}, requested {new!r}): a "
                f"{methods.METHOD_NAMES[a['method']]} design of another size is another "
                "design (it does not extend)")
    if new < old:
        return (f"design {size} differs (stored {old!r}, requested {new!r}): the store holds "
                f"{old} {what}, and {new} would leave runs out; give {old} or more (the "
                "store grows, reusing its runs)")
    return None if grow else f"design {size} differs (stored {old!r}, requested {new!r})"


def difference(stored: dict, wanted: dict, grow: bool = False) -> str | None:
    """The first difference between two sweep identities, in words; None if the same sweep.

    Parameters, models and levels added or left out are named; settings are compared as
    they take effect, not as given on the command line: an option given at its default
    value is the same sweep. With `grow`, a global design that grows (`growth`) asked for
    at a larger size is the same study (grown); a smaller one never is.
    """
    kinds = [("an OAT sweep", "a global study")[is_global(r)] for r in (stored, wanted)]
    if kinds[0] != kinds[1]:
        return f"it holds {kinds[0]}, and {kinds[1]} is requested"
    a, b = table_of(stored).identity(), table_of(wanted).identity()
    if is_global(stored):
        diff = _design_difference(stored["design"], wanted["design"], grow)
        if diff:
            return diff
    for key in a["plan"]:
        if a["plan"][key] != b["plan"][key]:
            return _plan_difference(key, a["plan"][key], b["plan"][key])
    for name in sorted(set(a["parameter_set"]) | set(b["parameter_set"])):
        if a["parameter_set"].get(name) != b["parameter_set"].get(name):
            return (f"parameter set differs: {name} = {a['parameter_set'].get(name)!r} stored, "
                    f"{b['parameter_set'].get(name)!r} requested")
    if "outputs" in a and "outputs" in b and a["outputs"] != b["outputs"]:
        return (f"the outputs differ (stored {', '.join(a['outputs'])}, requested "
                f"{', '.join(b['outputs'])})")
    return _settings_difference(a["settings"], b["settings"])


def _plan_difference(key: str, old, new, what: str | None = None) -> str:
    """How one entry of two plans differs: for a list (models, params, levels) what the
    request adds and leaves out, or that its order differs; for kinematics, per model."""
    what = what or f"plan {key} differ"
    if isinstance(old, list) and isinstance(new, list):
        added = [x for x in new if x not in old]
        removed = [x for x in old if x not in new]
        parts = ([f"adds {_short(added, bare=True)}"] if added else []) \
            + ([f"leaves out {_short(removed, bare=True)}"] if removed else [])
        said = ("the request " + " and ".join(parts)) if parts else "the same, in another order"
        return f"{what}: {said} (stored {_short(old)}, requested {_short(new)})"
    if isinstance(old, dict) and isinstance(new, dict):
        changed = [f"{m}: stored {old.get(m)!r}, requested {new.get(m)!r}"
                   for m in sorted(set(old) | set(new)) if old.get(m) != new.get(m)]
        return f"{what} ({'; '.join(changed)})"
    return f"{what} (stored {_short(old)}, requested {_short(new)})"


# What a model's record holds since format 4 that older stores lack (not a difference: a
# store written before the record held them resumes as before).
ADDED_KEYS = ("sources", "imports", "truck_parameters")


def _settings_difference(a: dict, b: dict) -> str | None:
    for model in sorted(set(a) | set(b)):
        old, new = a.get(model, {}), b.get(model, {})
        for key in sorted(set(old) | set(new)):
            if key in ADDED_KEYS and key not in old:
                continue
            if key == "sources" and old.get(key) != new.get(key):
                changed = sorted(f for f in set(old[key]) | set(new.get(key) or {})
                                 if old[key].get(f) != (new.get(key) or {}).get(f))
                return (f"the source file {changed[0]} of model {model} has changed since "
                        "the store was made (the stored runs ran on its former content); "
                        "restore it")
            if key == "road_digest" and old.get(key) != new.get(key):
                return (f"the road file {old.get('road', '').removeprefix('csv:')} has "
                        "changed since the store was made (its content is not what the "
                        "stored runs ran on); restore it")
            if old.get(key) != new.get(key):
                return (f"{model} settings differ: {key} = {old.get(key)!r} stored, "
                        f"{new.get(key)!r} requested")
    return None


def _short(value, bare: bool = False) -> str:
    """A value for a message: a long list shortened; `bare`, a list's items without
    brackets and quotes."""
    if isinstance(value, list) and (bare or len(value) > 6):
        items = list(map(str, value))
        if len(items) > 6:
            items = [*items[:3], "...", items[-1]]
        text = ", ".join(items)
        return text if bare and len(value) <= 6 else (
            f"{text} ({len(value)} items)" if bare else f"[{text}] ({len(value)} items)")
    return repr(value)
