"""Modes of both trucks (analytic_model.modes, mbs_model.modes) against independent truths.

Measured here (nominal, under gravity; both models):
  frequencies 0.962, 1.464, 7.844, 8.721 Hz (body pitch, body bounce, rear axle hop,
  front axle hop), damping ratios 3.8e-4, 6.4e-4, 0.0137, 0.0146 (tires only: the
  shock absorbers' exponent 2.2 has zero tangent damping at rest); the models agree to
  1e-8 (frequencies, relative), 9.5e-8 (damping ratios, absolute), MAC 1 - 3e-16.
Linear limit (all exponents 1, no gravity): 1.078, 1.832, 8.694, 10.356 Hz, damping
  ratios 0.276, 0.305, 0.548, 0.574; both models equal the spec's matrices to 1e-14.
"""

import math

import exudyn as exu
import numpy as np
import pytest
from scipy.linalg import eigh

from analytic_model.modes import modes as analytic_modes
from firetruck_core import G, OutputGrid, nominal
from firetruck_core.modes import compare_modes, kinetic_energy_fractions, mac
from firetruck_core.parameters import EXPONENT_NAMES
from mbs_model import Settings as MbsSettings
from mbs_model import simulate as mbs_simulate
from mbs_model.modes import _to_equilibrium
from mbs_model.modes import modes as mbs_modes
from mbs_model.simulate import truck

MODELS = {"analytic": analytic_modes, "mbs": mbs_modes}
LINEAR = {n: 1.0 for n in EXPONENT_NAMES}


def spec_matrices(p, k, c):
    """M, K, C written from spec sections 1-3 for connector coefficients k, c (front and
    rear suspension, front and rear tire): with g_j = d D_j / d (x_m, phi, x_f, x_r) of
    D_sf = x_m - x_f - a phi, D_sr = x_m - x_r + b phi, D_tf = x_f, D_tr = x_r (flat road)
    the connector forces F_j = k_j D_j + c_j D_j' act on the coordinates as -g_j F_j, so
    K = sum k_j g_j g_j^T (and C alike); M = diag(m, J, m_f, m_r)."""
    g = np.array([[1.0, -p.a, -1.0, 0.0], [1.0, p.b, 0.0, -1.0],
                  [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return (np.diag([p.m, p.J, p.m_f, p.m_r]), g.T @ np.diag(k) @ g, g.T @ np.diag(c) @ g)


def spec_modes(M, K, C):
    """Frequencies (Hz, ascending) and damping ratios -Re(l)/|l| of the oscillatory
    eigenvalues of M x'' + C x' + K x = 0, in ascending |l| (numpy/scipy on the matrices)."""
    frequencies = np.sqrt(eigh(K, M, eigvals_only=True)) / (2 * math.pi)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ C]])
    oscillatory = sorted((l for l in np.linalg.eigvals(A) if l.imag > 0), key=abs)
    return frequencies, np.array([-l.real / abs(l) for l in oscillatory])


def relative(x, y):
    return np.max(np.abs(np.asarray(x) - np.asarray(y)) / np.abs(np.asarray(y)))


# The models' error against the spec's matrices in the linear limit: round-off, except
# the MBS under gravity, where Exudyn's forward differences (step 1e-9) act on preloaded
# laws (measured 3e-9 in frequency, 1.9e-7 relative in damping ratio).
LINEAR_LIMIT_TOLERANCE = {("analytic", False): (1e-12, 1e-12), ("analytic", True): (1e-12, 1e-12),
                          ("mbs", False): (1e-12, 1e-12), ("mbs", True): (1e-7, 2e-6)}


@pytest.mark.parametrize("model", sorted(MODELS))
@pytest.mark.parametrize("gravity", [False, True])
def test_linear_limit_matches_the_spec_matrices(model, gravity):
    """Truth: the eigenproblem of M, K, C written in this test from the spec's equations
    (section 3, all exponents 1: K from k_fs, k_rs, k_ft, k_rt; C from c_fs, c_rs, c_ft,
    c_rt), solved with numpy/scipy; with gravity the linear truck's tangent matrices are
    the same (preload does not change a linear law's slope)."""
    p = nominal().replace(LINEAR)
    M, K, C = spec_matrices(p, (p.k_fs, p.k_rs, p.k_ft, p.k_rt), (p.c_fs, p.c_rs, p.c_ft, p.c_rt))
    frequencies, ratios = spec_modes(M, K, C)
    r = MODELS[model](p, gravity=gravity)
    assert r["linearisation"] == ("static equilibrium under gravity" if gravity else "linear limit")
    f_tol, z_tol = LINEAR_LIMIT_TOLERANCE[model, gravity]
    assert relative(r["frequencies_hz"], frequencies) < f_tol
    assert relative(r["damping_ratios"], ratios) < z_tol
    np.testing.assert_allclose(r["frequencies_hz"], [1.0782, 1.8320, 8.6943, 10.3559], rtol=1e-4)


def test_nominal_under_gravity_analytic_matches_tangent_matrices_of_the_spec():
    """Truth: the spec's force laws' slopes at the static equilibrium, computed here:
    the weight split by the lever rule (F_sf = m g b / L, F_sr = m g a / L; each tire
    also its axle's weight), D0 = (F / k)**(1/n), tangent stiffness k n D0**(n-1); tangent
    damping c d |v|**(d-1) = 0 at v = 0 for the shock absorbers (d = 2.2), c for the tires;
    assembled as in the linear limit and solved with numpy/scipy."""
    p = nominal()
    F = {"sf": p.m * G * p.b / p.L, "sr": p.m * G * p.a / p.L}
    F["tf"], F["tr"] = F["sf"] + p.m_f * G, F["sr"] + p.m_r * G
    laws = {"sf": (p.k_fs, p.s_fs), "sr": (p.k_rs, p.s_rs), "tf": (p.k_ft, p.s_ft),
            "tr": (p.k_rt, p.s_rt)}
    slopes = []
    for j, (k, n) in laws.items():
        D0 = (F[j] / k) ** (1.0 / n)
        slopes.append(k * n * D0 ** (n - 1.0))
    frequencies, ratios = spec_modes(*spec_matrices(p, slopes, (0.0, 0.0, p.c_ft, p.c_rt)))
    r = analytic_modes(p, gravity=True)
    assert relative(r["frequencies_hz"], frequencies) < 1e-12
    assert relative(r["damping_ratios"], ratios) < 1e-10


@pytest.mark.parametrize("user_functions", ["symbolic", "python"])
def test_nominal_under_gravity_mbs_matches_analytic(user_functions):
    """Truth: the analytic model (its exact analytic Jacobian, checked against the spec's
    tangent matrices above) against Exudyn's eigenvalues of its own multibody system.
    The accuracy the method allows: Exudyn differentiates the force laws by forward
    differences (step 1e-9 at rest); its stiffness matrix is asymmetric by 3e-9 of its
    largest entry (returned, `stiffness_asymmetry`: the error scale), the frequencies
    agree to 1e-8 (measured), the damping ratios to 9.5e-8 absolute (6e-6 relative for
    the body modes' ratios of 4e-4: the asymmetric error moves the small real parts), the
    shapes to MAC 1 - 3e-16; order and pairing by shape agree."""
    a = analytic_modes(nominal(), gravity=True)
    b = mbs_modes(nominal(), gravity=True, user_functions=user_functions)
    assert a["linearisation"] == b["linearisation"] == "static equilibrium under gravity"
    assert b["newton_steps"] == 0 and b["equilibrium_residual"] < 1e-9  # N: state 0 is it
    assert b["stiffness_asymmetry"] < 1e-8
    assert b["frequency_error_estimate"] < 1e-7 and b["damping_error_estimate"] < 1e-6
    c = compare_modes(a, b)
    assert c["order_agrees"]
    assert c["max_frequency_rel_diff"] < 1e-7
    assert c["max_damping_ratio_abs_diff"] < 1e-6
    assert c["min_mac"] > 1 - 1e-10
    assert relative(b["damping_ratios"], a["damping_ratios"]) < 1e-4
    np.testing.assert_allclose(np.diag(b["M"]), np.diag(a["M"]), rtol=1e-15)
    np.testing.assert_allclose(b["K"], a["K"], rtol=0, atol=1e-7 * np.max(np.abs(a["K"])))


def test_mbs_error_estimate_covers_a_small_static_deflection():
    """Truth: the analytic model's exact Jacobian. At s_fs = 0.3 the front suspension's
    static deflection is 14 um, and Exudyn's forward difference of its law is off by
    about 0.7 h / (2 D0); with Exudyn's default step at rest (1e-9) the frequencies were
    3 % off, with `difference_step`'s 1e-12 4.2e-5 (measured), and the step-doubling
    estimate (2.2e-5) is of that size."""
    p = nominal().replace(s_fs=0.3)
    a = analytic_modes(p)
    b = mbs_modes(p)
    error = compare_modes(a, b)["max_frequency_rel_diff"]
    assert 1e-6 < error < 1e-4
    assert error / 3 < b["frequency_error_estimate"] < 3 * error
    assert b["names"] == a["names"]


@pytest.mark.parametrize("model", sorted(MODELS))
@pytest.mark.parametrize("gravity", [False, True])
def test_mode_order_identified_by_shapes(model, gravity):
    """Truth: the shapes themselves, read in this test. Axle hop: over 98 % of the
    mode's kinetic energy (m_j v_j**2) in that axle; body modes: over 98 % in the body
    (measured at least 99.0 % in every mode here). Bounce when the body's oscillation
    centre (where x_m - xi phi = 0, xi ahead of the centre of mass) lies outside the
    wheelbase (-b, a), pitch when inside. Measured (nominal under gravity): centres
    xi = +2.37 m (0.96 Hz: pitch) and -1.68 m (1.46 Hz: bounce, behind the rear axle at
    -0.61 m); kinetic energy 58 % / 41 % heave / pitch in the first, 41 % / 58 % in the
    second (strongly coupled: by energy alone the names would swap); the rear axle hops
    below the front one (7.84 < 8.72 Hz). Bands measured, not assumed: body 0.96-1.83 Hz,
    axles 7.84-10.36 Hz (both linearisations)."""
    p = nominal() if gravity else nominal().replace(LINEAR)
    r = MODELS[model](p, gravity=gravity)
    masses = [p.m, p.J, p.m_f, p.m_r]
    expected = ["body pitch", "body bounce", "rear axle hop", "front axle hop"]
    assert r["names"] == expected
    for name, shape, f in zip(expected, r["shapes"], r["frequencies_hz"]):
        e = kinetic_energy_fractions(shape, masses)
        if name.startswith("body"):
            assert e[0] + e[1] > 0.98 and 0.5 < f < 2.0
            xi = shape[0] / shape[1]
            assert (-p.b < xi < p.a) == (name == "body pitch")
        else:
            assert e[2 if name == "front axle hop" else 3] > 0.98 and 5.0 < f < 15.0


@pytest.mark.parametrize("model", sorted(MODELS))
def test_refused_where_no_linearisation_exists(model):
    """Truth: the force laws' slopes at the point, from spec section 2: without gravity
    every spring is at zero deflection, where k |D|**n has slope 0 (n > 1) or infinity
    (n < 1); a damper exponent below 1 has infinite slope at zero rate with or without
    gravity. The error names exactly the offending parameters. A spring exponent of 1 %
    of nominal has a linearisation whose stiffness is beyond floating point: refused too."""
    modes = MODELS[model]
    with pytest.raises(ValueError, match="s_fs = 1.3, s_rs = 1.45, s_ft = 1.1, s_rt = 1.1"):
        modes(nominal(), gravity=False)
    with pytest.raises(ValueError) as excinfo:
        modes(nominal().replace(LINEAR, s_rt=0.9), gravity=False)
    assert "s_rt = 0.9" in str(excinfo.value)
    assert not any(n in str(excinfo.value) for n in ("s_fs", "s_rs", "s_ft", "d_"))
    with pytest.raises(ValueError, match=r"infinite tangent damping at rest: d_rs = 0\.5$"):
        modes(nominal().replace(d_rs=0.5), gravity=True)
    # defined, but not in floating point: s_rs at 1 % of nominal deflects the rear
    # suspension by 1e-57 m under its load (tangent stiffness ~1e56 N/m)
    with pytest.raises(ValueError, match="no usable linearisation at this point"):
        modes(nominal().replace(s_rs=0.0145), gravity=True)


@pytest.mark.parametrize("model", sorted(MODELS))
def test_damper_exponent_above_one_adds_no_damping_at_rest(model):
    """Truth: c sgn(v) |v|**d has slope 0 at v = 0 for d > 1, so linear springs with the
    nominal shock absorbers (d = 2.2) have the modes of the same truck without them
    (c_fs = c_rs = 0); without gravity this is still the linear limit of the springs.
    Exudyn's forward difference (step h = 1e-9) sees a slope c h**(d-1) = 3e-7 N s/m
    instead: damping ratios within 2.7e-8 relative (measured)."""
    with_dampers = MODELS[model](nominal().replace(LINEAR, d_fs=2.2, d_rs=2.2), gravity=False)
    without = MODELS[model](nominal().replace(LINEAR, c_fs=0.0, c_rs=0.0), gravity=False)
    assert with_dampers["linearisation"] == "linear limit"
    assert relative(with_dampers["frequencies_hz"], without["frequencies_hz"]) < 1e-14
    tolerance = {"analytic": 1e-12, "mbs": 1e-6}[model]
    assert relative(with_dampers["damping_ratios"], without["damping_ratios"]) < tolerance


def test_analytic_kinematics_give_the_same_modes_at_rest():
    """Truth: at phi = 0, sin(phi) and phi have the same value and slope and cos(phi) has
    slope 0, so the exact and the small-angle kinematics linearise alike."""
    exact = analytic_modes(gravity=True, kinematics="exact")
    small = analytic_modes(gravity=True, kinematics="small-angle")
    assert relative(exact["frequencies_hz"], small["frequencies_hz"]) < 1e-14
    assert relative(exact["damping_ratios"], small["damping_ratios"]) < 1e-12


def test_compare_modes_pairs_by_shape_not_order():
    """Truth: a result whose modes are permuted on purpose (and one shape's sign flipped):
    compare_modes must pair each mode with its own copy and say the order differs."""
    a = analytic_modes()
    order = [1, 0, 3, 2]
    b = {k: [a[k][i] for i in order] for k in ("frequencies_hz", "damping_ratios", "shapes")}
    b["shapes"][0] = [-x for x in b["shapes"][0]]
    c = compare_modes(a, b)
    assert [p["b"] for p in c["pairs"]] == [1, 0, 3, 2]
    assert not c["order_agrees"]
    assert c["max_frequency_rel_diff"] == 0.0 and c["min_mac"] > 1 - 1e-14
    assert mac(a["shapes"][0], a["shapes"][1]) < 0.9


def test_mbs_modes_leave_the_shared_system_as_it_was():
    """Truth: the MBS simulation of the same system before modes() ran on it (modes sets
    the road amplitude to 0 and its own initial state on the cached system)."""
    settings = MbsSettings(gravity=True, grid=OutputGrid(t_end=0.5))
    before = mbs_simulate(nominal(), settings)
    mbs_modes(nominal(), gravity=True)
    after = mbs_simulate(nominal(), settings)
    assert before.ok and after.ok
    np.testing.assert_array_equal(after.body_acceleration, before.body_acceleration)


def test_mbs_newton_returns_to_the_static_equilibrium():
    """Truth: the MBS's state 0 is the static equilibrium under gravity (every spring
    preloaded by its static deflection; residual ~1e-11 N there, test above). Started 1 cm
    and 10 mrad away, the Newton steps on Exudyn's residual (sign: r = -K dq) must come
    back to it (measured: 3 steps, to 4e-14 m)."""
    system = truck("symbolic", gravity=True)
    p = nominal().replace(A=0.0)
    system.set_parameters(p, gravity=True)
    mbs = system.mbs
    vertical = [1, 2, 3, 4]  # body y, phi; front, rear axle (body x is coordinate 0)
    try:
        mbs.Assemble()
        initial = exu.ConfigurationType.Initial
        mbs.systemData.SetODE2Coordinates([0.0, 0.01, 0.01, -0.01, 0.01], configuration=initial)
        residual, steps = _to_equilibrium(mbs, exu.SimulationSettings(), vertical, 1e-6)
        q = mbs.systemData.GetODE2Coordinates(configuration=initial)
    finally:
        mbs.Assemble()
    assert 1 <= steps <= 5 and residual <= 1e-6
    assert np.max(np.abs(q)) < 1e-9


def test_the_modes_page_quotes_the_committed_results_and_they_are_current():
    """docs/modes.md's tables are docs/modes/*.json (rounded as printed), and the committed
    analytic modes are what the model gives now (to 1e-9)."""
    import json
    import re
    from pathlib import Path

    from compare import api

    docs = Path(__file__).resolve().parent.parent / "docs"
    page = (docs / "modes.md").read_text()
    for name, changes in (("gravity", None), ("linear-limit", dict.fromkeys(
            ("s_fs", "s_rs", "s_ft", "s_rt", "d_fs", "d_rs"), 1.0))):
        committed = json.loads((docs / "modes" / f"{name}.json").read_text())
        for i in range(4):
            a, m = committed["analytic"], committed["mbs"]
            row = (f"| {a['names'][i]} | {a['frequencies_hz'][i]:.6f} | "
                   f"{m['frequencies_hz'][i]:.6f} | {a['damping_ratios'][i]:.6f} | "
                   f"{m['damping_ratios'][i]:.6f} |")
            assert row in page, row
        fresh = api.modes("analytic", changes, gravity=name == "gravity")["analytic"]
        assert np.allclose(fresh["frequencies_hz"], committed["analytic"]["frequencies_hz"],
                           rtol=1e-9, atol=0)
        assert np.allclose(fresh["damping_ratios"], committed["analytic"]["damping_ratios"],
                           rtol=1e-9, atol=1e-12)
    assert re.search(r"0\.69 Hz", page)
