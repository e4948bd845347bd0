"""Where a result came from: package versions, platform, git revision."""

from __future__ import annotations

import importlib.metadata
import platform
import subprocess
from pathlib import Path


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
