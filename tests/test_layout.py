"""The package layout the design promises: who may import whom (checked on the source).

Top level: a shared core, two models that never import each other, one engine. Inside the
engine, layers: cli -> studies -> api -> reports | engine -> store -> analysis; a layer
imports only layers below it (reports and engine never each other), and only the engine
imports the model packages. `compare/errors.py` (the engine's errors) is a leaf every layer
may import: it imports nothing of compare.
"""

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

# layer of compare -> the parts of compare it may import (besides itself)
LAYERS = {
    "analysis": set(),
    "store": {"analysis"},
    "engine": {"store", "analysis"},
    "reports": {"store", "analysis"},
    "api": {"reports", "engine", "store", "analysis"},
    "studies": {"api", "reports", "engine", "store", "analysis"},
    "cli": {"api", "studies"},
}
MODELS = {"analytic_model", "mbs_model"}
TOP_LEVEL = {"__init__.py", "__main__.py", "api.py", "errors.py"}
LEAVES = {"errors"}  # modules of compare every layer may import, which import none of it


def imports(path: Path) -> set[str]:
    """Dotted names of the modules a file imports (absolute imports; relative ones resolved
    against the file's package)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    inside = path.is_relative_to(ROOT)
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1]) if inside else ""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            names.add(module)
            names.update(f"{module}.{a.name}" for a in node.names)
    return names


def imported_packages(path: Path) -> set[str]:
    return {n.split(".")[0] for n in imports(path) if n}


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_nothing_it_must_not(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"no source files found for {package}"
    offending = {f"{f.relative_to(ROOT)} imports {name}"
                 for f in files for name in imported_packages(f) & FORBIDDEN[package]}
    assert not offending, sorted(offending)


def layer_of(path: Path) -> str:
    parts = path.relative_to(ROOT / "compare").parts
    return parts[0] if len(parts) > 1 else Path(parts[0]).stem


@pytest.mark.parametrize("layer", sorted(LAYERS))
def test_each_layer_of_compare_imports_only_the_layers_below(layer):
    where = ROOT / "compare" / layer
    files = sorted(where.rglob("*.py")) if where.is_dir() else [where.with_suffix(".py")]
    offending = set()
    for f in files:
        for name in imports(f):
            parts = name.split(".")
            if parts[0] in MODELS and layer != "engine":
                offending.add(f"{f.relative_to(ROOT)} imports the model package {parts[0]}")
            if parts[0] == "compare" and len(parts) > 1:
                target = parts[1]
                if target in LAYERS and target != layer and target not in LAYERS[layer] \
                        and target not in LEAVES:
                    offending.add(f"{f.relative_to(ROOT)} imports compare.{target}")
    assert not offending, sorted(offending)


def test_the_errors_module_is_a_leaf():
    """compare/errors.py imports nothing of compare: every layer may import it."""
    names = imports(ROOT / "compare" / "errors.py")
    assert not [n for n in names if n.split(".")[0] == "compare"], sorted(names)


def test_compare_top_level_holds_only_the_front_door():
    top = {p.name for p in (ROOT / "compare").iterdir() if p.suffix == ".py"}
    assert top <= TOP_LEVEL, sorted(top - TOP_LEVEL)
    packages = {p.name for p in (ROOT / "compare").iterdir()
                if p.is_dir() and (p / "__init__.py").exists()}
    assert packages == set(LAYERS) - {"api"}, sorted(packages)


# The project's own packages: what the layout is about (a .venv/ or build/ in the clone, with
# other people's import circles, is not the project).
PROJECT_PACKAGES = ("firetruck_core", "analytic_model", "mbs_model", "compare")


def _module_graph(root: Path = ROOT) -> dict[str, set[str]]:
    modules = {}
    for f in (f for package in PROJECT_PACKAGES for f in (root / package).rglob("*.py")):
        name = ".".join(f.relative_to(root).with_suffix("").parts)
        modules[name.removesuffix(".__init__")] = f
    graph = {}
    for name, f in modules.items():
        targets = set()
        for imported in imports(f):
            while imported and imported not in modules:
                imported = imported.rpartition(".")[0]
            if imported and imported != name:
                targets.add(imported)
        graph[name] = targets
    return graph


def test_no_import_circle_between_modules():
    """Every module-level or lazy import counts: a circle is a circle."""
    graph = _module_graph()
    state, circles = {}, []

    def visit(node, path):
        state[node] = "open"
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                circles.append(path[path.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    # a package's __init__ re-exporting its own modules is not a circle of the design
    circles = [c for c in circles if not all(m.startswith(c[0].rpartition(".")[0] or c[0])
                                             and (m == c[0] or m.startswith(c[0] + "."))
                                             for m in c)]
    assert not circles, circles


def test_the_module_graph_reads_the_project_only(tmp_path):
    """A clone with its virtual environment in .venv/ (IPython's and PIL's own import
    circles there): the graph holds the project's modules and nothing else."""
    (tmp_path / "compare").mkdir()
    (tmp_path / "compare" / "__init__.py").write_text("")
    (tmp_path / "compare" / "api.py").write_text("import compare\n")
    site = tmp_path / ".venv" / "lib" / "python3.11" / "site-packages"
    site.mkdir(parents=True)
    (site / "a.py").write_text("import b\n")
    (site / "b.py").write_text("import a\n")
    assert set(_module_graph(tmp_path)) == {"compare", "compare.api"}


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
