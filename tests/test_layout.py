"""The package layout the design promises: who may import whom (checked on the source)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# package -> top-level packages of this project it must never import
FORBIDDEN = {
    "firetruck_core": {"analytic_model", "mbs_model", "compare"},
    "analytic_model": {"mbs_model", "compare"},
    "mbs_model": {"analytic_model", "compare"},  # the MBS is an independent implementation
}


def imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_nothing_it_must_not(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"no source files found for {package}"
    offending = {f"{f.relative_to(ROOT)} imports {name}"
                 for f in files for name in imported_packages(f) & FORBIDDEN[package]}
    assert not offending, sorted(offending)


def test_the_checker_sees_imports_inside_functions(tmp_path):
    source = tmp_path / "m.py"
    source.write_text("def f():\n    from analytic_model.equations import x\n    import compare\n")
    assert {"analytic_model", "compare"} <= imported_packages(source)


def test_the_store_is_built_of_short_functions():
    """load_rows and validate_provenance were 69 and 63 lines: none of the store's functions
    is longer than 60."""
    lengths = {f"{path.name}:{node.name}": node.end_lineno - node.lineno + 1
               for path in sorted((ROOT / "compare" / "store").glob("*.py"))
               for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
               if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))}
    assert "rows.py:load_rows" in lengths and "record.py:validate_provenance" in lengths
    assert max(lengths.values()) <= 60, {k: n for k, n in lengths.items() if n > 60}
