"""The teaching notebook's pages: its part 1 as a docs page (the cells tagged
"step-by-step" with their outputs), and the students' hand-out (each solution cell replaced
by the cell a student fills in, every output cleared)."""

from __future__ import annotations

COMMAND = "python -m compare.studies.teaching docs/"
STUDENT_COMMAND = "python -m compare.studies.teaching --student OUT.ipynb"
FIGURES = "teaching"  # folder beside teaching.md
MEASUREMENTS = "measurements.json"  # in FIGURES: what the notebook quotes
NOTEBOOK = "teaching.ipynb"  # beside teaching.md
STEP_PAGE = "mbs-step-by-step.md"  # beside teaching.md
STEP_TAG, VARIES_TAG, SOLUTION_TAG = "step-by-step", "varies", "solution"


def _tags(cell: dict) -> set[str]:
    return set(cell.get("metadata", {}).get("tags", []))


def _source(cell: dict) -> str:
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else source


def _text_outputs(cell: dict) -> list[str]:
    """A code cell's printed text and plain results (no images, no errors)."""
    out = []
    for o in cell.get("outputs", []):
        if o.get("output_type") == "stream" and o.get("name") == "stdout":
            out.append(_source({"source": o.get("text", "")}))
        elif o.get("output_type") == "execute_result":
            data = o.get("data", {})
            if "text/plain" in data and "image/png" not in data:
                out.append(_source({"source": data["text/plain"]}) + "\n")
    return out


def _images(cell: dict) -> list[str]:
    """A code cell's PNG outputs (base64 text)."""
    return [_source({"source": o["data"]["image/png"]}) for o in cell.get("outputs", [])
            if "image/png" in o.get("data", {})]


def step_by_step(notebook: dict) -> tuple[str, list[bytes]]:
    """Part 1 of the notebook as a markdown page, and the PNGs it shows (in order).

    The cells tagged STEP_TAG, in order: markdown as it is, code as a python block, its
    printed text as an indented block (not for a cell tagged VARIES_TAG: timings), its
    figures as FIGURES/step-by-step-K.png.
    """
    import base64

    lines = ["# A multibody model, step by step: the quarter car, then the truck", "",
             f"*Generated from [{NOTEBOOK}]({NOTEBOOK}) (its part 1, with the outputs of its "
             f"committed run) by `{COMMAND}`; do not edit by hand. Run the notebook to see "
             "it live, or read it here.*", ""]
    pngs: list[bytes] = []
    for cell in notebook["cells"]:
        if STEP_TAG not in _tags(cell):
            continue
        if cell["cell_type"] == "markdown":  # the part's own heading is the page's title
            text = "\n".join(line for line in _source(cell).splitlines()
                             if not line.startswith("## 1. "))
            lines += [text.strip("\n"), ""]
            continue
        lines += ["```python", _source(cell), "```", ""]
        if VARIES_TAG in _tags(cell):
            lines += ["(its output varies from run to run: see the notebook)", ""]
            continue
        for text in _text_outputs(cell):
            lines += ["    " + line for line in text.rstrip("\n").splitlines()]
            lines.append("")
        for image in _images(cell):
            pngs.append(base64.b64decode(image))
            lines += [f"![output]({FIGURES}/step-by-step-{len(pngs)}.png)", ""]
    return "\n".join(lines).rstrip("\n") + "\n", pngs


def student_version(notebook: dict) -> dict:
    """The hand-out: solution cells replaced by their `student` cells, markdown cells with a
    `student` text by that text (the lecturer's copy speaks of solutions, the hand-out not),
    all outputs cleared.

    Raises ValueError for a solution cell without a `student` cell (it would be handed out).
    """
    import copy

    out = copy.deepcopy(notebook)
    for i, cell in enumerate(out["cells"]):
        if cell["cell_type"] == "markdown" and cell.get("metadata", {}).get("student"):
            cell["source"] = cell["metadata"].pop("student")  # the hand-out's own words
        if SOLUTION_TAG in _tags(cell):
            student = cell.get("metadata", {}).get("student")
            if not student:
                raise ValueError(f"solution cell {i} has no 'student' cell in its metadata")
            cell["source"] = student
            cell["metadata"] = {k: v for k, v in cell["metadata"].items() if k != "student"}
            cell["metadata"]["tags"] = [t for t in _tags(cell) if t != SOLUTION_TAG] + ["exercise"]
        if cell["cell_type"] == "code":
            cell["outputs"], cell["execution_count"] = [], None
    return out


def execute(path, timeout: int = 900) -> dict:
    """Run the notebook at `path` top to bottom in a fresh kernel (working directory: its
    folder) and write it back with its outputs; returns it. An error in a cell raises
    (nbclient's CellExecutionError) and leaves the file as it was.

    Parameters
    ----------
    path : str or Path
    timeout : int
        Seconds a cell may take.

    Returns
    -------
    dict
        The executed notebook (nbformat's NotebookNode).

    Example
    -------
    >>> execute("docs/teaching.ipynb")   # doctest: +SKIP
    """
    from pathlib import Path

    import nbformat
    from nbclient import NotebookClient

    from firetruck_core.files import write_text

    path = Path(path)
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=timeout, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    write_text(path, nbformat.writes(nb) + "\n")
    return nb
