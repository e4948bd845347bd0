"""Every teaching page from a clean tree, by one command:

    python -m compare.studies.teaching docs/

measures, draws, writes docs/teaching.md and docs/teaching/measurements.json, the free-body
sketches, the modes' equivalent-linear damping (docs/modes/equivalent-linear.json), the
lecture and tutorial plans (docs/teaching-plan.md), the tutorial notebook, runs both
notebooks on them, and writes the lecture's part 1 as docs/mbs-step-by-step.md.
`regenerate(Path("docs"))` is the function a regenerate-everything command calls.
"""

from __future__ import annotations

import json
from pathlib import Path

from firetruck_core import nominal
from firetruck_core.files import write_text
from firetruck_core.jsonio import jsonable, null_nonfinite


def _json(path: Path, data) -> Path:
    write_text(path, json.dumps(jsonable(data, null_nonfinite), indent=1) + "\n")
    return path


def regenerate(out: Path, run_notebooks: bool = True) -> list[Path]:
    """Every teaching page into the docs folder `out`; returns the files written.

    Parameters
    ----------
    out : Path
        The docs folder.
    run_notebooks : bool
        Execute the notebooks in place (their outputs quote the files just written).

    Returns
    -------
    list of Path

    Example
    -------
    >>> regenerate(Path("docs"))   # doctest: +SKIP
    """
    from compare.studies import (teaching, teaching_modes, teaching_sketch, workshop,
                                 workshop_notebook)
    from compare.studies.teaching_figures import figures
    from compare.studies.teaching_measure import measure
    from compare.studies.teaching_notebook import execute

    out = Path(out)
    m = measure()
    pngs = figures(m, out / teaching.FIGURES)
    written = [out / teaching.FIGURES / name for name in pngs]
    written += teaching_sketch.write(out / teaching.FIGURES, nominal())
    written.append(_json(out / "modes" / "equivalent-linear.json",
                         teaching_modes.equivalent_linear()))
    write_text(out / "teaching.md", teaching.document(m, pngs))
    written.append(out / "teaching.md")
    written.append(_json(out / teaching.FIGURES / teaching.MEASUREMENTS,
                         teaching.measurements(m)))
    written += workshop_notebook.write(out)
    if run_notebooks:
        for name in (teaching.NOTEBOOK, workshop.NOTEBOOK):
            execute(out / name)
            written.append(out / name)
    written.append(teaching.write_step_by_step(out))
    return written
