"""The teaching material's claims against their sources: the figure rules on every committed
PNG, the numbers teaching.md and modes.md quote against the files they come from, the
tutorial's checks (each fails on a wrong build, passes on the reference), the hand-out's
words, the free-body sketches, the equivalent-linear damping's closed form."""

import json
import math
import re
import struct
from pathlib import Path
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from compare.engine.verification import Ladder  # noqa: E402
from compare.engine.rungs import Rung  # noqa: E402
from compare.reports import figures  # noqa: E402
from compare.studies import (animation, teaching_modes, teaching_notebook,  # noqa: E402
                             teaching_sketch, workshop, workshop_notebook)

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def png_size_and_dpi(path: Path) -> tuple[int, int, float | None]:
    """(width, height, dpi) from a PNG's IHDR and pHYs chunks (None: no pHYs)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    width, height = struct.unpack(">II", data[16:24])
    i, dpi = 8, None
    while i < len(data):
        n, kind = struct.unpack(">I", data[i:i + 4])[0], data[i + 4:i + 8]
        if kind == b"pHYs":
            x, _, unit = struct.unpack(">IIB", data[i + 8:i + 17])
            dpi = x * 0.0254 if unit == 1 else None
        if kind == b"IDAT":
            break
        i += 12 + n
    return width, height, dpi


PNGS = sorted(DOCS.rglob("*.png"))


@pytest.mark.parametrize("path", PNGS, ids=[str(p.relative_to(DOCS)) for p in PNGS])
def test_every_committed_png_follows_the_figure_rules(path):
    """The rules of compare.reports.figures: >= DPI dots per inch, >= MIN_ASPECT tall."""
    width, height, dpi = png_size_and_dpi(path)
    assert dpi is not None and dpi >= figures.DPI - 0.5, f"{path}: {dpi} dpi"
    assert height >= figures.MIN_ASPECT * width, f"{path}: {width} x {height} px, a strip"


def test_the_rules_refuse_a_strip_and_a_low_dpi(tmp_path):
    from matplotlib.figure import Figure

    with pytest.raises(ValueError, match="as tall as it is wide"):
        figures.save(Figure(figsize=(13, 2.8)), tmp_path / "strip.png")
    with pytest.raises(ValueError, match="dpi"):
        figures.save(Figure(figsize=(6, 4)), tmp_path / "coarse.png", dpi=90)
    assert png_size_and_dpi(figures.save(Figure(figsize=(6, 4)), tmp_path / "ok.png")) \
        == (900, 600, pytest.approx(150, abs=0.5))


def test_the_animation_takes_dpi_and_size_and_refuses_a_strip():
    assert animation.parse_size("12.8x7.2") == (12.8, 7.2)
    animation.check_picture(150, (12.8, 7.2))
    for dpi, size, option in ((20, (6.4, 4), "dpi"), (150, (12.8, 2.0), "size"),
                              (float("nan"), (6.4, 4), "dpi"), (80, (float("nan"), 4), "size")):
        with pytest.raises(ValueError, match=option):
            animation.check_picture(dpi, size)
    with pytest.raises(ValueError, match="--size"):
        animation.parse_size("big")


# --- the numbers the pages quote, against the files they come from --------------------

def _measurements() -> dict:
    return json.loads((DOCS / "teaching" / "measurements.json").read_text())


def test_teaching_md_ladder_tables_are_the_measured_ladders():
    """teaching.md section 5, row by row, against measurements.json (written together)."""
    page = (DOCS / "teaching.md").read_text()
    measured = _measurements()["ladder"]
    for model, rungs in measured.items():
        block = page.split(f"**{model}** (")[1].split("\n\n", 2)[1]
        rows = [line.split(" | ") for line in block.splitlines()[2:]]
        assert len(rows) == len(rungs), model
        for row, rung in zip(rows, rungs):
            assert row[0].endswith(rung["rung"]) and row[1] == f"{rung['measured']:.3g}", \
                (model, row, rung)
            assert row[2].endswith(f"{rung['tolerance']:.3g}")


def test_teaching_md_costs_and_factor_are_the_measured_ones():
    page = (DOCS / "teaching.md").read_text()
    m = _measurements()
    walls = m["walls"]
    for key in ("analytic small-angle", "mbs (checked: h and 2h)", "mbs one run at h",
                "mbs one run at h, Python user functions"):
        assert f"{walls[key]:.3f} s" in page, key
    factor = walls["mbs one run at h, Python user functions"] / walls["mbs one run at h"]
    assert m["python_over_symbolic"] == pytest.approx(factor)
    quoted = re.findall(r"symbolic ones are ([0-9.]+)x faster", page)
    assert quoted == [f"{factor:.1f}"], quoted


def test_modes_md_equivalent_linear_table_is_the_json():
    """docs/modes.md's equivalent-linear table against docs/modes/equivalent-linear.json."""
    data = json.loads((DOCS / "modes" / "equivalent-linear.json").read_text())
    page = (DOCS / "modes.md").read_text()
    for k, name in enumerate(data["nominal"]["names"]):
        row = (f"| {name} | {data['nominal']['frequencies_hz'][k]:.3f} | "
               f"{data['nominal']['damping_ratios'][k]:.4f} | "
               f"{data['nominal']['damped_frequencies_hz'][k]:.3f} | "
               f"{data['equivalent_linear']['damping_ratios'][k]:.3f} | "
               f"{data['equivalent_linear']['damped_frequencies_hz'][k]:.3f} |")
        assert row in page, row
    for side in ("front", "rear"):
        assert f"{data['c_eq'][side]:.0f} N s/m" in page
        assert f"{data['velocity_amplitude_m_s'][side]:.3f} m/s" in page


def test_modes_md_speed_curve_peaks_are_the_stores():
    """The speed-curve peaks modes.md quotes, against the committed study stores."""
    import pandas as pd

    page = (DOCS / "modes.md").read_text()
    for folder in ("reproduction", "reproduction-gravity"):
        runs = pd.read_csv(DOCS / folder / "study" / "results.csv")
        v = runs[(runs.param == "v") & (runs.model == "analytic") & (runs.status == "ok")]
        peak = v.loc[v.rms.idxmax(), "value"]
        assert f"`docs/{folder}`: the peak is at {peak:g} km/h ({peak / 3.6 / 20:.2f} Hz)" \
            in page, folder


def test_equal_energy_factor_against_its_closed_form():
    """(1/pi) integral |cos|^(d+1): 1 for d = 1 (a linear damper), 8 / (3 pi) for d = 2."""
    assert teaching_modes.equal_energy_factor(1.0) == pytest.approx(1.0, rel=1e-12)
    assert teaching_modes.equal_energy_factor(2.0) == pytest.approx(8 / (3 * math.pi), rel=1e-10)


def test_the_inventory_names_the_loads_and_what_uses_marker_7():
    page = (DOCS / "teaching.md").read_text()
    assert "| object 0 | Ground | the fixed frame" in page and ", at x = 0 m" not in page
    assert re.search(r"\| marker 7 \| NodeCoordinate \| node 1, coordinate 1; used by load 0 \|",
                     page)
    assert re.search(r"\| load 0 \| Coordinate \| marker 7, load = -7\d+ N \|", page)
    assert "Marker 7 is the body node's coordinate 1" in page


# --- the ladder's table: a model column, no rung twice ----------------------------------

def test_ladder_table_names_the_model_of_each_rung():
    models = [SimpleNamespace(name="ref:model"), SimpleNamespace(name="ref:model2")]
    rungs = [Rung("agreement", 0.1, 1e-4, False, "ref:model2 against ref:model at 3 points"),
             Rung("self-convergence", 0.0, 1e-6, True, "ref:model: accuracy 1 -> 0.1"),
             Rung("self-convergence", 0.0, 1e-6, True, "ref:model2: accuracy 1 -> 0.1")]
    table = Ladder(models=models, params=None, rungs=rungs, wall_s=0.0).to_pandas()
    assert list(table.model) == ["ref:model2", "ref:model", "ref:model2"]
    assert not table.duplicated(["model", "rung"]).any()


# --- the tutorial's checks: fail on a wrong build, pass on the reference ----------------

def _cells(nb: dict, tag: str | None = None) -> list[str]:
    return [teaching_notebook._source(c) for c in nb["cells"] if c["cell_type"] == "code"
            and (tag is None or tag in teaching_notebook._tags(c))]


@pytest.fixture(scope="module")
def reference():
    """The tutorial's set-up and solution cells run here: the reference builds."""
    nb = workshop_notebook.notebook()
    namespace: dict = {}
    for source in _cells(nb)[:1] + _cells(nb, "solution"):
        exec(compile(source, "<tutorial>", "exec"), namespace)
    return namespace


def test_tire_damping_check(reference):
    r = reference
    assert workshop.check_tire_damping(r["ode_series"], r["exudyn_series"])[0]
    undamped_mbs = r["solve"](r["build"]()[1], r["build"]()[3]["sprung"])
    ok, hint = workshop.check_tire_damping(r["ode_series"], undamped_mbs)
    assert not ok and "c_t" in hint
    undamped_ode = workshop.reference_series()  # the tire damper left out of the ODE
    assert not workshop.check_tire_damping(undamped_ode, r["exudyn_series"])[0]
    assert not workshop.check_tire_damping(..., ...)[0]


def test_static_equilibrium_check(reference):
    r = reference
    assert workshop.check_static_equilibrium(r["z_s"], r["z_u"])[0]
    q = workshop.quarter_car()
    z_u_body_only = -q["m_s"] * workshop.G / q["k_t"]  # the wheel's weight forgotten
    ok, hint = workshop.check_static_equilibrium(r["z_s"], z_u_body_only)
    assert not ok and "LoadCoordinate" in hint
    assert not workshop.check_static_equilibrium(0.0, 0.0)[0]


def test_cab_check(reference):
    """Truth: `workshop.cab_reference`, a tight DOP853 solve of the quarter car with the cab
    written from its free-body diagram (exact rigid-body kinematics), sharing no code with
    the tutorial's Exudyn build. The reference build passes; builds with a wrong mount
    stiffness, with both mounts at the cab's centre (no pitch moment), with the cab's
    inertia about the front mount (Steiner's term added) fail."""
    r = reference
    assert workshop.check_cab(r["heave_series"], r["pitch_series"])[0]
    heave, pitch = workshop.cab_reference()
    assert np.abs(pitch).max() > 1e-3 * np.abs(heave).max()  # the check sees the pitch
    stiff = workshop.cab_reference({**workshop.CAB, "k_cf": 2 * workshop.CAB["k_cf"]})
    ok, hint = workshop.check_cab(*stiff)
    assert not ok and "mount" in hint
    centred = workshop.cab_reference({**workshop.CAB, "a_f": 0.0, "a_r": 0.0})
    assert not workshop.check_cab(*centred)[0]
    cab = workshop.CAB
    steiner = {**cab, "J_c": cab["J_c"] + cab["m_c"] * cab["a_f"] ** 2}
    assert not workshop.check_cab(*workshop.cab_reference(steiner))[0]
    assert not workshop.check_cab(r["heave_series"], np.zeros_like(pitch))[0]
    assert not workshop.check_cab(np.zeros(5), ...)[0]


def _cab_build(r, rear_x_sign=-1.0, to_ground=False):
    """The tutorial's cab solution rebuilt here with one planted error (a student's): the
    rear mount's point on the wrong side of the cab's centre, or the mounts on the ground."""
    SC, mbs, markers, nodes, bodies = r["build"]()
    cab = workshop.CAB
    n_c = mbs.AddNode(r["NodeRigidBody2D"](referenceCoordinates=[0.0, 0.0, 0.0]))
    body = mbs.AddObject(r["ObjectRigidBody2D"](nodeNumber=n_c, mass=cab["m_c"],
                                                inertia=cab["J_c"]))
    below_body = mbs.AddObject(r["ObjectGround"]()) if to_ground else bodies["sprung"]
    below = mbs.AddMarker(r["MarkerBodyPosition"](bodyNumber=below_body))
    for x, k, c in ((cab["a_f"], cab["k_cf"], cab["c_cf"]),
                    (rear_x_sign * cab["a_r"], cab["k_cr"], cab["c_cr"])):
        on_cab = mbs.AddMarker(r["MarkerBodyPosition"](bodyNumber=body,
                                                       localPosition=[x, 0.0, 0.0]))
        mbs.AddObject(r["ObjectConnectorCartesianSpringDamper"](
            markerNumbers=[below, on_cab], stiffness=[0.0, k, 0.0], damping=[0.0, c, 0.0]))
    acceleration = r["solve"](mbs, n_c)
    return acceleration[:, 1], acceleration[:, 2]


def test_cab_check_on_exudyn_builds(reference):
    """Truth: `workshop.cab_reference` (the free-body ODE). The tutorial's build rebuilt
    here passes; the same build with the rear mount ahead of the centre (pitch wrong, heave
    nearly right) or with the mounts on the ground fails."""
    from exudyn.itemInterface import ObjectGround

    r = {**reference, "ObjectGround": ObjectGround}
    assert workshop.check_cab(*_cab_build(r))[0]
    ok, text = workshop.check_cab(*_cab_build(r, rear_x_sign=+1.0))
    assert not ok and "pitch acceleration differs" in text
    assert not workshop.check_cab(*_cab_build(r, to_ground=True))[0]


def test_wheel_hop_check(reference):
    assert workshop.check_wheel_hop(reference["predicted_hz"])[0]
    truck = reference["truck"]
    tire_only = math.sqrt(truck.k_ft / truck.m_f) / (2 * math.pi)
    in_rad = math.sqrt((truck.k_ft + truck.k_fs) / truck.m_f)
    for wrong in (tire_only, in_rad, ...):
        assert not workshop.check_wheel_hop(wrong)[0]


def test_tutorial_committed_run_passes_every_check_and_hand_out_has_no_solution():
    nb = json.loads((DOCS / workshop.NOTEBOOK).read_text())
    text = "".join("".join(o.get("text", "")) for c in nb["cells"] if c["cell_type"] == "code"
                   for o in c.get("outputs", []))
    assert all(f"exercise {k}: correct" in text for k in range(1, 5)), text
    inputs = [teaching_notebook._source(c) for c in nb["cells"]]
    assert inputs == [teaching_notebook._source(c) for c in workshop_notebook.notebook()["cells"]], \
        "docs/tutorial.ipynb is stale: run python -m compare.studies.teaching docs/"
    hand_out = teaching_notebook.student_version(nb)
    assert not any("SOLUTION" in teaching_notebook._source(c) for c in hand_out["cells"])


def test_plans_add_up_to_two_90_minute_sessions():
    assert sum(m for m, _ in workshop_notebook.LECTURE) == 90
    assert sum(m for m, _ in workshop_notebook.TUTORIAL) == 90
    assert (DOCS / workshop_notebook.PLAN).read_text() == workshop_notebook.plan_page()


def test_hand_out_speaks_to_students():
    nb = json.loads((DOCS / "teaching.ipynb").read_text())
    hand_out = teaching_notebook.student_version(nb)
    text = teaching_notebook._source(hand_out["cells"][0])
    assert "holds the solutions" not in text and "lecturer's copy" not in text
    assert "This is the hand-out" in text
    assert "lecturer's copy" in teaching_notebook._source(nb["cells"][0])


def test_the_sketches_label_every_symbol():
    labels = {"quarter": ("m_s", "m_u", "z_s", "z_u", "k_t", "tension"),
              "truck": ("m, J", "m_f", "m_r", "x_m", "x_f", "x_r", "u_f", "u_r", "phi > 0",
                        "nose down", "k_fs", "k_rs", "k_ft", "k_rt")}
    for name, ax in (("quarter", teaching_sketch.quarter_car()),
                     ("truck", teaching_sketch.truck())):
        texts = " ".join(t.get_text() for t in ax.texts)
        for label in labels[name]:
            assert label in texts, (name, label)
    truck = teaching_sketch.truck()
    assert {t.get_text() for t in truck.texts} >= {"a", "b"}


def test_tutorial_hand_out_command(tmp_path):
    from compare.studies import teaching

    out = tmp_path / "tutorial-handout.ipynb"
    assert teaching.main(["--student", str(out), "--notebook", workshop.NOTEBOOK]) == 0
    hand_out = json.loads(out.read_text())
    exercises = [c for c in hand_out["cells"] if "exercise" in c["metadata"].get("tags", [])]
    assert len(exercises) == 4 and all("..." in teaching_notebook._source(c) for c in exercises)
    assert teaching.main(["--student", str(out), "--notebook"]) == 2
