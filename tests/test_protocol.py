"""The model protocol: every model, the trucks included, is a model of one protocol; its
declared outputs are the store's columns and the report's words.

Truths used: the projectile's closed form (range v0² sin 2θ / g, apex (v0 sin θ)² / 2g,
flight time 2 v0 sin θ / g), checked against the store's numbers; the source tree itself
(which module names what); the trucks' own metrics (firetruck_core.metrics.METRICS).
"""

import ast
import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

import compare
from compare import api
from compare.engine import models
from compare.engine.protocol import Model, Outcome, evaluate
from firetruck_core.metrics import METRICS
from firetruck_core import OutputGrid
from firetruck_core import outputs as truck_outputs

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
SHORT = {"grid": OutputGrid(t_end=2.0)}


@pytest.fixture
def minimal(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    import minimal_model

    return minimal_model


def test_the_protocol_is_exported_and_runtime_checkable(minimal):
    assert compare.Model is Model and api.Model is Model and compare.Outcome is Outcome
    assert isinstance(minimal.model, Model)
    assert isinstance(models.Truck("analytic"), Model)
    assert not isinstance(object(), Model)


def test_api_all_equals_compare_all():
    assert sorted(api.__all__) == sorted(compare.__all__)


def test_the_trucks_declare_every_metric_with_its_unit():
    """The truck objects' outputs are METRICS, in order, each with its unit from the one
    table in firetruck_core (so a metric added there lands in the store)."""
    for name in models.MODELS:
        truck = models.resolve(name)
        assert list(truck.outputs) == list(METRICS)
        assert all(truck.outputs[m] == truck_outputs.unit(m) for m in METRICS)
        assert set(truck.nonnegative) == set(METRICS)


def test_a_mapping_of_outputs_is_an_outcome_and_bad_ones_fail():
    outputs = ("a", "b")
    good = Outcome.of_value({"a": 1.0, "b": -2.0}, outputs)
    assert good.ok and good.output == 1.0 and dict(good.values) == {"a": 1.0, "b": -2.0}
    assert "no 'b'" in Outcome.of_value({"a": 1.0}, outputs).reason
    assert "not one of its declared outputs" in Outcome.of_value(
        {"a": 1.0, "b": 2.0, "c": 3.0}, outputs).reason
    assert "not a finite number" in Outcome.of_value({"a": 1.0, "b": math.nan}, outputs).reason
    assert "declares 2 outputs" in Outcome.of_value(1.0, outputs).reason


def test_evaluate_checks_declared_nonnegative_outputs():
    class M:
        name, parameters = "m", {"x": 1.0}
        outputs = {"y": "m", "z": "s"}
        nonnegative = ("z",)

        def __call__(self, point):
            return {"y": -point["x"], "z": -1.0}

    wrapped = models.resolve(M())
    outcome = evaluate(wrapped, {"x": 1.0})
    assert not outcome.ok and "negative z" in outcome.reason


def _rows(directory):
    with open(Path(directory) / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_a_store_of_three_outputs_has_exactly_its_columns(minimal, tmp_path):
    result = compare.OAT(models=minimal.model, levels=[50, 100]).run(tmp_path / "s")
    rows = _rows(tmp_path / "s")
    header = list(rows[0])
    assert header == ["model", "param", "level_pct", "value", "range", "apex", "flight_time",
                      "status", "reason", "wall_s", "steps", "function_evaluations",
                      "error_estimate", "check"]
    for truck_column in ("kinematics", "rms", "rms_wk", "vdv_wk", "crest_wk", "peak"):
        assert truck_column not in header
    prov = json.loads((tmp_path / "s" / "provenance.json").read_text())
    assert prov["format"] == "compare oat store 4"
    assert prov["outputs"] == {"range": {"unit": "m", "nonnegative": False},
                               "apex": {"unit": "m", "nonnegative": False},
                               "flight_time": {"unit": "s", "nonnegative": False}}
    # the closed form, at the base point
    base = [r for r in rows if r["param"] == "v0" and r["level_pct"] == "100"][0]
    v0, angle, g = 20.0, 0.6, 9.81
    assert float(base["range"]) == pytest.approx(v0 ** 2 * math.sin(2 * angle) / g, rel=1e-12)
    assert float(base["apex"]) == pytest.approx((v0 * math.sin(angle)) ** 2 / (2 * g),
                                                rel=1e-12)
    assert result.outputs == ("range", "apex", "flight_time")


@pytest.mark.parametrize("output,unit", [("range", "m"), ("apex", "m"),
                                         ("flight_time", "s")])
def test_a_report_for_each_output_speaks_its_words(minimal, tmp_path, output, unit):
    compare.OAT(models=minimal.model, levels=[50, 75, 100]).run(tmp_path / "s")
    files = compare.write_report(tmp_path / "s", output)["files"]
    # (issue 29) each output's report has its own files, its figure named by the output
    suffix = "" if output == "range" else f"-{output}"
    assert files == [f"report{suffix}.md", f"report{suffix}.json", f"{output}.png",
                     f"si{suffix}.png"]
    assert all((tmp_path / "s" / f).is_file() for f in files)
    text = (tmp_path / "s" / files[0]).read_text()
    data = json.loads((tmp_path / "s" / files[1]).read_text())
    assert f"]({output}.png)" in text and f"](si{suffix}.png)" in text
    assert "RMS" not in text and "rms" not in text
    for truck_word in ("truck", "paper", "kinematics", "x_m"):
        assert truck_word not in text.lower(), truck_word
    assert f"`{output}`" in text and f"|{output}(p_i+1) - {output}(p_i)|" in text
    assert data["output"] == output and data["output_unit"] == unit and "paper" not in data
    assert "rms" not in json.dumps(data)


def test_a_sweep_of_the_minimal_model_from_the_command_line(tmp_path):
    env = {"PYTHONPATH": f"{EXAMPLES}:{ROOT}", "PATH": "/usr/bin:/bin"}
    out = tmp_path / "cli"
    done = subprocess.run([sys.executable, "-m", "compare", "sweep", "--model",
                           "minimal_model:model", "--levels", "50:150:50", "--output", "apex",
                           "--out", str(out)], capture_output=True, text=True, env=env,
                          cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "most sensitive by apex" in done.stdout and "RMS" not in done.stdout
    done = subprocess.run([sys.executable, "-m", "compare", "simulate", "--model",
                           "minimal_model:model", "--output", "flight_time", "--json"],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert data["output"] == "flight_time" and data["unit"] == "s"
    run = data["runs"]["minimal_model:model"]
    assert run["outputs"]["flight_time"] == pytest.approx(2 * 20.0 * math.sin(0.6) / 9.81)


def test_most_sensitive_says_the_set_it_reaches(minimal, tmp_path):
    """The flight time 2 v0 sin(angle) / g moves by about 1 % per 1 % step of v0 or g (SI
    about 1, set 3), never 2: no parameter reaches set 4, and the sentence says the highest
    set reached and the worst SI, not "set 4 membership 0.000"."""
    result = compare.OAT(models=minimal.model, levels=range(95, 106),
                         output="flight_time").run(tmp_path / "s")
    line = result.summary()
    assert "set 4 membership 0.000" not in line and "highest set 3" in line, line
    compare.write_report(tmp_path / "s", "flight_time")
    md = (tmp_path / "s" / "report-flight_time.md").read_text()
    assert "no step in set 4" in md and "set 4 membership 0.000" not in md


def test_the_trucks_store_every_metric(tmp_path):
    result = compare.OAT(params=["m"], levels=[50, 100], options=SHORT).run(tmp_path / "t")
    header = list(_rows(tmp_path / "t")[0])
    assert [c for c in header if c in METRICS] == list(METRICS)
    assert result.outputs == tuple(METRICS)
    for m in METRICS:
        compare.StudyResult(tmp_path / "t", output=m).indices()


def test_a_resume_after_the_model_source_changed_is_refused(tmp_path, monkeypatch):
    package = tmp_path / "mine"
    package.mkdir()
    source = package / "mymodel.py"
    source.write_text("parameters = {'x': 1.0}\n\ndef model(point):\n    return point['x']\n"
                      "model.parameters = parameters\n")
    monkeypatch.syspath_prepend(str(package))
    compare.OAT(models="mymodel:model", levels=[50, 100]).run(tmp_path / "s")
    prov = json.loads((tmp_path / "s" / "provenance.json").read_text())
    assert list(prov["settings"]["mymodel:model"]["sources"]) == ["mymodel.py"]
    source.write_text(source.read_text() + "# changed\n")
    env = {"PYTHONPATH": f"{package}:{ROOT}", "PATH": "/usr/bin:/bin"}
    done = subprocess.run([sys.executable, "-m", "compare", "sweep", "--model",
                           "mymodel:model", "--levels", "50:100:50", "--out",
                           str(tmp_path / "s")], capture_output=True, text=True, env=env,
                          cwd=tmp_path, timeout=300)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1
    assert "mymodel.py" in done.stderr and "changed" in done.stderr


# -- nobody but the registry asks whether a model is a truck ---------------------------

REGISTRY = {"compare/engine/models.py", "compare/engine/trucks.py",
            "compare/api.py"}  # the front door re-exports the registry's public names
TRUCK_STUDIES = "compare/studies/"
# The trucks' ladder (compare/engine/truck_rungs.py) is the trucks' own verification; the
# store's readers of formats 1-3 know the trucks' columns of those formats (TRUCK_MODELS).
TRUCK_NAMES = ("Truck", "TRUCKS", "compare.engine.trucks")


def _names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            found.add(node.id)
        elif isinstance(node, ast.Attribute):
            found.add(node.attr)
        elif isinstance(node, ast.ImportFrom):
            found.add(node.module or "")
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return found


def test_no_module_outside_the_registry_names_the_truck_classes():
    offending = []
    for path in sorted((ROOT / "compare").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel in REGISTRY or rel.startswith(TRUCK_STUDIES):
            continue
        names = _names(path)
        offending += [f"{rel} names {n}" for n in TRUCK_NAMES if n in names]
    assert not offending, offending


def test_the_checker_sees_a_truck_name(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("from compare.engine.models import Truck\nx = models.TRUCKS\n")
    assert {"Truck", "TRUCKS"} <= _names(f)


def test_a_model_of_yours_records_the_versions_of_what_it_imports():
    """The quarter car's MBS imports exudyn (its source says so): its record names it, and a
    study of it records exudyn's version (as a study of the trucks' MBS does)."""
    from compare.engine.provenance import study_versions
    from compare.engine.user_models import UserModel

    record = UserModel.load("quarter_car.mbs:model").record()
    assert "exudyn" in record["imports"]
    assert all(len(h) == 64 for h in record["sources"].values())
    versions = study_versions({"plan": {"models": ["quarter_car.mbs:model"]},
                               "settings": {"quarter_car.mbs:model": record}})
    assert "exudyn" in versions and versions["exudyn"]


def test_an_output_named_as_a_column_of_the_store_is_refused(tmp_path, monkeypatch):
    """One line, exit 2, before any run: an output called `status` would be two columns."""
    (tmp_path / "clash.py").write_text(
        "def model(p):\n    return {'status': p['x'], 'y': 1.0}\n"
        "model.parameters = {'x': 1.0}\nmodel.outputs = {'status': 'm', 'y': 's'}\n")
    env = {"PYTHONPATH": f"{tmp_path}:{ROOT}", "PATH": "/usr/bin:/bin"}
    for argv in (["sweep", "--levels", "50:100"], ["gsa", "--method", "morris"]):
        done = subprocess.run([sys.executable, "-m", "compare", *argv, "--model", "clash:model",
                               "--out", str(tmp_path / argv[0])], capture_output=True,
                              text=True, env=env, cwd=tmp_path, timeout=300)
        assert done.returncode == 2, done.stderr
        assert done.stderr.strip() == ("error: output 'status' has the name of another "
                                       "column of the store; rename it")
        assert not (tmp_path / argv[0]).exists()


def test_the_store_reads_of_each_model_whether_its_parameters_are_the_trucks(tmp_path):
    """(issue 29) The model object's record says whether its parameter set is the trucks'
    23 (`truck_parameters`); the store reads that, not the model's name, where the record
    holds it, and a store written before (the committed ones, formats 1-3) as it did.
    Truth: the records as written, and the committed stores."""
    from compare import store
    from compare.engine.plan import Plan
    from compare.store.record import Study, truck_parameters

    assert models.Truck("analytic").record()["truck_parameters"] is True
    mine = models.resolve("minimal_model:model")
    assert mine.record()["truck_parameters"] is False
    record = Plan(models=("analytic",), params=("m",), levels=(50, 100)).record()
    assert Study(record).trucks and store.table_of(record).trucks
    said = json.loads(json.dumps(record))
    said["settings"]["analytic"]["truck_parameters"] = False  # the record, not the name
    assert not Study(said).trucks and not store.table_of(said).trucks
    for old in ("format3-oat", "format3-global"):  # the committed stores of 2026-12-20
        provenance = store.read_provenance(ROOT / "tests" / "data" / old)
        assert "truck_parameters" not in provenance["settings"]["analytic"]
        assert Study(provenance).trucks and truck_parameters(provenance, "analytic")
    # a resume of a store written before the field: the same study
    stored = json.loads(json.dumps(record))
    del stored["settings"]["analytic"]["truck_parameters"]
    assert store.difference(stored, record) is None
    # a field that is no boolean is refused in one line
    directory = tmp_path / "s"
    compare.OAT(params=["m"], levels=[50, 100], options={"grid": OutputGrid(t_end=1.0)}).run(
        directory)
    prov = json.loads((directory / "provenance.json").read_text())
    assert prov["settings"]["analytic"]["truck_parameters"] is True
    prov["settings"]["analytic"]["truck_parameters"] = "yes"
    (directory / "provenance.json").write_text(json.dumps(prov))
    with pytest.raises(store.StoreError, match="settings.analytic.truck_parameters is a "
                                               "string, expected a boolean"):
        store.read_provenance(directory)
