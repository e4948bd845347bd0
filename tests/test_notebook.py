"""docs/teaching.ipynb: committed with its outputs, only the public API, runs top to bottom."""

import ast
import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

import compare
import firetruck_core

NOTEBOOK = Path(__file__).resolve().parent.parent / "docs" / "teaching.ipynb"
# What a reader of the notebook may import: the project's public API and the usual stack.
ALLOWED_MODULES = {"compare", "firetruck_core", "numpy", "matplotlib.pyplot", "pandas"}
PUBLIC = {"compare": set(compare.__all__), "firetruck_core": set(firetruck_core.__all__)}


def code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def python_of(cell) -> str:
    """The cell's source without IPython magics (`%matplotlib inline`)."""
    return "\n".join(line for line in cell.source.splitlines() if not line.startswith("%"))


def test_committed_with_outputs_and_without_errors():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    for i, cell in enumerate(code_cells(nb)):
        assert cell.execution_count == i + 1, f"code cell {i + 1} not run in order"
        assert not any(o.output_type == "error" for o in cell.outputs), cell.source
    outputs = [o for c in code_cells(nb) for o in c.outputs]
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 4  # the figures


def test_only_the_public_api():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    used = {"compare": set(), "firetruck_core": set()}
    for cell in code_cells(nb):
        for node in ast.walk(ast.parse(python_of(cell))):
            if isinstance(node, ast.Import):
                assert {a.name for a in node.names} <= ALLOWED_MODULES, cell.source
            elif isinstance(node, ast.ImportFrom):
                assert node.module in ALLOWED_MODULES, cell.source
                if node.module in used:
                    used[node.module] |= {a.name for a in node.names}
            elif (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                  and node.value.id in used):
                used[node.value.id].add(node.attr)
    for package, names in used.items():
        assert names <= PUBLIC[package], f"{package}: not public: {names - PUBLIC[package]}"
    assert {"simulate", "verification_ladder", "OAT"} <= used["compare"]


@pytest.mark.slow
def test_runs_top_to_bottom_and_its_claims_hold(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # the studies' temporary stores go here
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "\n".join(o.text for c in code_cells(nb) for o in c.outputs
                     if o.output_type == "stream")
    # section 3: the modelling difference about 2.5e-4, the numerical one far below it
    kinematics = float(re.search(r"kinematics: .*?([0-9.]+e[-+][0-9]+) relative", text)[1])
    numerics = float(re.search(r"numerics: .*?([0-9.]+e[-+][0-9]+) relative", text)[1])
    assert 1e-4 < kinematics < 1e-3 and numerics < 1e-6
    assert any("image/png" in o.get("data", {}) for c in code_cells(nb) for o in c.outputs)
