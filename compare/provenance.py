"""Where a result came from: package versions, platform, git revision; records as JSON values."""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
import math
import platform
import subprocess
from pathlib import Path


def _same(x: float) -> float:
    return x


def jsonable(value, nonfinite=_same):
    """`value` as plain JSON values: dataclasses as dicts, tuples as lists, keys as strings.

    JSON has no infinity and no NaN: a float that is not finite becomes `nonfinite(x)`
    (default: kept, as Python's json writes and reads it back: the settings in a store's
    provenance, whose identity must not change); `null_nonfinite`, `text_infinity` are the
    reports' choices. Anything else that JSON cannot hold is a TypeError.
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    if isinstance(value, dict):
        return {str(k): jsonable(v, nonfinite) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v, nonfinite) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return nonfinite(value)
    return json.loads(json.dumps(value))


def null_nonfinite(x: float) -> None:
    """NaN or infinity as null (a measurement that does not exist: a rung whose run failed)."""
    return None


def text_infinity(x: float) -> str | None:
    """Infinity as "inf" / "-inf" (an infinite SI, a step from RMS 0, is a result); NaN as
    null."""
    return None if math.isnan(x) else "inf" if x > 0 else "-inf"


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def versions(models=None, global_design: bool = False) -> dict[str, str | None]:
    """Versions of the packages that produce a result: the engine's, those of the models
    run (a name or names; None: every truck's; exudyn only where the MBS runs), and SALib
    for a global design."""
    from .models import DISTRIBUTIONS

    names = ["firetruck-oat", "numpy", "scipy", "numba"]
    models = DISTRIBUTIONS if models is None else [models] if isinstance(models, str) else models
    for m in models:
        names += [d for d in DISTRIBUTIONS.get(m, ()) if d not in names]
    if global_design:
        names.append("SALib")
    out = {n: _version(n) for n in names}
    out["python"] = platform.python_version()
    return out


def git_revision() -> str | None:
    """The checkout's commit (with '+dirty' when it has uncommitted changes), or None."""
    root = Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                             text=True, timeout=10)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, capture_output=True, text=True, timeout=10)
        return rev.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def platform_record() -> dict[str, str]:
    return {"system": platform.system(), "release": platform.release(),
            "machine": platform.machine(), "processor": platform.processor(),
            "python": platform.python_version()}
