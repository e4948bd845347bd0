"""Where a result came from: package versions, platform, git revision."""

from __future__ import annotations

import importlib.metadata
import platform
import subprocess
from pathlib import Path

from compare.engine.models import DISTRIBUTIONS
from compare.store import is_global


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def versions(models=None, global_design: bool = False, imports=()) -> dict[str, str | None]:
    """Versions of the packages that produce a result: the engine's, those of the models
    run (a name or names; None: every truck's; exudyn only where the MBS runs), those a
    model of yours imports (`imports`: its record's), and SALib for a global design."""
    names = ["firetruck-oat", "numpy", "scipy", "numba"]
    models = DISTRIBUTIONS if models is None else [models] if isinstance(models, str) else models
    for m in models:
        names += [d for d in DISTRIBUTIONS.get(m, ()) if d not in names]
    names += [d for d in imports if d not in names]
    if global_design:
        names.append("SALib")
    out = {n: _version(n) for n in names}
    out["python"] = platform.python_version()
    return out


def git_revision() -> str | None:
    """The checkout's commit (with '+dirty' when its code has uncommitted changes), or None.

    Changes under docs/ are results, not code (`python -m compare regenerate` rewrites them
    one after the other): they do not make a revision dirty."""
    root = Path(__file__).resolve().parents[2]
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                             text=True, timeout=10)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                ".", ":(exclude)docs"],
                               cwd=root, capture_output=True, text=True, timeout=10)
        return rev.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def platform_record() -> dict[str, str]:
    return {"system": platform.system(), "release": platform.release(),
            "machine": platform.machine(), "processor": platform.processor(),
            "python": platform.python_version()}


def study_versions(record: dict) -> dict[str, str | None]:
    """The versions a study's results depend on (its models' and its design's).

    Parameters
    ----------
    record : dict
        A plan's or a store's record.

    Returns
    -------
    dict
        Distribution name -> version.

    Example
    -------
    >>> "numpy" in study_versions({"plan": {"models": ["analytic"]}})
    True
    """
    settings = record.get("settings", {})
    imports = [d for m in record["plan"]["models"]
               for d in (settings.get(m, {}) or {}).get("imports", [])]
    return versions(record["plan"]["models"], global_design=is_global(record),
                    imports=imports)


def origin(record: dict) -> dict:
    """What a new store records of where its results come from: versions, platform, git
    revision.

    Parameters
    ----------
    record : dict
        The plan's record.

    Returns
    -------
    dict
        ``{"versions": ..., "platform": ..., "git_revision": ...}``.

    Example
    -------
    >>> sorted(origin({"plan": {"models": ["analytic"]}}))
    ['git_revision', 'platform', 'versions']
    """
    return {"versions": study_versions(record), "platform": platform_record(),
            "git_revision": git_revision()}
