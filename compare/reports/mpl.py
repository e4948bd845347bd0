"""Matplotlib for the reports' figures, quietly: where it keeps its files, and the legend.

Matplotlib keeps a config and a cache directory (on Linux `~/.config/matplotlib` and
`~/.cache/matplotlib`, or `$XDG_CONFIG_HOME`, `$XDG_CACHE_HOME`). Where they cannot be
created or written (a read-only or missing HOME, as on a batch node or in a container), it
logs a warning on every import and falls back to a fresh temporary directory. `configure`,
called before matplotlib is first imported, points `MPLCONFIGDIR` at a private per-user
directory in the temporary directory instead (`$TMPDIR/matplotlib-UID`, mode 0700; a fresh
one if that name belongs to someone else or is open to others), as the analytic model does
for numba's cache. A `MPLCONFIGDIR` that is set is the user's choice and left alone.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from pathlib import Path


def configure() -> str | None:
    """Set MPLCONFIGDIR where matplotlib's default directories cannot be written (before
    matplotlib is imported; afterwards it is too late and nothing is changed). Returns the
    directory set, or None."""
    if "matplotlib" in sys.modules or os.environ.get("MPLCONFIGDIR"):
        return None
    if all(_writable(d) for d in _default_dirs()):
        return None
    directory = _private_dir(Path(tempfile.gettempdir()) / f"matplotlib-{os.getuid()}")
    os.environ["MPLCONFIGDIR"] = str(directory)  # inherited by worker processes
    return str(directory)


def _default_dirs() -> list[Path | None]:
    """The config and cache directories matplotlib would use (None: no home to find)."""
    try:
        home = Path.home()
    except RuntimeError:
        return [None]
    if sys.platform.startswith(("linux", "freebsd")):
        return [Path(os.environ.get("XDG_CONFIG_HOME") or home / ".config") / "matplotlib",
                Path(os.environ.get("XDG_CACHE_HOME") or home / ".cache") / "matplotlib"]
    return [home / ".matplotlib"]


def _writable(directory: Path | None) -> bool:
    """Whether `directory` exists (or can be made) and is writable, as matplotlib checks."""
    if directory is None:
        return False
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return directory.is_dir() and os.access(directory, os.W_OK)


def _private_dir(shared: Path) -> Path:
    """`shared` if it is (or can be made) a directory of ours that nobody else can write;
    else a fresh directory of our own."""
    try:
        shared.mkdir(mode=0o700, exist_ok=True)
        st = shared.lstat()
        if stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() \
                and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
            return shared
    except OSError:
        pass
    return Path(tempfile.mkdtemp(prefix="matplotlib-"))


def legend(ax, **options) -> None:
    """A legend on `ax` if anything on it has a label (matplotlib warns otherwise: a figure
    of a study with no results yet)."""
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(**options)
