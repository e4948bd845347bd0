"""The trucks' six rungs on one truck and parameter point (`python -m compare verify --model analytic|mbs`).

Six rungs, each a plain function of (model, params) returning a `Rung` record
(name, measured, tolerance, passed, detail):

  1 linear limit    all six exponents 1 against the closed form (analytic_model.linear):
                    amplitude and phase of x_m'' in steady state
  2 energy          road work = kinetic + stored + dissipated
  3 convergence     observed order of the error under refinement (MBS: step h, h/2, h/4;
                    analytic: rtol) against a tight solve of the same model
  4 agreement       the model (exact kinematics) against the analytic model with exact
                    kinematics solved tightly: RMS and the whole x_m'' series
  5 small angle     the model (exact) against the tight small-angle analytic model: the
                    difference must be of the order phi_max**2 / 2 that the physics predicts
  6 order           the observed order of the RMS under rung 3's refinement (three levels:
                    Richardson value, GCI), against the order the force laws allow

The model under test is a `Model` record (its simulate callable and how to make its
settings), so a test can hand in a deliberately broken variant. The reference the rungs
compare against is always the shipped analytic model (or the closed form).
"""

from __future__ import annotations

import cmath
import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import cumulative_simpson

import analytic_model
from analytic_model import equations, linear
from analytic_model.energy import EnergyBalance, energy_balance
from firetruck_core import Drive, OutputGrid, ParameterSet, Response, rms
from firetruck_core.parameters import EXPONENT_NAMES

from firetruck_core.jsonio import jsonable, null_nonfinite

from compare.analysis.order import observed_order
from compare.engine.rungs import Rung

T_STUDY = 50.0  # s, the spec's record (rungs 4 and 5 use all of it)
T_ENERGY = 10.0  # s: the balance holds at every instant, 10 s covers ~14 road periods
T_CONVERGENCE = 10.0  # s: the error's rate under refinement shows within the first seconds
# The reference: the analytic ODE solved far tighter than any tolerance below.
TIGHT = dict(rtol=1e-10, atol=1e-13)
RMS_RTOL = 1e-6  # rung 4, the MBS accuracy the study relies on (README, the multibody model)
SERIES_ATOL = 1e-4  # m/s^2, rung 4
LINEAR_AMPLITUDE = 0.01  # rung 1 runs at this fraction of the road amplitude A


@dataclass(frozen=True)
class Refinement:
    """How to refine a model's solution: settings overrides from coarse to fine."""

    knob: str  # what changes, e.g. "step_size"
    levels: tuple[dict, ...]  # settings overrides, coarse to fine
    reference: dict  # the tight solve of the same model the levels are compared with
    ratio: float  # factor the knob changes by between neighbouring levels
    min_order: float  # the observed order must reach this
    why: str  # why that minimum


@dataclass(frozen=True)
class Model:
    """The model under test, as the rungs see it.

    simulate(params, settings) -> Response; settings(t_end, dt=0.01, **overrides) -> the
    model's Settings (overrides may include kinematics); refinement(params) -> Refinement;
    energy_settings(t_end) -> settings whose output grid is fine enough to integrate the
    energy flows from the response's states; energy_balance(params, kinematics, t_end) ->
    EnergyBalance, when the model integrates its own balance (None: from its states).
    """

    name: str
    kinematics: str  # of its default runs (rung 1)
    simulate: Callable[[ParameterSet, object], Response]
    settings: Callable[..., object]
    refinement: Callable[[ParameterSet], Refinement]
    energy_settings: Callable[[float], object]
    energy_balance: Callable[..., EnergyBalance] | None = None


# --- the two shipped models -------------------------------------------------------------

def _analytic_settings(t_end: float = T_STUDY, dt: float = 0.01, **overrides):
    overrides.setdefault("kinematics", "small-angle")
    return analytic_model.Settings(grid=OutputGrid(t_end=t_end, dt=dt), **overrides)


def _analytic_refinement(params: ParameterSet) -> Refinement:
    # Error per step held at rtol by an order-8 method: global error ~ rtol**(8/9).
    levels = tuple(dict(rtol=r, atol=r * 1e-3) for r in (1e-6, 1e-8, 1e-10))
    return Refinement(knob="rtol", levels=levels, reference=dict(rtol=1e-12, atol=1e-15),
                      ratio=100.0, min_order=0.5,
                      why="DOP853 controls the error per step, so the global error goes as "
                          "rtol**(8/9) once asymptotic; 0.5 allows the loosest level not to be")


def analytic() -> Model:
    return Model(name="analytic", kinematics="small-angle", simulate=analytic_model.simulate,
                 settings=_analytic_settings, refinement=_analytic_refinement,
                 energy_settings=lambda t_end: _analytic_settings(t_end, dt=1e-3, **TIGHT),
                 energy_balance=energy_balance)


def _mbs_settings(t_end: float = T_STUDY, dt: float = 0.01, **overrides):
    import mbs_model

    kinematics = overrides.pop("kinematics", "exact")
    if kinematics != "exact":
        raise ValueError(f"the MBS model has exact kinematics only, not {kinematics!r}")
    return mbs_model.Settings(grid=OutputGrid(t_end=t_end, dt=dt), **overrides)


def _mbs_refinement(params: ParameterSet) -> Refinement:
    import mbs_model

    h = mbs_model.Settings().step_size  # the model's default step, read when used
    levels = tuple(dict(step_size=h / 2 ** k, accuracy_check=False) for k in range(3))
    why = ("RK44 is order 4 for smooth forces; |D|**n is not smooth at D = 0, which costs "
           "orders (measured about 2 at nominal)")
    n_min = min(params[n] for n in EXPONENT_NAMES)
    if n_min < 1:  # infinite slope at zero: the order falls further (measured 1.5-2 at 0.5-0.9)
        why += f"; an exponent below 1 ({n_min:g}) makes the slope infinite at zero: >= 1"
    return Refinement(knob="step_size", levels=levels,
                      reference=dict(step_size=h / 32, accuracy_check=False), ratio=2.0,
                      min_order=1.5 if n_min >= 1 else 1.0, why=why)


def _mbs_energy_settings(t_end: float):
    import mbs_model

    # Output at every step, and a step of at most 1 ms: this rung checks the connectors'
    # force laws, not the default step (rung 3 does), so the quadrature must be fine.
    h = min(mbs_model.Settings().step_size, 1e-3)
    return _mbs_settings(t_end, dt=h, step_size=h, accuracy_check=False)


def mbs() -> Model:
    import mbs_model

    return Model(name="mbs", kinematics="exact", simulate=mbs_model.simulate,
                 settings=_mbs_settings, refinement=_mbs_refinement,
                 energy_settings=_mbs_energy_settings)


MODELS = {"analytic": analytic, "mbs": mbs}


# --- helpers ----------------------------------------------------------------------------

def fit_harmonic(t: np.ndarray, x: np.ndarray, omega: float) -> complex:
    """Complex amplitude Z with x(t) ~ Im(Z exp(i omega t)), least squares."""
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t)])
    (re, im), *_ = np.linalg.lstsq(basis, x, rcond=None)
    return complex(re, im)


def failed_rung(name: str, response: Response, simulated_s: float, start: float) -> Rung:
    return Rung(name, math.nan, math.nan, False, f"the {response.model} run failed: "
                f"{response.reason}", simulated_s=simulated_s,
                wall_s=time.perf_counter() - start)


_REFERENCES: dict = {}


def reference(params: ParameterSet, kinematics: str, t_end: float = T_STUDY) -> Response:
    """The shipped analytic model solved tightly (cached: rungs 4 and 5 share it)."""
    key = (params, kinematics, t_end)
    if key not in _REFERENCES:
        _REFERENCES.clear()  # one point at a time; don't keep old series around
        _REFERENCES[key] = analytic_model.simulate(params, _analytic_settings(
            t_end, kinematics=kinematics, **TIGHT))
    return _REFERENCES[key]


def balance_from_states(response: Response, params: ParameterSet,
                        kinematics: str) -> EnergyBalance:
    """Energy flows from a response's states and the spec's force laws (any model).

    The dissipated power and the road's power are the integrands of
    analytic_model.equations.energy_rhs, evaluated on the sampled states and integrated
    with Simpson's rule; the stored energy is equations.mechanical_energy.
    """
    q = equations.pack(params, kinematics)
    t, Y = response.time, response.states
    z = np.zeros(10)
    mechanical, diss_power, road_power = (np.empty(t.size) for _ in range(3))
    for i in range(t.size):
        z[:8] = Y[i]
        dz = equations.energy_rhs(t[i], z, q)
        diss_power[i], road_power[i] = dz[8], dz[9]
        mechanical[i] = equations.mechanical_energy(t[i], Y[i], q)
    return EnergyBalance(time=t, mechanical=mechanical,
                         dissipated=cumulative_simpson(diss_power, x=t, initial=0.0),
                         road_work=cumulative_simpson(road_power, x=t, initial=0.0))


# --- the rungs ----------------------------------------------------------------------------

def rung_linear_limit(model: Model, params: ParameterSet) -> Rung:
    """1: all exponents 1; amplitude and phase of steady-state x_m'' against the closed form."""
    start = time.perf_counter()
    # At A/100: the closed form scales with A, but the exact kinematics' departure from it
    # (sin(phi), cos(phi) against phi, 1) is relative phi^2, i.e. 1e-4 of its value at A.
    p = linear.linearised(params).replace(A=params.A * LINEAR_AMPLITUDE)
    omega = Drive.of(p).omega
    # Fit once the transient is below 1e-9 of its start, over at least 10 road periods.
    t_fit = -math.log(1e-9) / linear.slowest_decay_rate(p)
    t_end = math.ceil(t_fit + 10 * 2 * math.pi / omega)
    r = model.simulate(p, model.settings(t_end))
    if not r.ok:
        return failed_rung("linear limit", r, t_end, start)
    keep = r.time >= t_fit
    measured = fit_harmonic(r.time[keep], r.body_acceleration[keep], omega)
    expected = linear.steady_state_body_acceleration(p)
    amplitude_error = abs(abs(measured) / abs(expected) - 1.0)
    phase_error = abs(cmath.phase(measured / expected))
    worst = max(amplitude_error, phase_error)
    if model.kinematics == "small-angle":
        tolerance = 1e-6
        why = "small-angle kinematics with exponents 1 is exactly the closed form's linear model"
    else:
        # sin(phi), cos(phi) against phi, 1: the exact model is not linear even with exponents 1
        phi_max = float(np.max(np.abs(r.states[:, 1])))
        tolerance = 1e-6 + phi_max ** 2 / 2
        why = (f"exact kinematics: 1e-6 + phi_max^2/2, phi_max = {phi_max:.3g} rad at A = "
               f"{p.A:g} m")
    return Rung("linear limit", worst, tolerance, worst <= tolerance,
                f"|amplitude ratio - 1| = {amplitude_error:.2g}, |phase| = {phase_error:.2g} "
                f"rad, fit on t >= {t_fit:.1f} s (transient < 1e-9), road amplitude A/100; {why}",
                simulated_s=t_end, wall_s=time.perf_counter() - start)


def rung_energy(model: Model, params: ParameterSet) -> Rung:
    """2: road work = kinetic + stored + dissipated, as max |residual| / largest energy flow."""
    start = time.perf_counter()
    if model.energy_balance is not None:
        e = model.energy_balance(params, model.kinematics, t_end=T_ENERGY)
        tolerance = 1e-8
        how = ("analytic_model.energy: dissipation and road work integrated with the state "
               "(DOP853 rtol 1e-11), so only the solver's error is left")
    else:
        settings = model.energy_settings(T_ENERGY)
        r = model.simulate(params, settings)
        if not r.ok:
            return failed_rung("energy", r, T_ENERGY, start)
        e = balance_from_states(r, params, model.kinematics)
        dt = settings.grid.dt
        tolerance = 1e-5
        # Simpson's error on the ~9 Hz axle hop is ~(omega dt)^4 / 180 of the flow.
        quadrature = (2 * math.pi * 9 * dt) ** 4 / 180
        how = (f"from the response's states every {dt:g} s and the spec's force laws, Simpson "
               f"quadrature of the power flows (error ~(omega_axle dt)^4/180 = "
               f"{quadrature:.0e}); 1e-5 leaves room for the solver's own error")
    measured = e.relative_residual
    return Rung("energy", measured, tolerance, measured <= tolerance,
                f"road work {e.road_work[-1]:.4g} J, dissipated {e.dissipated[-1]:.4g} J over "
                f"{T_ENERGY:g} s; {how}", simulated_s=T_ENERGY,
                wall_s=time.perf_counter() - start)


def rung_convergence(model: Model, params: ParameterSet) -> Rung:
    """3: observed order of the RMS of the x_m'' error under refinement, against a tight solve."""
    start = time.perf_counter()
    ref_plan = model.refinement(params)
    runs = [model.simulate(params, model.settings(T_CONVERGENCE, **ref_plan.reference))]
    runs += [model.simulate(params, model.settings(T_CONVERGENCE, **o)) for o in ref_plan.levels]
    for r in runs:
        if not r.ok:
            return failed_rung("convergence", r, T_CONVERGENCE, start)
    exact = runs[0].body_acceleration
    errors = [rms(r.body_acceleration - exact) for r in runs[1:]]
    def observed(e0, e1, steps):  # order between two levels `steps` refinements apart
        if e0 > 0 and e1 > 0:
            return math.log(e0 / e1) / (steps * math.log(ref_plan.ratio))
        return math.nan

    # Over the whole ladder (coarsest to finest): the power laws make the order between
    # neighbouring levels erratic (errors change sign), the end-to-end rate is steadier.
    orders = [observed(e0, e1, 1) for e0, e1 in zip(errors, errors[1:])]
    order = observed(errors[0], errors[-1], len(errors) - 1)
    passed = bool(np.isfinite(order) and order >= ref_plan.min_order)
    knob = ", ".join(f"{o[ref_plan.knob]:g}" for o in ref_plan.levels)
    return Rung("convergence", order, ref_plan.min_order, passed,
                f"{ref_plan.knob} {knob} against {ref_plan.reference[ref_plan.knob]:g}: "
                f"RMS error {', '.join(f'{e:.2g}' for e in errors)} m/s^2, order "
                f"{order:.2f} overall ({', '.join(f'{o:.2f}' for o in orders)} per level); "
                f"{ref_plan.why}",
                criterion=">=", simulated_s=T_CONVERGENCE, wall_s=time.perf_counter() - start)


_RUNS: dict = {}


def exact_run(model: Model, params: ParameterSet) -> Response:
    """The model's default run with exact kinematics over the spec's record (rungs 4, 5)."""
    key = (id(model.simulate), model.name, params)
    if key not in _RUNS:
        _RUNS.clear()
        _RUNS[key] = model.simulate(params, model.settings(T_STUDY, kinematics="exact"))
    return _RUNS[key]


def rung_agreement(model: Model, params: ParameterSet) -> Rung:
    """4: against the analytic model with exact kinematics, tight: RMS and the series."""
    start = time.perf_counter()
    r = exact_run(model, params)
    if not r.ok:
        return failed_rung("agreement", r, T_STUDY, start)
    ref = reference(params, "exact")
    rms_error = abs(r.rms - ref.rms) / ref.rms
    series_error = float(np.max(np.abs(r.body_acceleration - ref.body_acceleration)))
    passed = rms_error <= RMS_RTOL and series_error <= SERIES_ATOL
    return Rung("agreement", rms_error, RMS_RTOL, passed,
                f"relative RMS difference (RMS {r.rms:.7g} vs {ref.rms:.7g} m/s^2); x_m'' "
                f"series max |difference| {series_error:.2g} m/s^2 (tolerance {SERIES_ATOL:g}); "
                f"reference analytic exact kinematics DOP853 rtol {TIGHT['rtol']:g}",
                simulated_s=T_STUDY, wall_s=time.perf_counter() - start)


def rung_small_angle(model: Model, params: ParameterSet) -> Rung:
    """5: exact (the model) against small-angle (the paper's ODE): ~phi_max^2/2 relative."""
    start = time.perf_counter()
    r = exact_run(model, params)
    if not r.ok:
        return failed_rung("small angle", r, T_STUDY, start)
    small = reference(params, "small-angle")
    difference = abs(r.rms - small.rms) / small.rms
    phi_max = float(np.max(np.abs(r.states[:, 1])))
    expected = phi_max ** 2 / 2  # sin(phi) = phi (1 - phi^2/6), cos(phi) = 1 - phi^2/2
    # An order of magnitude, not a value. Above: kinematics cannot do much more than
    # phi^2/2. Below: sin and cos terms and the modes partly cancel (the tight analytic
    # model gives 0.02-4 x phi_max^2/2 over 30-200 % of every parameter), yet the difference
    # must be there: a model with small-angle kinematics in disguise would give ~0.
    passed = bool(expected / 100 <= difference <= expected * 10)
    return Rung("small angle", difference, expected, passed,
                f"relative RMS difference exact (model) vs small-angle (analytic, tight); "
                f"phi_max = {phi_max:.3g} rad, phi_max^2/2 = {expected:.2g}: the difference must "
                f"be in [1/100, 10] x that ({difference / expected:.2g} x)",
                criterion="order of", simulated_s=T_STUDY, wall_s=time.perf_counter() - start)


FORMAL_ORDER = 4.0  # RK44, the MBS's fixed-step integrator
ORDER_TOL = 0.5  # as the order rung of any model (compare.engine.order_rung)


def rung_order(model: Model, params: ParameterSet) -> Rung:
    """6: the observed order of the RMS under the refinement of rung 3 (Roache/Celik: three
    levels, Richardson value, GCI): the MBS's step-size order against the order the force
    laws allow, the analytic model's rate against the tolerance (reported)."""
    start = time.perf_counter()
    plan = model.refinement(params)
    runs = [model.simulate(params, model.settings(T_CONVERGENCE, **o)) for o in plan.levels]
    for r in runs:
        if not r.ok:
            return failed_rung("order", r, T_CONVERGENCE, start)
    e = observed_order(*(r.rms for r in runs), ratio=plan.ratio)
    smooth = all(params[n] == 1 for n in EXPONENT_NAMES)
    spread = max(abs(f - e.values[-1]) for f in e.values) / abs(e.values[-1])
    if e.monotone:
        judged = e.gci <= RMS_RTOL
    else:  # no order to judge: the three runs must agree to the accuracy all the same
        judged = spread <= RMS_RTOL
    if plan.knob == "rtol":
        # A rate against a tolerance is no formal order (DOP853 holds the error per step
        # near rtol; the RMS's rate measured 0.3-0.9 over rtol 1e-3..1e-10): reported.
        measured, tolerance, criterion = (e.gci if e.monotone else spread), RMS_RTOL, "<="
        against = ("the observed rate against the tolerance (error ~ rtol^rate), reported, "
                   "not judged: DOP853 controls the error per step, not a step size")
    elif smooth:  # every exponent 1: smooth force laws, RK44's formal order 4
        judged = judged and e.monotone and abs(e.order - FORMAL_ORDER) <= ORDER_TOL
        measured, tolerance, criterion = e.order, FORMAL_ORDER, f"within {ORDER_TOL:g} of"
        against = "every exponent 1: smooth force laws, RK44's formal order 4"
    else:
        judged = judged and (not e.monotone or e.order >= plan.min_order)
        measured, tolerance, criterion = e.order, plan.min_order, ">="
        against = (f"formal order {FORMAL_ORDER:g} (RK44) for smooth force laws; {plan.why}; "
                   "non-monotone convergence is the non-smooth laws' too, and then the three "
                   f"runs must agree to {RMS_RTOL:g} (spread {spread:.2g})")
    knob = ", ".join(f"{o[plan.knob]:g}" for o in plan.levels)
    return Rung("order", measured, tolerance, bool(judged),
                f"RMS of x_m'' over {T_CONVERGENCE:g} s at {plan.knob} {knob} (ratio "
                f"{plan.ratio:g}): {e.describe()}; the GCI (or the spread) must be <= "
                f"{RMS_RTOL:g}, rung 4's accuracy; {against}", criterion=criterion,
                simulated_s=T_CONVERGENCE, wall_s=time.perf_counter() - start)


RUNGS = (rung_linear_limit, rung_energy, rung_convergence, rung_agreement, rung_small_angle,
         rung_order)


def run_ladder(model: Model, params: ParameterSet) -> list[Rung]:
    """All six rungs on one model and parameter point, in order.

    A rung whose model raises fails with the exception as its detail (a broken variant
    is a result, not a crash). Raises ValueError when there is no road (A = 0): every
    rung would compare zeros.
    """
    if params.A == 0:
        raise ValueError("verify needs a road: A = 0 gives zero response, nothing to compare")
    rungs = []
    try:
        for rung in RUNGS:
            start = time.perf_counter()
            try:
                rungs.append(rung(model, params))
            except Exception as exc:
                name = rung.__name__.removeprefix("rung_").replace("_", " ")
                rungs.append(Rung(name, math.nan, math.nan, False,
                                  f"raised {type(exc).__name__}: {exc}",
                                  wall_s=time.perf_counter() - start))
        return rungs
    finally:
        _RUNS.clear()  # a variant with the same name must not see this model's run


def exit_code(rungs: list[Rung]) -> int:
    return 0 if all(r.passed for r in rungs) else 1


def to_json(model: Model, params: ParameterSet, rungs: list[Rung], wall_s: float) -> dict:
    return {"model": model.name, "kinematics": model.kinematics, "params": params.to_dict(),
            "passed": all(r.passed for r in rungs), "wall_s": wall_s,
            # NaN (a rung whose run failed) is not JSON: null instead
            "rungs": [jsonable(r, null_nonfinite) for r in rungs]}
