"""numba's on-disk cache is kept per version of the compiled sources."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def cache_dir(install: Path) -> str:
    done = subprocess.run([sys.executable, "-c", "import analytic_model, os; "
                           "print(os.environ['NUMBA_CACHE_DIR'])"], capture_output=True,
                          text=True, check=True, cwd=install,
                          env={**os.environ, "PYTHONPATH": str(install)})
    return done.stdout.strip()


def test_an_edited_source_gets_a_cache_of_its_own(tmp_path):
    """Truth: numba checks a cached function against its own file only; the integrator in
    fast.py would otherwise keep running equations.py's old force laws after an edit."""
    install = tmp_path / "install"
    for package in ("firetruck_core", "analytic_model"):
        shutil.copytree(ROOT / package, install / package,
                        ignore=shutil.ignore_patterns("__pycache__"))
    before = cache_dir(install)
    assert before == cache_dir(install)  # the same sources: the same cache
    equations = install / "analytic_model" / "equations.py"
    equations.write_text(equations.read_text() + "\n# an edit\n")
    after = cache_dir(install)
    assert after != before and Path(after).parent == Path(before).parent
    assert Path(after).is_relative_to(install / "analytic_model" / "__pycache__")
