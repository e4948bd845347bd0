"""What the docs and docstrings name exists: every dotted `compare.X.Y` and every source path
(`compare/engine/sweep.py`) written in the project's docs, docstrings and comments resolves
to a module, attribute or file of today's tree (truth: the tree and the imported package;
names of modules from before the layering, `compare.models` or `compare/verify.py`, are
what this catches)."""

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("compare", "firetruck_core", "analytic_model", "mbs_model")
DOTTED = re.compile(r"(?<![\w./-])(compare(?:\.[A-Za-z_]\w*)+)")
PATH = re.compile(r"(?<![\w./-])((?:%s)/[\w/]+\.py)\b" % "|".join(PACKAGES))


def _texts():
    for folder in (*PACKAGES, "tests", "benchmarks", "examples"):
        yield from sorted((ROOT / folder).rglob("*.py"))
    yield from sorted((ROOT / "docs").glob("*.md"))
    yield ROOT / "README.md"


def _resolves(dotted: str) -> bool:
    parts = dotted.rstrip(".").split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def _references():
    found = {}
    for path in _texts():
        if path == Path(__file__):
            continue
        text = path.read_text(encoding="utf-8")
        for pattern, kind in ((DOTTED, "name"), (PATH, "path")):
            for match in pattern.finditer(text):
                found.setdefault((kind, match.group(1)), path.relative_to(ROOT).as_posix())
    return found


def test_the_scan_finds_what_it_looks_for():
    """The patterns see both kinds of reference (and would see a stale one)."""
    assert DOTTED.findall("see `compare.engine.sweep.run_sweep` and compare.models.") == \
        ["compare.engine.sweep.run_sweep", "compare.models"]
    assert PATH.findall("(`compare/verify.py`, firetruck_core/road.py)") == \
        ["compare/verify.py", "firetruck_core/road.py"]
    assert not _resolves("compare.models") and _resolves("compare.engine.models.resolve")


@pytest.mark.parametrize("kind", ["name", "path"])
def test_every_reference_resolves(kind):
    stale = sorted(f"{where}: {ref}" for (k, ref), where in _references().items()
                   if k == kind and not (_resolves(ref) if kind == "name"
                                         else (ROOT / ref).exists()))
    assert not stale, stale


def test_the_tests_readme_names_every_test_file():
    """tests/README.md says which file tests which feature: every test file is in it, and
    every file it names exists."""
    text = (ROOT / "tests" / "README.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`(test_\w+\.py)`", text))
    present = {p.name for p in (ROOT / "tests").glob("test_*.py")}
    assert present - named == set(), sorted(present - named)
    assert named - present == set(), sorted(named - present)


def test_every_attribute_read_of_an_engine_module_exists():
    """`models.package(...)` read after `package` moved to `compare.engine.trucks` fails
    only when the line runs (a regeneration, long after the tests): every `ALIAS.NAME`
    where ALIAS is a module of compare.engine imported by `from compare.engine import ...`
    names an attribute the module has (truth: the imported modules)."""
    import ast

    missing = []
    for path in sorted((ROOT / "compare").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module == "compare.engine":
                for a in node.names:
                    aliases[a.asname or a.name] = importlib.import_module(
                        f"compare.engine.{a.name}")
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                    and node.value.id in aliases \
                    and not hasattr(aliases[node.value.id], node.attr):
                missing.append(f"{path.relative_to(ROOT)}:{node.lineno} "
                               f"{node.value.id}.{node.attr}")
    assert not missing, missing
