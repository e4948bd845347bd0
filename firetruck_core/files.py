"""The one file layer of the project: safe reads and atomic writes of text, bytes and figures.

Every file the tool writes goes through `write_text`, `write_bytes` or `save_figure`
(or `atomic_path` for a writer that needs a file name): readers see the old or the
new file, never a part, so a full disk or a kill leaves the previous complete file.
Every file it reads from a user (a parameter file, a road CSV) goes through
`read_regular_file`, which refuses FIFOs, devices and directories, and `decode_text`.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
import stat
from datetime import datetime, timezone
from pathlib import Path

_UMASK = os.umask(0)
os.umask(_UMASK)
_FILE_MODE = 0o666 & ~_UMASK  # what open() would give a new file


class WriteError(OSError):
    """A file could not be written (disk full, read-only, not a directory); the previous
    file, if any, is intact. An OSError: what failed is the file system, not a value."""


class _Exists(Exception):
    """An exclusive write found the file already there."""


def now() -> str:
    """The current UTC time as an ISO 8601 string to the second.

    Returns
    -------
    str
        For example ``"2026-12-20T15:00:00+00:00"``.

    Example
    -------
    >>> len(now())
    25
    """
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _check_target(path: Path) -> None:
    """Refuse a target that is no file name at all (``""`` would mean the current directory)
    or an existing directory, before anything is written."""
    if str(path) in ("", ".") or not path.name:
        raise WriteError(f"cannot write {str(path)!r}: not a file name")
    if path.is_dir():
        raise WriteError(f"cannot write {path}: it is a directory")


@contextlib.contextmanager
def atomic_path(path: str | Path, *, exclusive: bool = False):
    """A temporary path beside `path`; on a clean exit it replaces `path` at once.

    Parameters
    ----------
    path : str or Path
        The file to write.
    exclusive : bool
        Only create `path`, never replace it (a hard link fails if it exists).

    Yields
    ------
    Path
        The temporary file to write (removed whatever happens).

    Raises
    ------
    WriteError
        The file cannot be written (OSError: disk full, unwritable, missing directory).

    Example
    -------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "x.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("new")
    >>> target.read_text()
    'new'
    """
    path = Path(path)
    _check_target(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
        yield Path(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, _FILE_MODE)  # mkstemp makes it 0600; a store is meant to be shared
        if exclusive:
            _link_new(Path(tmp), path)
        else:
            os.replace(tmp, path)
    except OSError as exc:
        raise WriteError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        if tmp and os.path.exists(tmp):
            os.unlink(tmp)


def _link_new(tmp: Path, path: Path) -> None:
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise _Exists from None
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK):
            raise
        if path.exists():  # a file system without hard links: as exclusive as it can be
            raise _Exists from None
        os.replace(tmp, path)


def write_bytes(path: str | Path, data: bytes, *, exclusive: bool = False) -> bool:
    """Write `data` to `path` atomically.

    Parameters
    ----------
    path : str or Path
        The file to write.
    data : bytes
        Its whole content.
    exclusive : bool
        Only if `path` does not exist yet.

    Returns
    -------
    bool
        True if written; False if `exclusive` and `path` already existed (nothing written).

    Example
    -------
    >>> import tempfile, pathlib
    >>> write_bytes(pathlib.Path(tempfile.mkdtemp()) / "b.bin", b"\\x00")
    True
    """
    try:
        with atomic_path(path, exclusive=exclusive) as tmp:
            with open(tmp, "wb") as f:
                f.write(data)
    except _Exists:
        return False
    return True


def write_text(path: str | Path, text: str, *, exclusive: bool = False) -> bool:
    """Write `text` (UTF-8, newlines as given) to `path` atomically.

    Parameters
    ----------
    path : str or Path
        The file to write.
    text : str
        Its whole content.
    exclusive : bool
        Only if `path` does not exist yet.

    Returns
    -------
    bool
        True if written; False if `exclusive` and `path` already existed.

    Example
    -------
    >>> import tempfile, pathlib
    >>> write_text(pathlib.Path(tempfile.mkdtemp()) / "a.md", "# title\\n")
    True
    """
    return write_bytes(path, text.encode("utf-8"), exclusive=exclusive)


def save_figure(fig, path: str | Path, *, dpi: float = 150, close: bool = True) -> Path:
    """Save a matplotlib figure as PNG atomically (and close it, by default).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        The PNG file.
    dpi : float
        Resolution (150 reads well on slides; 300 for print).
    close : bool
        Close the figure after saving (frees its memory in long studies).

    Returns
    -------
    Path
        `path`.

    Example
    -------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt, tempfile, pathlib
    >>> fig, ax = plt.subplots()
    >>> save_figure(fig, pathlib.Path(tempfile.mkdtemp()) / "f.png").suffix
    '.png'
    """
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format="png")
    finally:
        if close:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return path


def make_dir(directory: str | Path) -> Path:
    """Create `directory` (and its parents) if missing.

    Parameters
    ----------
    directory : str or Path
        The directory; ``""`` is refused (it would silently mean the current directory).

    Returns
    -------
    Path
        The directory.

    Raises
    ------
    WriteError
        It cannot be created (a file in the way, no permission, read-only).

    Example
    -------
    >>> import tempfile, pathlib
    >>> make_dir(pathlib.Path(tempfile.mkdtemp()) / "a" / "b").is_dir()
    True
    """
    if not str(directory).strip():
        raise WriteError("the output directory is empty: give a directory")
    directory = Path(directory)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        error = WriteError(f"cannot create the directory {directory}: {_why(directory, exc)}")
        error.errno = exc.errno  # a path in the way (ENOTDIR, EEXIST, ELOOP) or the disk's
        raise error from None
    return directory


def _why(directory: Path, exc: OSError) -> str:
    """Why `directory` cannot be created, in words: a symbolic link in a loop or to nothing
    says so (mkdir's own "File exists" does not)."""
    if exc.errno == errno.ELOOP:
        return "a loop of symbolic links"
    if directory.is_symlink() and not directory.exists():
        try:
            target = os.readlink(directory)
        except OSError:
            target = "?"
        return (f"it is a symbolic link to {target}, which does not exist (a loop or a "
                "dangling link): remove it or give another directory")
    return exc.strerror or str(exc)


def read_regular_file(path: str | Path, max_bytes: int | None = None) -> bytes:
    """The bytes of a regular file; ValueError naming it for anything else.

    A FIFO would block, a device such as /dev/zero never end, a directory has no text:
    only regular files are read, at most `max_bytes` of them.

    Parameters
    ----------
    path : str or Path
        The file.
    max_bytes : int, optional
        Refuse a larger file.

    Returns
    -------
    bytes
        Its content.

    Example
    -------
    >>> read_regular_file("/dev/null")
    Traceback (most recent call last):
    ValueError: '/dev/null' is a device, not a regular file
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # a FIFO must not block the open
    except OSError as exc:
        raise ValueError(f"cannot read {str(path)!r}: {exc.strerror}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO (named pipe)"
                    if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) or
                    stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else "special")
            raise ValueError(f"{str(path)!r} is {kind}, not a regular file")
        with os.fdopen(os.dup(fd), "rb") as f:
            data = f.read() if max_bytes is None else f.read(max_bytes + 1)
    except OSError as exc:
        raise ValueError(f"cannot read {str(path)!r}: {exc.strerror}") from None
    finally:
        os.close(fd)
    if max_bytes is not None and len(data) > max_bytes:
        raise ValueError(f"{str(path)!r} is larger than {max_bytes} bytes")
    return data


def decode_text(data: bytes, path: str | Path) -> str:
    """UTF-8 text of a file's bytes (a leading byte-order mark is dropped).

    Parameters
    ----------
    data : bytes
        The file's bytes.
    path : str or Path
        Its name, for the message.

    Returns
    -------
    str
        The text.

    Raises
    ------
    ValueError
        Naming the file and the first byte that is not UTF-8.

    Example
    -------
    >>> decode_text(b"\\xef\\xbb\\xbfa=1", "p.toml")
    'a=1'
    """
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{str(path)!r} is not UTF-8 text (byte 0x{data[exc.start]:02x} at "
                         f"offset {exc.start})") from None
    return text[1:] if text.startswith("\ufeff") else text


def read_text(path: str | Path, max_bytes: int | None = None) -> str:
    """A user's text file: regular, UTF-8, at most `max_bytes`.

    Parameters
    ----------
    path : str or Path
        The file.
    max_bytes : int, optional
        Refuse a larger file.

    Returns
    -------
    str
        Its text.

    Example
    -------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "t.txt"; _ = p.write_text("x")
    >>> read_text(p)
    'x'
    """
    return decode_text(read_regular_file(path, max_bytes), path)


def digest(path: str | Path) -> str:
    """The SHA-256 of a file's content, as hex: what a store records of an input file.

    Parameters
    ----------
    path : str or Path
        A regular file.

    Returns
    -------
    str
        64 hex digits.

    Example
    -------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "t.txt"; _ = p.write_text("")
    >>> digest(p)[:8]
    'e3b0c442'
    """
    import hashlib

    return hashlib.sha256(read_regular_file(path)).hexdigest()
