"""What the test modules share: the `slow` switch, a small sweep plan, store and process
helpers, and task functions that misbehave on one chosen task.

`python -m pytest` (a developer's run) skips the tests marked `slow`; `--run-slow` runs
them too, and CI does (`.ci/run`, the README's test command). Test modules never import
each other: what two of them need is here, as a fixture (the plain functions behind the
fixtures are in helpers.py, for module-level helpers of the test modules).

The worked model pairs are run from examples/ as a user's own models are: that folder is on
sys.path and on PYTHONPATH (for the processes the tests start).

The misbehaving task functions are module-level functions of this file so that spawned
pool workers and Dask workers can import them by name (`conftest.exit_on_bad`: pytest
puts tests/ on sys.path, and spawned processes inherit it). Everything else they do is
the real `compare.engine.sweep.run_task`.
"""

import ctypes
import os
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

# The worked pairs are run from examples/ as a user runs a model of theirs: the folder on
# sys.path here, and on PYTHONPATH for the processes the tests start (a fresh interpreter, a
# pool worker, `python -m compare`), as the docs tell a user to do.
EXAMPLES = str(Path(__file__).resolve().parent.parent / "examples")
if EXAMPLES not in sys.path:
    sys.path.insert(0, EXAMPLES)
os.environ["PYTHONPATH"] = os.pathsep.join(
    p for p in (EXAMPLES, os.environ.get("PYTHONPATH", "")) if p)

import helpers
from compare.engine.plan import Plan
from compare.engine.sweep import run_task
from firetruck_core import OutputGrid


# --- the slow marker ------------------------------------------------------------------------

def pytest_addoption(parser):
    parser.addoption("--run-slow", action="store_true",
                     help="also run the tests marked slow (CI does)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --run-slow (CI does)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


# --- sweeps and stores ----------------------------------------------------------------------

@pytest.fixture(scope="session")
def small_plan() -> Plan:
    """10 runs of the analytic model on a 2 s record: engine logic, not physics."""
    return Plan(params=("m", "k_rt"), levels=(50, 75, 100, 125, 150),
                options={"grid": OutputGrid(t_end=2.0)})


@pytest.fixture(scope="session")
def results():
    """results(DIR): the store's results.csv as text."""
    return helpers.results


@pytest.fixture(scope="session")
def without_timing():
    """without_timing(CSV_TEXT): results.csv without its wall_s column, the part that must be
    byte-identical between runs of the same plan."""
    return helpers.without_timing


@pytest.fixture(scope="session")
def one_line_error():
    """one_line_error(STDERR): asserts a refusal is one `error: ...` line, no traceback."""
    return helpers.one_line_error


@pytest.fixture(scope="session")
def wait_for_first_flush():
    """wait_for_first_flush(PROC, DIR): until a sweep process has saved its first rows (or
    ended, or 60 s passed)."""
    return helpers.wait_for_first_flush


# --- processes (Linux /proc) ----------------------------------------------------------------

def _children(pid: int) -> set[int]:
    kids = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            pass
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"  # a zombie has ended


@pytest.fixture(scope="session")
def processes():
    """`.children(pid)`: the direct child processes; `.alive(pid)`: running, not a zombie."""
    return SimpleNamespace(children=_children, alive=_alive)


# --- task functions that misbehave on one task ----------------------------------------------

BAD = ("m", 75)  # (param, level_pct) of the task that misbehaves, one of small_plan's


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


@pytest.fixture(scope="session")
def faults():
    """The worked model pairs are run from examples/ as a user's own models are: that folder is on
sys.path and on PYTHONPATH (for the processes the tests start).

The misbehaving task functions (pass one as run_sweep's task_fn), `BAD`, the task
    they misbehave on, and `is_bad(task)`."""
    return SimpleNamespace(BAD=BAD, is_bad=_is_bad, exit_on_bad=exit_on_bad, segfault_on_bad=segfault_on_bad,
                           hang_on_bad=hang_on_bad, ExitOnceOnBad=ExitOnceOnBad)
