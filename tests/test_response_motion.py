"""Response.road_input, deflections, forces, accelerations, energy: what follows from the states.

Each is checked against an independent truth: the run's own x_m'' (computed by each model
inside its solver), the analytic model's energy balance integrated with the state, and the
spec's kinematics written out by hand.
"""

import numpy as np
import pytest

import compare
from analytic_model import equations
from analytic_model.energy import energy_balance
from firetruck_core import OutputGrid, nominal, static_deflections
from firetruck_core.road import parse_road

TEN_S = OutputGrid(10.0, 0.01)
FINE = OutputGrid(10.0, 0.001)


@pytest.mark.parametrize("model, options", [
    ("analytic", {}), ("analytic", {"kinematics": "exact"}), ("mbs", {}),
    ("analytic", {"gravity": True}), ("mbs", {"gravity": True}),
    ("analytic", {"rear_road": "zero-before-delay"}), ("analytic", {"road": "iso8608:C"}),
])
def test_accelerations_from_the_forces_are_the_runs_own(model, options):
    r = compare.simulate(model, grid=TEN_S, **options)
    acc = r.accelerations()
    assert list(acc.columns) == ["x_m_ddot", "phi_ddot", "x_f_ddot", "x_r_ddot"]
    # the models compute x_m'' inside the solver (the ODE's equations, the MBS's force
    # sensors); from the states and the spec's laws it is the same to round-off
    assert np.max(np.abs(acc["x_m_ddot"].to_numpy() - r.body_acceleration)) < 1e-12
    # all four against the analytic model's compiled equations at the same states (its
    # own force laws, kinematics, road and gravity: an implementation written apart)
    q = equations.pack(r.params, r.kinematics, r.solver["gravity"], r.solver["rear_road"],
                       r.solver["linear_core"],
                       parse_road(r.solver["road"], r.solver["road_seed"]).road(r.params))
    truth = np.array([equations.accelerations(t, y, q) for t, y in zip(r.time, r.states)])
    scale = np.max(np.abs(truth), axis=0)
    assert np.all(np.max(np.abs(acc.to_numpy() - truth), axis=0) <= 1e-9 * scale)


def test_deflections_follow_the_runs_kinematics():
    p = nominal()
    for kinematics in ("small-angle", "exact"):
        r = compare.simulate("analytic", kinematics=kinematics, grid=TEN_S)
        D = r.deflections()
        x_m, phi, x_f = r.state("x_m"), r.state("phi"), r.state("x_f")
        lever = np.sin(phi) if kinematics == "exact" else phi
        assert np.array_equal(D["D_sf"].to_numpy(), x_m - x_f - p.a * lever)
        assert D["D_tf"].iloc[0] == 0.0  # from rest, the front road starts at 0
        # the rear road as written: the rear tire starts deflected by -u_r(0) = A sin(w T_d)
        u_r0 = r.road_input()["u_r"].iloc[0]
        assert D["D_tr"].iloc[0] == pytest.approx(-u_r0) and abs(u_r0) > 1e-3


def test_gravity_deflections_include_the_static_part():
    r = compare.simulate("mbs", gravity=True, grid=TEN_S)
    D = r.deflections().iloc[0]  # at t = 0 the truck is at rest in its static equilibrium
    D0 = static_deflections(nominal())
    assert D["D_sf"] == pytest.approx(D0[0]) and D["D_sr"] == pytest.approx(D0[1])
    F = r.forces().iloc[0]
    assert F["F_sf"] + F["F_sr"] == pytest.approx(-nominal().m * 9.81, rel=1e-9)


@pytest.mark.parametrize("model, options", [
    ("analytic", {"kinematics": "exact", "rtol": 1e-11, "atol": 1e-14}),
    ("mbs", {"step_size": 1e-3, "accuracy_check": False}),
    ("analytic", {"gravity": True, "kinematics": "exact", "rtol": 1e-11, "atol": 1e-14}),
])
def test_energy_balances_and_matches_the_integrated_one(model, options):
    r = compare.simulate(model, grid=FINE, **options)
    e = r.energy()
    assert e.residual.abs().max() < 1e-5 * e.road_work.abs().max()
    assert (e.dissipated.diff().dropna() >= -1e-9).all()  # dampers only take energy out
    truth = energy_balance(nominal(), "exact", gravity=options.get("gravity", False),
                           t_end=10.0)
    assert e.road_work.iloc[-1] == pytest.approx(truth.road_work[-1], rel=1e-5)
    assert e.dissipated.iloc[-1] == pytest.approx(truth.dissipated[-1], rel=1e-5)


def test_the_coarse_grid_energy_is_good_to_its_stated_quadrature_error():
    e = compare.simulate("analytic", kinematics="exact", grid=TEN_S).energy()
    assert e.residual.abs().max() < 3e-3 * e.road_work.abs().max()


def test_linear_core_laws_are_continuous_and_store_their_energy():
    r = compare.simulate("analytic", grid=TEN_S)
    r.solver = dict(r.solver, linear_core=1e-3)
    x = np.linspace(-3e-3, 3e-3, 6001)
    F = r._law(2.0, 0.5, x)
    assert np.max(np.abs(np.diff(F))) < 0.01  # no jump at |x| = core
    E = r._law_energy(2.0, 0.5, x)
    dE = np.gradient(E, x)  # the stored energy's slope is the force
    assert np.max(np.abs(dE - F)[5:-5]) < 1e-2 * np.max(np.abs(F))


def test_failed_runs_have_no_motion():
    from firetruck_core import failed

    r = failed("analytic", "small-angle", nominal(), {}, "no result today")
    for method in (r.deflections, r.forces, r.accelerations, r.energy, r.road_input):
        with pytest.raises(ValueError, match="no time series"):
            method()
