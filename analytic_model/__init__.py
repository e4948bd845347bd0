"""The reference model: the paper's hand-written ODE of the fire-truck half vehicle."""

import hashlib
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


def _source_version(package: Path = Path(__file__).resolve().parent) -> str:
    """A digest of this package's sources: the compiled functions' cache is kept per version.

    numba checks a cached function against its own file only, not against the files of
    the functions it calls: after an edit of equations.py, fast.py's cached integrator
    would still run the old force laws. A cache directory per source version cannot.
    """
    digest = hashlib.sha256()
    for path in sorted(package.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def _ensure_numba_cache() -> None:
    """Give numba's on-disk cache (cache=True) a writable place, before anything is compiled.

    The cache goes to __pycache__/numba-VERSION beside the sources (VERSION from
    `_source_version`), else to the user's cache directory (~/.cache/numba), else - a
    shared read-only install used with an unwritable HOME, where numba would refuse to
    compile at all ("no locator available") - to a private per-user directory in the
    temporary directory (one per process if that name is taken by someone else).
    NUMBA_CACHE_DIR, when set, is the user's choice.
    """
    from numba.core import config

    if config.CACHE_DIR:
        return
    try:
        from numba.misc.appdirs import AppDirs  # what numba's user-wide locator uses
        user_cache = Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)
    except ImportError:  # (an internal module) its Linux value
        user_cache = Path(os.environ.get("XDG_CACHE_HOME") or "~/.cache").expanduser() / "numba"
    version = f"numba-{_source_version()}"
    cache = next((d for d in (Path(__file__).resolve().parent / "__pycache__" / version,
                              user_cache / "firetruck" / version) if _writable_dir(d)), None)
    if cache is None:
        try:
            tmp = Path(tempfile.gettempdir())
        except FileNotFoundError:  # no writable temporary directory either: numba says so
            return
        shared = tmp / f"numba-cache-{os.getuid()}"
        cache = (shared if _private_dir(shared) else Path(tempfile.mkdtemp(prefix="numba-cache-"))) / version
    config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"] = str(cache)  # and for worker processes


_ensure_numba_cache()

from .simulate import Settings, simulate  # noqa: E402

__all__ = ["Settings", "simulate"]
