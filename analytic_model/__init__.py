"""The reference model: the paper's hand-written ODE of the fire-truck half vehicle."""

import os
import stat
import tempfile
from pathlib import Path


def _writable_dir(path: Path) -> bool:
    """Whether numba could keep its cache in `path` (its own test: create it, write a file)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def _private_dir(path: Path) -> bool:
    """`path` is a real directory of this user that nobody else can write (a cache holds
    machine code that numba loads: it must not be one another user prepared)."""
    try:
        path.mkdir(mode=0o700, exist_ok=True)
        st = os.lstat(path)
    except OSError:
        return False
    return (stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid()
            and not st.st_mode & 0o022 and _writable_dir(path))


def _ensure_numba_cache() -> None:
    """Give numba's on-disk cache (cache=True) a writable place, before anything is compiled.

    numba keeps it next to the sources (__pycache__) or in the user's cache directory
    (~/.cache/numba), and refuses to compile at all ("no locator available") when neither
    is writable: a shared read-only install used with an unwritable HOME. Then the cache
    goes to a private per-user directory in the temporary directory (one per process if
    that name is taken by someone else). NUMBA_CACHE_DIR, when set, is the user's choice.
    """
    from numba.core import config

    if config.CACHE_DIR:
        return
    try:
        from numba.misc.appdirs import AppDirs  # what numba's user-wide locator uses
        user_cache = Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)
    except ImportError:  # (an internal module) its Linux value
        user_cache = Path(os.environ.get("XDG_CACHE_HOME") or "~/.cache").expanduser() / "numba"
    default = (Path(__file__).resolve().parent / "__pycache__", user_cache)
    if any(_writable_dir(d) for d in default):
        return
    try:
        tmp = Path(tempfile.gettempdir())
    except FileNotFoundError:  # no writable temporary directory either: numba says so
        return
    shared = tmp / f"numba-cache-{os.getuid()}"
    cache = shared if _private_dir(shared) else Path(tempfile.mkdtemp(prefix="numba-cache-"))
    config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"] = str(cache)  # and for worker processes


_ensure_numba_cache()

from .simulate import Settings, simulate  # noqa: E402

__all__ = ["Settings", "simulate"]
