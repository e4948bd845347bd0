"""The order rung (ASME V&V 20, Roache; Celik et al. 2008): observed order, Richardson value,
GCI, and convergence that is not monotone said as such.

Truths: closed-form error sequences (f = f* + C h^p), the linear oscillator's closed form
x(T) = x0 cos(omega T) solved in Exudyn with the trapezoidal rule (formal order 2) and RK44
(formal order 4), and the MBS truck in its linear limit (smooth force laws: RK44's 4).
"""

import json
import math

import pytest

import order_models
from compare import cli
from compare.analysis.order import observed_order
from compare.engine import model_rungs, order_rung, truck_rungs
from compare.engine.user_models import UserModel
from compare.engine.verification import verify_models


@pytest.mark.parametrize("p", [1.0, 2.0, 4.0])
def test_observed_order_of_a_power_law_error_is_its_exponent(p):
    """f(h) = 1 + 0.3 h^p at h = 0.1, 0.05, 0.025: order p, Richardson value 1, GCI as
    Celik et al.'s formula gives it."""
    f = [1 + 0.3 * (0.1 / r) ** p for r in (1, 2, 4)]
    e = observed_order(*f)
    assert e.kind == "monotone"
    assert e.order == pytest.approx(p, abs=1e-9)
    assert e.extrapolated == pytest.approx(1.0, abs=1e-12)
    assert e.gci == pytest.approx(1.25 * abs(f[1] - f[2]) / f[2] / (2 ** p - 1), rel=1e-9)
    assert e.asymptotic_ratio == pytest.approx(f[2] / f[1], rel=1e-9)


def test_oscillating_diverging_and_unchanged_runs_have_no_order():
    assert observed_order(1.01, 0.9975, 1.000625).kind == "oscillating"
    assert observed_order(1.0, 1.1, 1.5).kind == "diverging"
    e = observed_order(2.0, 2.0, 2.0)
    assert e.kind == "unchanged" and math.isnan(e.order) and "round-off" in e.describe()


def _order_rung(model):
    m = UserModel.wrap(model, name=model.name)
    return order_rung.rung_order(
        m, [dict(m.parameters)], value=model_rungs.value,
        wrap=lambda obj, name: UserModel.wrap(obj, name=name),
        describe=lambda p: "the nominal point", gci_tol=1e-4)


@pytest.mark.parametrize("model, formal", [(order_models.trapezoidal, 2.0),
                                           (order_models.rk44, 4.0)])
def test_exudyn_integrators_show_their_formal_order(model, formal):
    """The oscillator in Exudyn: the trapezoidal rule (generalized-alpha, spectral radius 1)
    converges at order 2, RK44 at order 4, to the closed form x0 cos(omega T)."""
    rung = _order_rung(model)
    assert rung.passed, rung.line()
    assert rung.measured == pytest.approx(formal, abs=0.05)
    f = [model.refine(r)(dict(model.parameters)) for r in (1, 2, 4)]
    e = observed_order(*f)
    exact = order_models.exact(dict(model.parameters))
    # the Richardson value is far closer to the closed form than the finest run
    assert abs(e.extrapolated - exact) < abs(f[2] - exact) / 20


def test_oscillating_convergence_is_reported_as_such_not_as_an_order():
    rung = _order_rung(order_models.oscillating)
    assert not rung.passed and math.isnan(rung.measured)
    assert "oscillating convergence" in rung.detail


def test_order_rung_through_verify_with_its_tolerance(capsys):
    """`verify` adds the order rung to a model that declares formal_order and refine, and
    `--tol order=` is its tolerance (RK44's 4.01 is not within 0.001 of 4)."""
    assert cli.main(["verify", "--model", "order_models:rk44", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    order = next(r for r in record["rungs"] if r["name"] == "order")
    assert order["passed"] and order["tolerance"] == 4.0
    assert record["tolerances"]["order"] == 0.5
    assert cli.main(["verify", "--model", "order_models:rk44", "--tol", "order=0.001",
                     "--json"]) == 1
    record = json.loads(capsys.readouterr().out)
    assert record["tolerances"]["order"] == 0.001
    assert not next(r for r in record["rungs"] if r["name"] == "order")["passed"]


def test_a_model_whose_order_members_are_broken_fails_the_rung():
    class Broken(order_models.Oscillating):
        def refine(self, r):
            raise RuntimeError("no finer grid")

    ladder = verify_models([Broken()], points=0)
    order = next(r for r in ladder.rungs if r.name == "order")
    assert not order.passed and "refine(2) raised RuntimeError" in order.detail

    class NoOrder(order_models.Oscillating):
        formal_order = "two"

    order = next(r for r in verify_models([NoOrder()], points=0).rungs if r.name == "order")
    assert not order.passed and "formal_order is 'two'" in order.detail


def test_the_mbs_order_rung_is_rk44s_4_in_the_linear_limit():
    """Every exponent 1 (smooth force laws): the MBS truck's RMS converges at RK44's 4."""
    from analytic_model import linear
    from firetruck_core.parameters import nominal

    rung = truck_rungs.rung_order(truck_rungs.mbs(), linear.linearised(nominal()))
    assert rung.passed, rung.line()
    assert rung.measured == pytest.approx(4.0, abs=0.5) and rung.tolerance == 4.0


def test_the_mbs_order_is_below_formal_at_nominal_and_oscillates_elsewhere():
    """The non-smooth force laws |D|^n (n != 1) cost RK44 orders: about 3 at nominal, and
    at v = 20 and A = 0.05 the RMS converges oscillating, yet to within 1e-6 (the numbers
    docs/verification.md and docs/verify-your-model.md quote)."""
    from firetruck_core.parameters import nominal

    rung = truck_rungs.rung_order(truck_rungs.mbs(), nominal())
    assert rung.passed and 2.5 < rung.measured < 3.5, rung.line()
    for change in ({"v": 20}, {"A": 0.05}):
        rung = truck_rungs.rung_order(truck_rungs.mbs(), nominal().replace(**change))
        assert rung.passed and "oscillating convergence" in rung.detail, rung.line()
