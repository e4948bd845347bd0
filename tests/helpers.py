"""Plain helper functions of the tests (the conftest fixtures hand the same functions out).

Not a test module: test modules import it (pytest puts tests/ on sys.path), never each other.
"""

import csv
import errno
import io
import os
import time
from pathlib import Path

from compare import store


def results(directory) -> str:
    return (Path(directory) / store.RESULTS).read_text()


def without_timing(csv_text: str) -> str:
    rows = list(csv.reader(io.StringIO(csv_text)))
    drop = rows[0].index("wall_s")
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows([c for i, c in enumerate(r) if i != drop]
                                                   for r in rows)
    return out.getvalue()


def one_line_error(err: str) -> None:
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err


def wait_for_first_flush(proc, directory, timeout_s: float = 60.0) -> None:
    csv_file, deadline = Path(directory) / store.RESULTS, time.time() + timeout_s
    while time.time() < deadline and proc.poll() is None:
        if csv_file.exists() and len(csv_file.read_text().splitlines()) > 1:
            return
        time.sleep(0.05)


def disk_fills_after(monkeypatch, n_replaces: int) -> None:
    """Files can be put in place (os.replace, or os.link for a new one) n times, then that
    fails as on a full disk."""
    calls = [0]

    def failing(real):
        def put(src, dst):
            calls[0] += 1
            if calls[0] > n_replaces:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            real(src, dst)
        return put

    monkeypatch.setattr(os, "replace", failing(os.replace))
    monkeypatch.setattr(os, "link", failing(os.link))
