"""`python -m compare verify`: the ladder passes on the shipped models and catches broken ones."""

import dataclasses
import json
import subprocess
import sys

import mbs_model
from analytic_model import equations, fast
from firetruck_core import nominal
from firetruck_core.response import Response, failed
from compare import cli
from compare.engine import truck_rungs
from mbs_model.truck import Truck

RUNG_NAMES = ["linear limit", "energy", "convergence", "agreement", "small angle", "order"]


def failing(rungs):
    return {r.name for r in rungs if not r.passed}


def test_ladder_passes_on_the_analytic_model():
    rungs = truck_rungs.run_ladder(truck_rungs.analytic(), nominal())
    assert [r.name for r in rungs] == RUNG_NAMES
    assert failing(rungs) == set(), [r.line() for r in rungs]
    assert truck_rungs.exit_code(rungs) == 0


def test_cli_json_on_the_mbs_model_end_to_end():
    proc = subprocess.run([sys.executable, "-m", "compare", "verify", "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    record = json.loads(proc.stdout)  # one object, nothing else on stdout
    assert record["model"] == "mbs" and record["passed"] is True
    assert [r["name"] for r in record["rungs"]] == RUNG_NAMES
    for r in record["rungs"]:
        assert set(r) >= {"name", "measured", "tolerance", "passed", "detail"}
        assert r["passed"] is True and r["measured"] is not None


def test_cli_text_output_and_bad_input(capsys):
    assert cli.main(["verify", "--model", "analytic", "--set", "v=60"]) == 0
    out = capsys.readouterr().out
    assert out.count("PASS") == 6 and "6 of 6 rungs pass" in out and "simulated" in out
    assert cli.main(["verify", "--set", "k_rs=-1"]) == 2
    assert "k_rs" in capsys.readouterr().err
    assert cli.main(["verify", "--model", "fem"]) == 2
    assert cli.main(["verify", "--set", "A=0"]) == 2  # no road: nothing to compare
    assert "A > 0" in capsys.readouterr().err


# --- deliberately broken variants -------------------------------------------------------

def mbs_front_marker_flipped(params, settings):
    """The MBS with one sign wrong: the front suspension attached at local x = +a, not -a."""
    system = mbs_model.truck(settings.user_functions)

    def set_parameters(p, *options):
        Truck.set_parameters(system, p, *options)
        system.mbs.SetMarkerParameter(system.m_body_front, "localPosition", [p.a, 0.0, 0.0])

    system.set_parameters = set_parameters  # this instance only, undone below
    try:
        return mbs_model.simulate(params, settings)
    finally:
        del system.set_parameters  # the next simulate() re-parameterises the system fully


def analytic_tire_damping_flipped(params, settings):
    """The analytic equations with one sign wrong: the front tire's damping force reversed."""
    q = equations.pack(params, settings.kinematics, settings.gravity, settings.rear_road,
                       settings.linear_core)
    q[equations.P_CFT] = -q[equations.P_CFT]
    t = settings.grid.times()
    Y, stats, reason = fast.integrate_compiled(q, t, settings.rtol, settings.atol,
                                               settings.max_steps, settings.max_wall_s)
    if reason:
        return failed("analytic", settings.kinematics, params, {}, reason, stats)
    acc = equations.body_acceleration_series(t, Y, q)
    return Response(model="analytic", kinematics=settings.kinematics, params=params, solver={},
                    status="ok", time=t, body_acceleration=acc, states=Y,
                    rms=float((acc ** 2).mean() ** 0.5), stats=stats)


def test_flipped_marker_in_the_mbs_fails_through_the_cli(monkeypatch, capsys):
    broken = dataclasses.replace(truck_rungs.mbs(), simulate=mbs_front_marker_flipped)
    monkeypatch.setitem(truck_rungs.MODELS, "mbs", lambda: broken)
    assert cli.main(["verify", "--json"]) == 1
    record = json.loads(capsys.readouterr().out)
    failed_names = {r["name"] for r in record["rungs"] if not r["passed"]}
    # wrong geometry: the closed form, the energy flows and the reference all disagree;
    # the solver still converges (the numerics are fine, the model is wrong)
    # (the order rung judges the broken model's own convergence, not its physics)
    assert failed_names - {"order"} == {"linear limit", "energy", "agreement", "small angle"}
    assert record["passed"] is False
    # and the shared Exudyn system is intact afterwards
    assert truck_rungs.rung_agreement(truck_rungs.mbs(), nominal()).passed


def test_flipped_tire_damping_sign_in_the_analytic_equations_fails_by_api():
    # The package's energy_balance integrates the package's own equations, so the variant's
    # balance must come from its own states (energy_balance=None).
    broken = dataclasses.replace(truck_rungs.analytic(), name="analytic, c_ft sign flipped",
                                 simulate=analytic_tire_damping_flipped, energy_balance=None)
    rungs = truck_rungs.run_ladder(broken, nominal())
    assert truck_rungs.exit_code(rungs) == 1
    # a small term (c_ft = 500 N s/m): the closed form, the energy and the reference see it;
    # rung 5 is an order-of-magnitude check (RMS 1e-3 off still is within x10 of phi^2/2)
    assert failing(rungs) == {"linear limit", "energy", "agreement"}


def test_a_failed_run_fails_its_rung_with_the_reason():
    def always_fails(params, settings):
        return failed("analytic", "small-angle", params, {}, "no result today")

    rungs = truck_rungs.run_ladder(dataclasses.replace(truck_rungs.analytic(), simulate=always_fails,
                                                  energy_balance=None), nominal())
    assert failing(rungs) == set(RUNG_NAMES)
    assert all("no result today" in r.detail for r in rungs)
    record = truck_rungs.to_json(truck_rungs.analytic(), nominal(), rungs, 0.0)
    json.dumps(record, allow_nan=False)  # NaN measured values become null
    assert record["rungs"][0]["measured"] is None



def test_a_model_that_raises_fails_every_rung_without_a_traceback():
    def raises(params, settings):
        raise TypeError("half-edited model")

    rungs = truck_rungs.run_ladder(dataclasses.replace(truck_rungs.mbs(), simulate=raises), nominal())
    assert [r.name for r in rungs] == RUNG_NAMES and failing(rungs) == set(RUNG_NAMES)
    assert all("raised TypeError: half-edited model" in r.detail for r in rungs)
