"""docs/teaching.ipynb: a lecture committed with its outputs, that runs top to bottom on the
public API, whose quoted figures match the committed results they are read from, and whose
part 1 and hand-out are the pages the teaching study writes from it."""

import ast
import json
import re
import time
from pathlib import Path

import nbformat
import pandas as pd
import pytest
from nbclient import NotebookClient

import compare
import compare.api
import firetruck_core
from compare.studies import teaching, teaching_notebook

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
NOTEBOOK = DOCS / "teaching.ipynb"
# What a reader of the notebook may import: the project's public API, Exudyn (part 1
# builds multibody models with it), the quarter car's package, the usual stack, and the
# project's figure rules (compare.reports.figures: one place for colours, styles, dpi), and
# part 7's constrained worked pair (examples/pendulum_cart, put on sys.path by the set-up cell).
ALLOWED_MODULES = {"compare", "firetruck_core", "numpy", "matplotlib.pyplot", "pandas", "math",
                   "json", "sys", "time", "pathlib", "exudyn", "exudyn.itemInterface",
                   "scipy.integrate", "quarter_car", "quarter_car.system",
                   "compare.reports.figures", "pendulum_cart", "pendulum_cart.system",
                   "pendulum_cart.measure"}
PUBLIC = {"compare": set(compare.__all__) | {"api", "__file__"}, "api": set(compare.api.__all__),
          "firetruck_core": set(firetruck_core.__all__)}
EXERCISES = 5
# The reproduction's figures the notebook used to type in by hand (stale since).
STALE = ("0.267", "0.272", "0.143")


def code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def python_of(cell) -> str:
    """The cell's source without IPython magics (`%matplotlib inline`)."""
    return "\n".join(line for line in cell.source.splitlines() if not line.startswith("%"))


def tagged(nb, tag):
    return [c for c in nb.cells if tag in c.metadata.get("tags", [])]


def stream_text(cells) -> str:
    return "".join(o.text for c in cells if c.cell_type == "code" for o in c.outputs
                   if o.output_type == "stream")


@pytest.fixture(scope="module")
def nb():
    return nbformat.read(NOTEBOOK, as_version=4)


def test_committed_with_outputs_and_without_errors(nb):
    for i, cell in enumerate(code_cells(nb)):
        assert cell.execution_count == i + 1, f"code cell {i + 1} not run in order"
        assert not any(o.output_type == "error" for o in cell.outputs), cell.source
    outputs = [o for c in code_cells(nb) for o in c.outputs]
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 9  # the figures
    text = stream_text(nb.cells)
    for k in range(1, EXERCISES + 1):  # the solutions pass their own checks
        assert f"exercise {k}: correct" in text, f"exercise {k}"


def test_only_the_public_api(nb):
    used = {"compare": set(), "api": set(), "firetruck_core": set()}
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
    assert {"ladder", "modes"} <= used["compare"]


def test_a_lecture_goals_parts_exercises_summary(nb):
    headings = [line for c in nb.cells if c.cell_type == "markdown"
                for line in c.source.splitlines() if line.startswith("#")]
    text = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    assert "**Goals.**" in text and "**Plan** (minutes)" in text
    parts = [h for h in headings if re.match(r"## \d\. ", h)]
    assert [h.split()[1] for h in parts] == [f"{k}." for k in range(1, 9)], parts
    assert "## Summary" in headings
    assert sum(h.startswith("### Exercise ") for h in headings) == EXERCISES
    # the plan's minutes add up to the 90-minute session
    plan = re.search(r"\*\*Plan\*\* \(minutes\):(.*?)\n\n", text, re.S)[1]
    assert sum(int(m) for m in re.findall(r"\((\d+)\)", plan)) == 90


def names_assigned(source: str) -> set[str]:
    """The names a cell's top-level code assigns (tuple targets included)."""
    return {t.id for node in ast.parse(source).body if isinstance(node, ast.Assign)
            for target in node.targets for t in ast.walk(target) if isinstance(t, ast.Name)}


def test_every_exercise_has_a_solution_a_hand_out_cell_and_a_check(nb):
    solutions = tagged(nb, teaching_notebook.SOLUTION_TAG)
    assert len(solutions) == EXERCISES
    for cell in solutions:
        student = cell.metadata.get("student", "")
        assert "..." in student and "SOLUTION" not in student
        # the hand-out cell assigns what the solution assigns and the check reads
        assigned, solved = names_assigned(student), names_assigned(cell.source)
        assert assigned and assigned <= solved, (assigned, solved)
        after = nb.cells[nb.cells.index(cell) + 1]
        assert after.cell_type == "code" and "check(" in after.source
        assert "answered(" in after.source  # a hand-out cell not filled in says so
    hand_out = teaching_notebook.student_version(json.loads(NOTEBOOK.read_text(encoding="utf-8")))
    assert not any("SOLUTION" in teaching_notebook._source(c) for c in hand_out["cells"])
    assert all(c["outputs"] == [] and c["execution_count"] is None
               for c in hand_out["cells"] if c["cell_type"] == "code")
    assert len(hand_out["cells"]) == len(nb.cells)


def test_hand_out_command_writes_it(tmp_path):
    out = tmp_path / "handout.ipynb"
    assert teaching.main(["--student", str(out)]) == 0
    hand_out = nbformat.read(out, as_version=4)  # a valid notebook
    assert sum("exercise" in c.metadata.get("tags", []) for c in hand_out.cells) == EXERCISES
    assert teaching.main(["--student"]) == 2


def test_step_by_step_page_is_the_notebooks_part_1():
    notebook = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    page, pngs = teaching_notebook.step_by_step(notebook)
    assert (DOCS / teaching.STEP_PAGE).read_text(encoding="utf-8") == page, \
        f"docs/{teaching.STEP_PAGE} is stale: run {teaching.COMMAND}"
    for k, png in enumerate(pngs, 1):
        assert (DOCS / teaching.FIGURES / f"step-by-step-{k}.png").read_bytes() == png
    assert not (DOCS / teaching.FIGURES / f"step-by-step-{len(pngs) + 1}.png").exists()
    # the page holds the whole build: nodes, bodies, markers, connectors, the truck
    for item in ("Node1D", "ObjectMass1D", "MarkerNodeCoordinate",
                 "ObjectConnectorCoordinateSpringDamper", "springForceUserFunction",
                 "NodeRigidBody2D", "MarkerBodyPosition", "ObjectConnectorCartesianSpringDamper",
                 "def build_truck", 'compare.simulate("analytic", kinematics="exact"'):
        assert item in page, item


# --- the figures the notebook quotes, against their sources ---------------------------

def expected_quotes() -> dict[str, str]:
    """The figures of the "quoted" cell, read here from the same committed files."""
    measured = json.loads((DOCS / "teaching" / "measurements.json").read_text())
    repro = json.loads((DOCS / "reproduction" / "reproduction.json").read_text())
    gravity = json.loads((DOCS / "reproduction-gravity" / "reproduction.json").read_text())
    store = pd.read_csv(DOCS / "reproduction" / "study" / "results.csv")
    ok = store[store.status == "ok"]
    lines, walls = measured["lines"], measured["walls"]
    out = {
        "lines: analytic model (equations)": str(lines["analytic model"]),
        "lines: analytic solver": str(lines["analytic solver"]),
        "lines: MBS model (items, laws, road windows)": str(lines["mbs model"]),
        "lines: MBS solving and checking": str(lines["mbs solver"]),
        "one 50 s run, analytic default [s]": f"{walls['analytic small-angle']:.3f}",
        "one 50 s run, MBS default, checked [s]": f"{walls['mbs (checked: h and 2h)']:.3f}",
        "one 50 s run, MBS unchecked [s]": f"{walls['mbs one run at h']:.3f}",
        "one 50 s run, MBS Python user functions [s]":
            f"{walls['mbs one run at h, Python user functions']:.3f}",
        "study: median run, analytic [s]": f"{ok[ok.model == 'analytic'].wall_s.median():.3f}",
        "study: median run, MBS [s]": f"{ok[ok.model == 'mbs'].wall_s.median():.3f}",
        "study: all runs, analytic [min]":
            f"{store[store.model == 'analytic'].wall_s.sum() / 60:.1f}",
        "study: all runs, MBS [min]": f"{store[store.model == 'mbs'].wall_s.sum() / 60:.1f}",
        "distance to Table 2, analytic": f"{repro['distance']['analytic']:.3f}",
        "distance to Table 2, MBS": f"{repro['distance']['mbs']:.3f}",
        "distance to Table 2, analytic with gravity": f"{gravity['distance']['analytic']:.3f}",
    }
    for label, value in repro["baselines"].items():
        out[f"distance of a table that ignores the truck: {label}"] = f"{value:.3f}"
    return out


def quoted_in(nb) -> dict[str, str]:
    """name -> value as the committed "quoted" cell printed them."""
    (cell,) = tagged(nb, "quoted")
    rows = {}
    for line in stream_text([cell]).splitlines()[1:]:
        name, value, _source = re.fullmatch(r"(.+?)\s{2,}(\S+)\s{3}(\S+)", line).groups()
        rows[name] = value
    return rows


def test_quoted_figures_match_their_committed_sources(nb):
    quoted, expected = quoted_in(nb), expected_quotes()
    assert set(quoted) == set(expected)
    stale = {k: (quoted[k], expected[k]) for k in expected if quoted[k] != expected[k]}
    assert not stale, f"re-run the notebook: quoted (as committed) vs the source now: {stale}"
    measured = json.loads((DOCS / "teaching" / "measurements.json").read_text())
    assert measured["revision"] and not measured["revision"].endswith("+dirty")


def test_speed_curve_peaks_quoted_match_the_stores(nb):
    """The cell that sets the study's speed curve against the modes: its peaks against the
    committed study stores they are read from."""
    (cell,) = tagged(nb, "quoted-speed")
    text = stream_text([cell])
    for folder in ("reproduction", "reproduction-gravity"):
        runs = pd.read_csv(DOCS / folder / "study" / "results.csv")
        v = runs[(runs.param == "v") & (runs.model == "analytic") & (runs.status == "ok")]
        assert f"docs/{folder}: the speed curve peaks at v = {v.loc[v.rms.idxmax(), 'value']:g} " \
            "km/h" in text, (folder, text)


def test_check_cells_hint_first_and_answer_once_right(nb, capsys):
    """A check on "not yet" prints its hint and not the answer; once right, the answer. The
    ladder tables (which give the answer away) print only when right."""
    setup = ast.parse(python_of(code_cells(nb)[0]))
    (check,) = [n for n in setup.body if isinstance(n, ast.FunctionDef) and n.name == "check"]
    namespace = {}
    exec(compile(ast.Module(body=[check], type_ignores=[]), "<setup>", "exec"), namespace)
    namespace["check"]("exercise 9", False, "HINT", "ANSWER")
    namespace["check"]("exercise 9", True, "HINT", "ANSWER")
    wrong, right = capsys.readouterr().out.splitlines()
    assert "not yet" in wrong and "HINT" in wrong and "ANSWER" not in wrong
    assert "correct" in right and "ANSWER" in right and "HINT" not in right
    for k in (0, 1):
        after = nb.cells[nb.cells.index(tagged(nb, teaching_notebook.SOLUTION_TAG)[k]) + 1]
        assert "if right:" in after.source and "to_pandas()" in after.source


def test_constrained_pair_part_quotes_its_committed_measurements(nb):
    """Part 7 (the pendulum on a cart): what it measures live agrees with what it reads
    from examples/pendulum_cart/measured.json (truth: that file, which
    `python -m pendulum_cart.measure` writes); the ladder on the pair passes every rung and
    has an order rung for each model; the DAE has 6 coordinates and 4 joint equations."""
    measured = json.loads((ROOT / "examples/pendulum_cart/measured.json").read_text())
    text = stream_text(nb.cells)
    assert "Exudyn: 6 coordinates" in text and "4 joint equations" in text
    drift = measured["drift"]
    for name, key in (("ODE, minimal coordinates", "ode_rk45"),
                      ("Exudyn, redundant coordinates", "mbs_index2")):
        assert f"{name}: largest |E / E(0) - 1| = {drift[key]['energy']:.2e}" in text
    orders = measured["orders"]["mbs_index2"]["observed"]
    assert f"mbs_index2 measured now: { {k: round(v, 3) for k, v in orders.items()} }" in text
    assert measured["runaway"]["mbs_index3_rho1"]["at_20s"] in text
    (cell,) = [c for c in code_cells(nb) if c.source.startswith("pc_ladder = compare.ladder(")]
    table = next(o for o in cell.outputs if o.output_type == "execute_result")
    # the first block of the printed frame: index, model, rung, passed, measured
    block = table["data"]["text/plain"].split("\n\n")[0]
    rows = [line.split() for line in block.splitlines()[1:]]
    assert len(rows) >= 5 and all(row[3] == "True" for row in rows), rows
    assert sorted(row[1] for row in rows if row[2] == "order") == [
        "pendulum_cart.mbs:model", "pendulum_cart.ode:model"]


def test_the_prose_types_no_result(nb):
    """The comparison's prose names no figure: the cell above it prints them."""
    (quoted,) = tagged(nb, "quoted")
    after = nb.cells[nb.cells.index(quoted):]
    for cell in after:
        if cell.cell_type == "markdown":
            assert not re.search(r"\d\.\d", cell.source), cell.source
    markdown = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    assert not any(number in markdown for number in STALE)


def test_generated_page_comes_from_a_clean_tree():
    page = (DOCS / "teaching.md").read_text(encoding="utf-8")
    revision = re.search(r"git ([0-9a-f]{40}\S*),", page)
    assert revision and not revision[1].endswith("+dirty"), "regenerate from a clean tree"
    assert teaching.COMMAND in page
    assert "## 7. Teach from it" in page


@pytest.mark.slow
def test_runs_top_to_bottom_and_its_claims_hold(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # the studies' temporary stores go here
    nb = nbformat.read(NOTEBOOK, as_version=4)
    start = time.perf_counter()
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    wall = time.perf_counter() - start
    print(f"docs/teaching.ipynb ran in {wall:.0f} s")
    text = stream_text(nb.cells)
    # part 2: the modelling difference about 2.5e-4, the numerical one far below it
    kinematics = float(re.search(r"kinematics: .*?([0-9.]+e[-+][0-9]+) relative", text)[1])
    numerics = float(re.search(r"numerics: .*?([0-9.]+e[-+][0-9]+) relative", text)[1])
    assert 1e-4 < kinematics < 1e-3 and numerics < 1e-6
    # part 1: our builds agree with the ODEs, and with the production model to round-off
    assert float(re.search(r"relative RMS difference\s+([0-9.e+-]+)", text)[1]) < 1e-6
    assert float(re.search(r"ours vs production: ([0-9.e+-]+)", text)[1]) < 1e-9
    for k in range(1, EXERCISES + 1):
        assert f"exercise {k}: correct" in text, text
    assert quoted_in(nb) == expected_quotes()
    assert wall < 300  # about a minute here; CI has the same two cores
