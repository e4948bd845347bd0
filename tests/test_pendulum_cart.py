"""The pendulum-on-a-cart model pair (examples/pendulum_cart): each test against an
independent truth.

Measured here (exudyn 1.13.6; ODE: scipy RK45 at a fixed 10 ms step; MBS: Newmark
trapezoidal, index 2, at 1 ms; 5 s records; `python -m pendulum_cart.measure` writes the
docs' numbers to examples/pendulum_cart/measured.json):
- energy without damping, largest drift over the record relative to E(0): ODE 2.3e-8;
  MBS 1.9e-6 (h = 1 ms), a quarter of that at 0.5 ms; the pivot joint drifts 2.7e-7 m;
- the small-amplitude frequencies against the 2x2 eigenproblem: 5.7e-6 (ODE) and 1.4e-5
  (MBS: the trapezoidal rule's period error (omega h)**2 / 12) relative;
- ODE against MBS: 8e-6 relative on the cart's RMS at nominal, <= 2.4e-5 at the ladder's
  points;
- observed orders: MBS 2.00 (all three outputs; index 2, and index 3 at rho_inf 0.9 and 1),
  ODE 4.98-5.30;
- the broken twins: 20 % (centrifugal sign) and 45 % (inertia about the pivot) off.
"""

import json
import math
import os
import pickle
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
if str(EXAMPLES) not in sys.path:  # until tests/conftest.py puts examples/ on sys.path
    sys.path.insert(0, str(EXAMPLES))

from pendulum_cart import broken, invariants, linear, mbs, measure, ode, system  # noqa: E402

from compare import cli  # noqa: E402

PAIR = "pendulum_cart.ode:model,pendulum_cart.mbs:model"
UNDAMPED = {"c": 0.0}
OFF_NOMINAL = [  # across the ranges the ladder samples (50-150 % of nominal)
    {"M": 1.0, "phi0": 0.75},
    {"m": 1.5, "l": 0.3},
    {"J": 0.12, "k": 300.0, "k3": 7500.0},
    {"c": 0.25, "phi0": 0.25, "l": 0.7},
]


def relative_drift(E: np.ndarray) -> float:
    """The largest |E - E(0)| over the record, relative to E(0)."""
    return float(np.max(np.abs(E - E[0])) / E[0])


# --- energy and the joints --------------------------------------------------------------

def test_the_ode_conserves_energy_without_damping_and_its_broken_twin_does_not():
    """Truth: the energy T + V of the mechanism, written from the bodies' kinematics
    (`invariants.energy_minimal`), not from the equations of motion: without damping the
    true motion keeps it. Measured drift 2.3e-8 at RK45 h = 10 ms; the ODE with the
    centrifugal sign flipped gains or loses 6 % of it."""
    t, y = ode.model.solve(UNDAMPED)
    assert relative_drift(invariants.energy_minimal(y, UNDAMPED)) < 1e-7
    _, y_wrong = broken.centrifugal_sign.solve(UNDAMPED)
    assert relative_drift(invariants.energy_minimal(y_wrong, UNDAMPED)) > 1e-2


def test_exudyn_index2_energy_and_joint_drift_fall_at_second_order():
    """Truth: energy conservation and the joints, from the bodies' redundant coordinates
    (`invariants.energy_redundant`, `joint_residuals`). Index 2 solves the velocity
    constraints, so they hold to Newton's tolerance; the positions drift off the pivot
    and the energy drifts, both O(h**2): measured 1.9e-6 of E and 2.7e-7 m at 1 ms, a
    quarter of each at 0.5 ms (the rail is linear in the coordinates: exact)."""
    drift, pivot = [], []
    for r in (1, 2):
        record = mbs.model.refine(r).record(UNDAMPED)
        drift.append(relative_drift(invariants.energy_redundant(record, UNDAMPED,
                                                                mbs.CART_INERTIA)))
        joints = invariants.joint_residuals(record, system.NOMINAL["l"])
        pivot.append(joints["pivot"])
        assert joints["pivot_t"] < 1e-8 and joints["rail"] < 1e-12 and joints["rail_t"] < 1e-12
    assert drift[0] < 1e-5 and pivot[0] < 1e-6
    assert 3.5 < drift[0] / drift[1] < 4.5 and 3.5 < pivot[0] / pivot[1] < 4.5


def test_exudyn_index3_holds_the_joints_and_undamped_its_velocities_run_away():
    """Truth: the joints, from the bodies' redundant coordinates, on generalized-alpha's
    index-3 form. Its position constraints hold to Newton's tolerance at every step. At
    spectral radius 1 (undamped: the trapezoidal rule on index 3) nothing holds the
    velocities to the velocity constraints: their residual, 1.5e-6 m/s for 8 s, then grows
    tenfold every 2 s (measured 1.1e4-fold from the first 4 s to the last 4 s of 16 s; at
    18.5 s Newton fails), and with it the bodies' kinetic energy goes wrong while the
    positions, and the 5 s outputs, stay right. rho_inf = 0.9 damps it: no growth."""
    undamped = measure.SCHEMES["mbs_index3_rho1"]
    runaway = measure.runaway(undamped)
    assert runaway["growth"] > 1e3 and runaway["pivot"] < 1e-10
    assert "stopped at t = " in runaway["at_20s"]  # Newton gives up before 20 s
    runaway = measure.runaway(replace(undamped, spectral_radius=0.9))
    assert runaway["growth"] < 3.0 and runaway["pivot"] < 1e-10 and runaway["last_4s"] < 1e-5
    assert runaway["at_20s"] == "ok"
    assert undamped({})["rms_x"] == pytest.approx(mbs.model({})["rms_x"], rel=1e-5)


def test_each_model_writes_the_spring_damper_law_of_the_table():
    """Truth: the law as the parameter table states it, F = k x + k3 x**3 + c x'
    (`system.spring_force`). The MBS's symbolic user function, evaluated by Exudyn, gives
    it; the ODE's cart equation at phi = 0, phi' = 0 balances it:
    A (x'', phi'') = (-F, 0)."""
    point = {"k": 150.0, "k3": 8000.0, "c": 0.9}
    p = system.full_point(point)
    b = mbs.build(point)
    A, _ = linear.matrices(point)
    for x, v in [(0.1, 0.3), (-0.05, 0.0), (0.02, -1.5)]:
        F = system.spring_force(x, v, p)
        assert b.law.Evaluate(b.mbs, 0.0, 0, x, v, 0.0, 0.0, 0.0) == pytest.approx(F, rel=1e-14)
        ddq = np.array(ode.accelerations(x, 0.0, v, 0.0, p), dtype=float)
        np.testing.assert_allclose(A @ ddq, [-F, 0.0], rtol=1e-12, atol=1e-12 * abs(F))


def test_what_exudyns_trapezoidal_index2_solver_type_runs():
    """Truth: Exudyn's own entry points on the same system. `exudyn.solver.SolveDynamic`
    with `TrapezoidalIndex2` runs this model's "index2" bit for bit; the C++ solver given
    that solver type alone runs the settings' generalized-alpha flags (by default index 3
    at rho_inf = 0.9), again bit for bit: the docs' claim about the two."""
    import exudyn as exu

    b, p = mbs.shared_system(), system.full_point({})

    def cart_x(formulation, solver_type=None, via_solve_dynamic=False):
        ss = mbs.solver_settings(1e-3, system.T_END, system.DT, formulation, 0.9)
        mbs.set_parameters(b, p, p["J"])
        if via_solve_dynamic:
            ss.timeIntegration.generalizedAlpha.useNewmark = False
            ss.timeIntegration.generalizedAlpha.useIndex2Constraints = False
            assert b.mbs.SolveDynamic(ss, solverType=solver_type)
            return b.mbs.GetSensorStoredData(b.items["s_cart"])[:, 1]
        if solver_type is not None:
            ss.timeIntegration.solverType = solver_type
        return mbs.integrate(b, ss, p["l"]).cart[:, 0]

    trapezoidal = exu.DynamicSolverType.TrapezoidalIndex2
    np.testing.assert_array_equal(cart_x("index3", trapezoidal, via_solve_dynamic=True),
                                  cart_x("index2"))
    np.testing.assert_array_equal(cart_x("index3", trapezoidal), cart_x("index3"))
    assert not np.array_equal(cart_x("index2"), cart_x("index3"))


# --- the small-amplitude frequencies ------------------------------------------------------

def test_the_closed_form_frequencies_solve_the_eigenproblem():
    """Truth: scipy's symmetric generalised eigensolver on the same A and K, and the
    uncoupled limits (m -> 0: the cart alone at sqrt(k / M), the pendulum alone at
    sqrt(m g l / (J + m l**2)) on a fixed pivot as M -> infinity)."""
    from scipy.linalg import eigh

    for point in [{}, *OFF_NOMINAL]:
        A, K = linear.matrices(point)
        assert np.allclose(linear.frequencies(point), np.sqrt(eigh(K, A, eigvals_only=True)),
                           rtol=1e-12)
    w_cart, w_pendulum = linear.frequencies({"M": 1e9})  # the cart, sqrt(k / M), is slow
    p = system.NOMINAL
    assert w_pendulum == pytest.approx(math.sqrt(p["m"] * system.G * p["l"]
                                                 / (p["J"] + p["m"] * p["l"] ** 2)), rel=1e-8)
    w_pendulum, w_cart = linear.frequencies({"m": 1e-9, "J": 1e-16})  # sqrt(g / l) < 10
    assert w_cart == pytest.approx(math.sqrt(p["k"] / p["M"]), rel=1e-6)
    assert w_pendulum == pytest.approx(math.sqrt(system.G / p["l"]), rel=1e-6)


@pytest.mark.parametrize("model", [ode.model, mbs.model], ids=["ode", "mbs"])
@pytest.mark.parametrize("point", [{}, {"M": 1.0, "l": 0.7, "k": 120.0}],
                         ids=["nominal", "off-nominal"])
def test_small_oscillations_have_the_closed_form_frequencies(model, point):
    """Truth: the linearised mechanism's 2x2 eigenproblem in closed form
    (`linear.frequencies`). Started 0.01 rad from hanging, undamped, both models' records
    hold the two frequencies (read by Prony's method) to 5e-5 (measured 5.7e-6 ODE, 1.4e-5
    MBS: the amplitude's own shift is phi0**2 / 16 = 6e-6, the trapezoidal rule's
    (omega h)**2 / 12 = 8e-6 at 9.7 rad/s)."""
    point = dict(point, c=0.0, phi0=0.01)
    t, x, phi = model.motion(point)
    measured = linear.frequencies_of(system.DT, x, phi)
    np.testing.assert_allclose(measured, linear.frequencies(point), rtol=5e-5)


# --- the two models against each other ----------------------------------------------------

@pytest.mark.parametrize("point", [{}] + OFF_NOMINAL, ids=lambda p: str(p) or "nominal")
def test_ode_and_mbs_agree(point):
    """Truth: the other model. Lagrange's equations in two coordinates (scipy RK45) and
    two rigid bodies on joints in six (Exudyn's DAE solver) give the same outputs to
    1e-4 of each output's scale (measured <= 2.4e-5) and the same x(t) to 1e-3 of its
    peak (measured <= 2.2e-4)."""
    a, b = ode.model.outputs_at(point), mbs.model.outputs_at(point)
    for name in ("rms_x", "rms_phi"):
        assert b[name] == pytest.approx(a[name], rel=1e-4), name
    assert abs(b["phi_end"] - a["phi_end"]) <= 1e-4 * a["rms_phi"]  # phi_end may be near 0
    (t, x_ode), (t_mbs, x_mbs) = ode.model.response(point), mbs.model.response(point)
    np.testing.assert_array_equal(t, t_mbs)
    assert np.max(np.abs(x_mbs - x_ode)) <= 1e-3 * np.max(np.abs(x_ode))


def test_the_broken_twins_are_far_off():
    """Truth: the real models, against their planted errors (measured 20 % and 45 % on
    the cart's RMS): far beyond the pair's agreement."""
    reference = ode.model({})["rms_x"]
    assert abs(broken.centrifugal_sign({})["rms_x"] / reference - 1.0) > 0.05
    assert abs(broken.inertia_about_pivot({})["rms_x"] / reference - 1.0) > 0.05
    assert broken.centrifugal_sign.parameters == ode.model.parameters
    assert broken.inertia_about_pivot.outputs == mbs.model.outputs


# --- the order of accuracy ----------------------------------------------------------------

@pytest.mark.parametrize("model", [ode.model, mbs.model,
                                   replace(mbs.model, formulation="index3",
                                           spectral_radius=0.9)],
                         ids=["ode", "mbs", "mbs-index3"])
def test_the_observed_order_is_the_formal_order(model):
    """Truth: the integrators' formal orders (RK45's fifth-order formula; the trapezoidal
    rule and generalized-alpha, second order). From refine(1), (2), (4) at nominal,
    p = ln((f1 - f2) / (f2 - f4)) / ln 2 for every output is within 0.5 of
    `formal_order` (measured: ODE 4.98, 5.12, 5.30; MBS 2.00 for all three)."""
    f1, f2, f4 = (model.refine(r).outputs_at({}) for r in (1, 2, 4))
    for name in model.outputs:
        p = math.log((f1[name] - f2[name]) / (f2[name] - f4[name])) / math.log(2.0)
        assert abs(p - model.formal_order) <= 0.5, (name, p)


@pytest.mark.parametrize("model", [ode.model, mbs.model], ids=["ode", "mbs"])
def test_the_default_output_keeps_its_order_off_nominal(model):
    """Truth: the formal orders again, at M = 1 kg, phi0 = 0.75 rad, on the default output
    (measured: ODE 5.11, MBS 2.00). There the ODE's phi_end reads 7.49 from the same three
    runs, because its differences change sign (the docs' example of three runs outside
    the asymptotic range): the check is of an output at a point, not of an integrator."""
    point = measure.OFF_NOMINAL
    f1, f2, f4 = (model.refine(r)(point)["rms_x"] for r in (1, 2, 4))
    p = math.log((f1 - f2) / (f2 - f4)) / math.log(2.0)
    assert abs(p - model.formal_order) <= 0.5, p
    if model is ode.model:
        d = measure.differences(model, point, "phi_end", levels=5)
        assert d[0] > 0 > d[2]  # not monotone: no order to read


def test_the_fixed_step_rk45_is_fifth_order_on_a_closed_form():
    """Truth: y' = -y, y(0) = 1 has y(1) = exp(-1). With every step h (the evaluation count
    says so: 6 per step and one), the error at t = 1 falls 2**5-fold per halving."""
    errors = []
    for h in (0.125, 0.0625, 0.03125):
        sol = ode.fixed_step_rk45(lambda t, y: -y, np.array([1.0]), np.array([0.0, 1.0]), h)
        assert sol.nfev == 6 * round(1.0 / h) + 1
        errors.append(abs(sol.y[0, -1] - math.exp(-1.0)))
    for coarse, fine in zip(errors, errors[1:]):
        assert math.log2(coarse / fine) == pytest.approx(5.0, abs=0.3)


# --- the protocol -------------------------------------------------------------------------

def test_both_models_say_the_same_of_themselves():
    """Truth: the table in pendulum_cart.system: the same parameters, units and outputs;
    the plain call is the default output of `outputs_at`; `refine` and `with_accuracy`
    give new objects of the same class; the objects pickle (what pool workers receive)."""
    for model in (ode.model, mbs.model, broken.centrifugal_sign, broken.inertia_about_pivot):
        assert model.parameters == system.NOMINAL and model.units == system.UNITS
        assert list(model.outputs) == ["rms_x", "rms_phi", "phi_end"]
        assert (model.output, model.output_unit) == ("rms_x", "m")
        finer = model.refine(4)
        assert type(finer) is type(model) and finer.h == model.h / 4
        assert pickle.loads(pickle.dumps(model)) == model
    assert (ode.model.formal_order, mbs.model.formal_order) == (5.0, 2.0)
    assert mbs.model({"phi0": 0.3}) == mbs.model.outputs_at({"phi0": 0.3})
    assert ode.model.with_accuracy(2e-3).accuracy == 2e-3
    assert not hasattr(mbs.model, "accuracy")  # its convergence is the order's to check


@pytest.mark.parametrize("call, message", [
    (lambda: ode.model({"M": 0.0}), "'M' = 0.0 must be > 0"),
    (lambda: mbs.model({"phi0": 4.0}), "must be in \\(-pi, pi\\)"),
    (lambda: ode.model({"q": 1.0}), "unknown parameter"),
    (lambda: ode.model({"k": float("nan")}), "not a finite number"),
    (lambda: ode.model.refine(0), "r = 0 must be a finite number > 0"),
    (lambda: ode.model.refine(1.5)({}), "must divide the sample interval"),
    (lambda: replace(mbs.model, formulation="index1")({}), "choose from index2, index3"),
    (lambda: replace(mbs.model, formulation="index3", spectral_radius=1.5)({}),
     "spectral_radius"),
])
def test_bad_input_is_one_clear_error(call, message):
    """Truth: the protocol's contract: bad points and settings raise a ValueError naming
    the parameter or option, never return a number."""
    with pytest.raises(ValueError, match=message):
        call()


def test_build_shows_the_system_and_runs_like_the_model():
    """Truth: the model's own run: `build` (the step-by-step system a notebook shows) has
    six redundant coordinates and four joint equations, and integrating it gives the
    model's record bit for bit."""
    b = mbs.build({"phi0": 0.3})
    assert (b.mbs.systemData.ODE2Size(), b.mbs.systemData.AEsize()) == (6, 4)
    record = mbs.integrate(b, mbs.solver_settings(1e-3, system.T_END, system.DT), l=0.5)
    np.testing.assert_array_equal(record.cart, mbs.model.record({"phi0": 0.3}).cart)


def test_the_models_are_independent_of_the_truck_and_of_each_other():
    """Truth: the source. pendulum_cart imports neither the truck's packages nor the
    engine; the MBS does not import the ODE (nor the reverse): the physics is written
    twice."""
    import ast

    def imported(path):
        names = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                names.add("." * node.level + (node.module or ""))
        return names

    package = EXAMPLES / "pendulum_cart"
    truck = {"firetruck_core", "analytic_model", "mbs_model", "compare"}
    for path in package.glob("*.py"):
        assert not {n.split(".")[0] for n in imported(path) if not n.startswith(".")} & truck
    assert not {".ode", "pendulum_cart.ode"} & imported(package / "mbs.py")
    assert not {".mbs", "pendulum_cart.mbs"} & imported(package / "ode.py")


# --- the ladder ---------------------------------------------------------------------------

def test_verify_passes_the_pair_and_fails_the_broken_twin(capsys):
    """Truth: the ladder's own verdicts on a correct pair (agreement 2e-5, series 2e-4
    against 1e-4 and 1e-3) and on a planted error (the MBS's inertia about the pivot:
    45 %)."""
    assert cli.main(["verify", "--model", PAIR, "--points", "2", "--json"]) == cli.EXIT_OK
    assert json.loads(capsys.readouterr().out)["passed"]
    twin = "pendulum_cart.ode:model,pendulum_cart.broken:inertia_about_pivot"
    assert cli.main(["verify", "--model", twin, "--points", "0", "--json"]) == 1
    result = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in result["rungs"] if not r["passed"]][:2] == ["agreement", "series"]


def verify_in_a_fresh_process(models: str) -> subprocess.CompletedProcess:
    """`python -m compare verify --model MODELS` as the docs give it, examples/ on
    PYTHONPATH."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(EXAMPLES), str(ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "compare", "verify", "--model", models],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)


@pytest.mark.slow
def test_the_documented_verify_commands_pass_the_pair_and_fail_the_ode_twin():
    """Truth: the ladder's verdicts, on the commands as docs/verify-your-model.md gives
    them, in a fresh process (all eight sampled points): the pair exits 0; the ODE with
    the centrifugal sign flipped (20 % off) exits 1, failing agreement and series."""
    proc = verify_in_a_fresh_process(PAIR)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "FAIL" not in proc.stdout and "rungs pass" in proc.stdout
    proc = verify_in_a_fresh_process("pendulum_cart.broken:centrifugal_sign,"
                                      "pendulum_cart.mbs:model")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "FAIL  agreement" in proc.stdout and "FAIL  series" in proc.stdout


# --- the numbers the docs quote -----------------------------------------------------------

MEASURED = json.loads((EXAMPLES / "pendulum_cart" / "measured.json").read_text())


def quoted(value: float, digits: int = 2) -> str:
    """`value` as the docs write it: `digits` significant digits, 1.9e-6 (not 1.9e-06)."""
    text = f"{value:.{digits}g}"
    mantissa, _, exponent = text.partition("e")
    return f"{mantissa}e{int(exponent)}" if exponent else text


def doc_numbers() -> list[str]:
    """Every number docs/verify-your-model.md's section 6 quotes, formatted from the file."""
    m = MEASURED
    numbers = [quoted(m["drift"][scheme][key]) for scheme, key in [
        ("ode_rk45", "energy"), ("mbs_index2", "energy"), ("mbs_index2", "pivot"),
        ("mbs_index2", "pivot_t"), ("mbs_index2_h/2", "energy"), ("mbs_index2_h/2", "pivot"),
        ("mbs_index2_h/2", "pivot_t"), ("mbs_index3_rho0.9", "energy"),
        ("mbs_index3_rho0.9", "pivot"), ("mbs_index3_rho0.9", "pivot_t"),
        ("mbs_index3_rho0.9_h/2", "energy"), ("mbs_index3_rho0.9_h/2", "pivot"),
        ("mbs_index3_rho0.9_h/2", "pivot_t")]]
    runaway = m["runaway"]["mbs_index3_rho1"]
    numbers += [quoted(runaway[k]) for k in ("first_4s", "last_4s", "growth")]
    numbers.append(re.search(r"stopped at t = (\S+ s)", runaway["at_20s"]).group(1))
    for scheme in ("ode_rk45", "mbs_index2", "mbs_index3_rho0.9", "mbs_index3_rho1",
                   "ode_rk45_h/2", "ode_rk45_at", "mbs_index2_at"):
        numbers.append(", ".join(f"{p:.2f}" for p in m["orders"][scheme]["observed"].values()))
    numbers += [quoted(d) for d in m["differences_at"]["ode_rk45_phi_end"]]
    closed = m["frequencies"]["closed_form"]
    numbers += [quoted(w, 5) for w in closed]
    numbers += [quoted(max(abs(w / c - 1.0) for w, c in zip(m["frequencies"][model], closed)))
                for model in ("ode_rk45", "mbs_index2")]
    numbers += [quoted(m["orders"]["mbs_index2"]["error_at_h"]["rms_x"]),
                quoted(m["orders"]["ode_rk45"]["error_at_h"]["rms_x"]),
                quoted(m["agreement"]["rms_x"])]
    numbers += [f"{abs(v) * 100:.0f} %" for v in m["broken"].values()]
    numbers.append(f"{m['drift']['ode_centrifugal_sign']['energy'] * 100:.0f} %")
    return numbers


def test_the_numbers_the_docs_quote_are_the_measured_ones():
    """Truth: examples/pendulum_cart/measured.json, which `python -m pendulum_cart.measure`
    writes: every number of docs/verify-your-model.md's section on constrained systems,
    and the README's, is the file's (formatted as quoted)."""
    text = (ROOT / "docs" / "verify-your-model.md").read_text(encoding="utf-8")
    section = " ".join(text.split("## 6. A constrained system", 1)[1].split())
    missing = [n for n in doc_numbers() if n not in section]
    assert not missing, missing
    readme = (EXAMPLES / "pendulum_cart" / "README.md").read_text(encoding="utf-8")
    assert f"about {MEASURED['orders']['mbs_index2']['f']['rms_x'][0]:.6f} m" in readme
    assert f"({quoted(MEASURED['agreement']['rms_x'])} apart)" in readme


@pytest.mark.slow
def test_the_measurement_script_gives_the_committed_file():
    """Truth: the committed measured.json. The script run now gives the same numbers (the
    runs are deterministic; 1e-9 relative leaves room for another BLAS)."""
    now = measure.measure()

    def numbers(tree, path=()):
        if isinstance(tree, dict):
            for key, value in tree.items():
                yield from numbers(value, path + (key,))
        elif isinstance(tree, list):
            for i, value in enumerate(tree):
                yield from numbers(value, path + (i,))
        elif isinstance(tree, float):
            yield path, tree

    committed = dict(numbers({k: v for k, v in MEASURED.items() if k != "versions"}))
    fresh = dict(numbers({k: v for k, v in now.items() if k != "versions"}))
    assert committed.keys() == fresh.keys()
    for path, value in committed.items():
        assert fresh[path] == pytest.approx(value, rel=1e-9, abs=1e-15), path
