"""Ctrl-C and SIGTERM on the command line: the first stops the work, a second exits at once.

The first signal raises KeyboardInterrupt wherever the main thread is, so that a sweep saves
its finished runs and exits 130. A second one, while that is still going on (saving, pool
shutdown, interpreter exit), exits at once with 130 as well: every store file is replaced
atomically, so the store keeps its last complete table. No heavy imports here: installed
before the rest of the tool is imported, it also covers the start-up.
"""

from __future__ import annotations

import os
import signal

from compare.cli.exits import EXIT_INTERRUPTED
SIGNALS = (signal.SIGINT, signal.SIGTERM)
_received = 0


def _handler(signum, frame):
    global _received
    _received += 1
    name = signal.Signals(signum).name
    if _received > 1:
        os.write(2, f"interrupted again ({name}): exiting now\n".encode())
        os._exit(EXIT_INTERRUPTED)
    raise KeyboardInterrupt(name)


def install() -> dict:
    """Handle SIGINT and SIGTERM as above (a signal ignored at start, as SIGINT is in a
    background job, stays ignored); returns the previous handlers for `restore`."""
    global _received
    _received = 0
    previous = {}
    for sig in SIGNALS:
        if signal.getsignal(sig) is not signal.SIG_IGN:
            previous[sig] = signal.signal(sig, _handler)
    return previous


def restore(previous: dict) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)
