"""Task functions that misbehave on one chosen task, for tests/test_faults.py and
tests/test_dask.py.

A module of its own (not the test file) so that spawned pool workers and Dask
workers can import these functions by name. Everything else is the real
`compare.sweep.run_task`.
"""

import ctypes
import os
import time

from compare.sweep import run_task

BAD = ("m", 75)  # (param, level_pct) of the task that misbehaves


def _is_bad(task) -> bool:
    return (task.param, task.level_pct) == BAD


def exit_on_bad(task):
    """The worker process exits at once (as a C library calling exit(3) would)."""
    if _is_bad(task):
        os._exit(3)
    return run_task(task)


def segfault_on_bad(task):
    """A real segmentation fault: read address 0."""
    if _is_bad(task):
        ctypes.string_at(0)
    return run_task(task)


def hang_on_bad(task):
    """Never returns, as a run stuck inside compiled code where no budget is checked."""
    if _is_bad(task):
        while True:
            time.sleep(1.0)
    return run_task(task)


class ExitOnceOnBad:
    """The worker exits on the bad task the first time only (as a worker lost to the OOM
    killer or a failed node would); `marker` is a file that remembers it happened."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __call__(self, task):
        if _is_bad(task) and not os.path.exists(self.marker):
            open(self.marker, "x").close()
            os._exit(3)
        return run_task(task)
