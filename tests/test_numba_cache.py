"""numba's on-disk cache is kept per version of the compiled sources."""

import os
import shutil
from pathlib import Path

import analytic_model

PACKAGE = Path(analytic_model.__file__).resolve().parent


def test_this_process_caches_under_its_source_version():
    version = analytic_model._source_version()
    assert Path(os.environ["NUMBA_CACHE_DIR"]).name == f"numba-{version}"


def test_an_edited_source_gets_a_cache_of_its_own(tmp_path):
    """Truth: numba checks a cached function against its own file only; the integrator in
    fast.py would otherwise keep running equations.py's old force laws after an edit."""
    copy = tmp_path / "analytic_model"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = analytic_model._source_version(copy)
    assert before == analytic_model._source_version(PACKAGE)  # the same sources, the same cache
    equations = copy / "equations.py"
    equations.write_text(equations.read_text() + "\n# an edit\n")
    assert analytic_model._source_version(copy) != before
