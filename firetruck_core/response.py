"""The output grid and the response type both models return."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .parameters import ParameterSet

STATE_NAMES = ("x_m", "phi", "x_f", "x_r", "x_m_dot", "phi_dot", "x_f_dot", "x_r_dot")
STATE_UNITS = ("m", "rad", "m", "m", "m/s", "rad/s", "m/s", "m/s")
OUTPUT_NAME = "x_m_ddot"  # the body acceleration x_m'', m/s^2: the spec's output
UNITS = {**dict(zip(STATE_NAMES, STATE_UNITS)), OUTPUT_NAME: "m/s²"}  # for axis labels
# What a run can end as. "uncertain": it has a result, but its accuracy check did not reach
# the accuracy asked for (the result carries its error estimate, a wider error bar).
STATUSES = ("ok", "uncertain", "failed")
WITH_RESULT = ("ok", "uncertain")  # the statuses of a run that has a result


@dataclass(frozen=True)
class OutputGrid:
    """The sample grid of spec section 5: 0..t_end every dt (5001 samples by default)."""

    t_end: float = 50.0
    dt: float = 0.01

    def __post_init__(self):
        if not (math.isfinite(self.t_end) and self.t_end > 0):
            raise ValueError(f"t_end = {self.t_end!r} must be finite and > 0 (s)")
        if not (math.isfinite(self.dt) and 0 < self.dt <= self.t_end):
            raise ValueError(f"dt = {self.dt!r} must be finite and in (0, t_end] (s)")
        n = self.t_end / self.dt
        if abs(n - round(n)) > 1e-9 * n:
            raise ValueError(f"t_end = {self.t_end!r} must be a whole multiple of dt = {self.dt!r}")

    @property
    def n_samples(self) -> int:
        return int(round(self.t_end / self.dt)) + 1

    def times(self) -> np.ndarray:
        return np.arange(self.n_samples) * self.dt


@dataclass
class SolverStats:
    steps: int = 0
    function_evaluations: int = 0
    wall_s: float = 0.0


@dataclass(frozen=True)
class AccuracyCheck:
    """A run's accuracy check, as the model that ran it records it.

    Parameters
    ----------
    asked : float or None
        The relative accuracy the run was asked for (None: none asked).
    reached : bool or None
        Whether the check reached it; None where the run made no check (the analytic
        model's explicit path, whose error estimate is a worst case measured at its
        tolerance, not a comparison; an MBS run with ``accuracy_check=False``) or the
        check gave no verdict (a run that failed before it).
    estimate : float or None
        The check's estimate of the relative error it compared with `asked` (None: none).

    Example
    -------
    >>> AccuracyCheck(asked=1e-5, reached=False, estimate=8.7e-5).reached
    False
    """

    asked: float | None = None
    reached: bool | None = None
    estimate: float | None = None


@dataclass
class Response:
    """The result of one simulation: what the engine, the report and a notebook read.

    `status` is "ok", "uncertain" or "failed". When failed, `reason` says why and `rms`
    is None (never a number that could be mistaken for a result). "uncertain": the run
    has its result, but its accuracy check did not reach the accuracy asked for; its
    `error_estimate` says by how much. `error_estimate` is the run's estimated relative
    error of `rms` (None where the model gives none). `ok` is True for a run that has a
    result (ok or uncertain).

    A model says "ok" or "failed" and fills in `accuracy`, its record of the accuracy
    check (`AccuracyCheck`); an "ok" whose check did not reach the accuracy asked for
    (``accuracy.reached is False``) is "uncertain", decided here when the response is
    made (a model that completes its record later makes a new response with
    ``dataclasses.replace``, which decides again).
    """

    model: str
    kinematics: str
    params: ParameterSet
    solver: dict
    status: str
    reason: str = ""
    time: np.ndarray | None = None
    body_acceleration: np.ndarray | None = None  # x_m'' at each sample, m/s^2
    states: np.ndarray | None = None  # shape (n_samples, 8), columns STATE_NAMES
    rms: float | None = None  # m/s^2
    error_estimate: float | None = None  # estimated relative error of rms (None: unknown)
    metrics: dict = field(default_factory=dict)  # firetruck_core.metrics.METRICS, when ok
    stats: SolverStats = field(default_factory=SolverStats)
    accuracy: AccuracyCheck = field(default_factory=AccuracyCheck)  # the model's own record

    def __post_init__(self):
        if not isinstance(self.accuracy, AccuracyCheck):
            raise TypeError(f"accuracy must be an AccuracyCheck, not "
                            f"{type(self.accuracy).__name__}")
        if self.status not in STATUSES:
            raise ValueError(f"status {self.status!r} is not one of {', '.join(STATUSES)}")
        if self.status == "uncertain" and self.accuracy.reached is not False:
            raise ValueError("status 'uncertain' needs an accuracy check that did not reach "
                             "the accuracy asked for (accuracy.reached False)")
        if self.status == "ok" and self.accuracy.reached is False:
            self.status = "uncertain"

    @property
    def ok(self) -> bool:
        """Whether the run has a result (status "ok" or "uncertain")."""
        return self.status in WITH_RESULT

    @property
    def uncertain(self) -> bool:
        """Whether the run has a result whose accuracy check did not reach the accuracy
        asked for."""
        return self.status == "uncertain"

    @property
    def accuracy_reached(self) -> bool | None:
        """Whether the run's accuracy check reached the accuracy asked for (None where the
        run made no check): `accuracy.reached`."""
        return self.accuracy.reached

    @property
    def wall_s(self) -> float:
        return self.stats.wall_s

    def state(self, name: str) -> np.ndarray:
        """One state's time series by its name in STATE_NAMES, e.g. `r.state("phi")`."""
        if name not in STATE_NAMES:
            raise ValueError(f"unknown state {name!r}; states: {', '.join(STATE_NAMES)}")
        self._require_series()
        return self.states[:, STATE_NAMES.index(name)]

    def to_pandas(self):
        """The time series as a DataFrame indexed by time (s): the eight states and x_m''."""
        import pandas as pd

        self._require_series()
        frame = pd.DataFrame(self.states, columns=list(STATE_NAMES),
                             index=pd.Index(self.time, name="time_s"))
        frame[OUTPUT_NAME] = self.body_acceleration
        return frame

    # --- what follows from the states and the spec (sections 1-3) -------------------------
    # Deflections, forces, accelerations and energies are not stored: they follow from the
    # states, the parameters and the run's options (solver: gravity, rear_road, road,
    # linear_core) through the spec's kinematics and force laws, written out here once more
    # (a third implementation, for reading a response; neither model uses it).

    def road_input(self):
        """The road under both tires at the samples: u_f, u_r (m) and their rates (m/s).

        Returns
        -------
        pandas.DataFrame
            Columns u_f, u_r, u_f_dot, u_r_dot, indexed by time (s).

        Example
        -------
        >>> r = compare.simulate("analytic")               # doctest: +SKIP
        >>> round(r.road_input().u_r.iloc[0], 4)           # doctest: +SKIP
        -0.0192
        """
        import pandas as pd

        return pd.DataFrame(self._road_arrays(), index=pd.Index(self.time, name="time_s"))

    def _road_arrays(self) -> dict:
        """`road_input`'s columns as numpy arrays."""
        from .road import Drive, parse_road

        self._require_series()
        road = parse_road(self.solver.get("road", "sine"),
                          int(self.solver.get("road_seed", 0))).road(self.params)
        drive = Drive.of(self.params, self.solver.get("rear_road", "as-written"), road)
        (u_f, du_f), (u_r, du_r) = drive.front(self.time), drive.rear(self.time)
        return {"u_f": u_f, "u_r": u_r, "u_f_dot": du_f, "u_r_dot": du_r}

    def deflections(self, arrays: bool = False):
        """Spring deflections (m, + = extension, from the unloaded length) and their rates.

        D_sf = x_m - x_f - a*s, D_sr = x_m - x_r + b*s, D_tf = x_f - u_f, D_tr = x_r - u_r
        with s = sin(phi) for exact kinematics and s = phi for small-angle (the run's own,
        `kinematics`); the rates with cos(phi) (exact) or 1 (small-angle) on phi'. With
        gravity the states are measured from the static equilibrium, so each deflection
        includes its static part (`firetruck_core.static_deflections`).

        Parameters
        ----------
        arrays : bool
            True: the columns as a dict of numpy arrays (no pandas: for metrics of many
            runs).

        Returns
        -------
        pandas.DataFrame
            Columns D_sf, D_sr, D_tf, D_tr, D_sf_dot, D_sr_dot, D_tf_dot, D_tr_dot.

        Example
        -------
        >>> r = compare.simulate("mbs")                    # doctest: +SKIP
        >>> r.deflections().D_sr.abs().max()               # doctest: +SKIP
        0.0491...
        """
        import pandas as pd

        from .statics import static_deflections

        self._require_series()
        p = self.params
        x_m, phi, x_f, x_r, v_m, w, v_f, v_r = self.states.T
        s, c = (np.sin(phi), np.cos(phi)) if self.kinematics == "exact" else (phi, 1.0)
        D0 = (static_deflections(p, float(self.solver.get("linear_core", 0.0)))
              if self.solver.get("gravity") else (0.0, 0.0, 0.0, 0.0))
        road = self._road_arrays()
        u_f, u_r, du_f, du_r = (road[n] for n in ("u_f", "u_r", "u_f_dot", "u_r_dot"))
        out = {
            "D_sf": D0[0] + x_m - x_f - p.a * s, "D_sr": D0[1] + x_m - x_r + p.b * s,
            "D_tf": D0[2] + x_f - u_f, "D_tr": D0[3] + x_r - u_r,
            "D_sf_dot": v_m - v_f - p.a * c * w, "D_sr_dot": v_m - v_r + p.b * c * w,
            "D_tf_dot": v_f - du_f, "D_tr_dot": v_r - du_r,
        }
        return out if arrays else pd.DataFrame(out, index=pd.Index(self.time, name="time_s"))

    def _law(self, k: float, n: float, x: np.ndarray) -> np.ndarray:
        """k sgn(x) |x|**n (spec section 2), with the run's linear core for n < 1."""
        core = float(self.solver.get("linear_core", 0.0))
        out = k * np.sign(x) * np.abs(x) ** n
        if n < 1.0 and core > 0.0:
            out = np.where(np.abs(x) < core, k * core ** (n - 1.0) * x, out)
        return out

    def _law_energy(self, k: float, n: float, x: np.ndarray) -> np.ndarray:
        """The energy the spring law `_law` stores at deflection x (J)."""
        core = float(self.solver.get("linear_core", 0.0))
        out = k * np.abs(x) ** (n + 1.0) / (n + 1.0)
        if n < 1.0 and core > 0.0:  # the line inside the core, the law (shifted) outside
            outside = out + k * core ** (n + 1.0) * (0.5 - 1.0 / (n + 1.0))
            out = np.where(np.abs(x) < core, 0.5 * k * core ** (n - 1.0) * x * x, outside)
        return out

    def forces(self, deflections=None, arrays: bool = False):
        """The connector forces of spec section 2 (N, + = tension) and their parts.

        F_sf = spring(k_fs, s_fs, D_sf) + damper(c_fs, d_fs, D_sf'), and so on; the columns
        F_sf, F_sr, F_tf, F_tr, their spring parts (..._spring) and damper parts
        (..._damper).

        Parameters
        ----------
        deflections : pandas.DataFrame or dict, optional
            This run's `deflections()`, when the caller has them already (not recomputed).
        arrays : bool
            True: the columns as a dict of numpy arrays (no pandas).

        Returns
        -------
        pandas.DataFrame

        Example
        -------
        >>> F = compare.simulate("analytic").forces()      # doctest: +SKIP
        >>> list(F.columns[:4])                            # doctest: +SKIP
        ['F_sf', 'F_sr', 'F_tf', 'F_tr']
        """
        D = self.deflections(arrays=True) if deflections is None else deflections
        p = self.params
        out = {}
        for name, k, n, c, d in (("sf", p.k_fs, p.s_fs, p.c_fs, p.d_fs),
                                 ("sr", p.k_rs, p.s_rs, p.c_rs, p.d_rs),
                                 ("tf", p.k_ft, p.s_ft, p.c_ft, 1.0),
                                 ("tr", p.k_rt, p.s_rt, p.c_rt, 1.0)):
            spring = self._law(k, n, np.asarray(D[f"D_{name}"]))
            rate = np.asarray(D[f"D_{name}_dot"])
            damper = c * rate if d == 1.0 else self._law(c, d, rate)
            out[f"F_{name}"] = spring + damper
            out[f"F_{name}_spring"], out[f"F_{name}_damper"] = spring, damper
        if arrays:
            return out
        import pandas as pd

        order = [f"F_{n}" for n in ("sf", "sr", "tf", "tr")]
        frame = pd.DataFrame(out, index=pd.Index(self.time, name="time_s"))
        return frame[order + [c for c in frame.columns if c not in order]]

    def accelerations(self):
        """x_m'', phi'', x_f'', x_r'' from the equations of motion (spec section 3) at the
        samples, with the run's kinematics (the moment arm cos(phi) when exact) and gravity.

        The x_m'' column is the run's own `body_acceleration` recomputed from its states: the
        two agree to the models' round-off.

        Returns
        -------
        pandas.DataFrame
            Columns x_m_ddot (m/s^2), phi_ddot (rad/s^2), x_f_ddot, x_r_ddot (m/s^2).

        Example
        -------
        >>> r = compare.simulate("mbs")                    # doctest: +SKIP
        >>> bool(abs(r.accelerations().x_m_ddot - r.body_acceleration).max() < 1e-12)  # doctest: +SKIP
        True
        """
        from .constants import G

        F, p = self.forces(), self.params
        g = G if self.solver.get("gravity") else 0.0
        c = np.cos(self.state("phi")) if self.kinematics == "exact" else 1.0
        F_sf, F_sr, F_tf, F_tr = (F[n].to_numpy() for n in ("F_sf", "F_sr", "F_tf", "F_tr"))
        frame = F[[]].copy()
        frame["x_m_ddot"] = (-F_sf - F_sr) / p.m - g
        frame["phi_ddot"] = c * (p.a * F_sf - p.b * F_sr) / p.J
        frame["x_f_ddot"] = (F_sf - F_tf) / p.m_f - g
        frame["x_r_ddot"] = (F_sr - F_tr) / p.m_r - g
        return frame

    def energy(self):
        """The energy flow (J): what the road put in, what the dampers took out, what is held.

        kinetic = (m x_m'^2 + J phi'^2 + m_f x_f'^2 + m_r x_r'^2) / 2; stored = the four
        springs' energy plus the weights' potential (with gravity), both relative to t = 0;
        dissipated = the integral of the dampers' power (F_damper D'), road_work = the
        integral of the road's power on the tires (-F_tf u_f' - F_tr u_r'); both integrals
        by Simpson's rule on the samples. residual = kinetic + stored + dissipated -
        road_work: zero for a model that keeps the balance, up to the quadrature's error,
        which is set by the sample interval: at the nominal point about 2e-3 of the road
        work on the spec's 0.01 s grid, 5e-7 on a 1 ms grid (`grid=OutputGrid(t_end,
        0.001)`; the axle hop near 9 Hz and the dampers' |D'|**d are what the samples
        must resolve).

        Returns
        -------
        pandas.DataFrame
            Columns kinetic, stored, dissipated, road_work, residual, and the power columns
            dissipation_power, road_power (W).

        Example
        -------
        >>> fine = OutputGrid(t_end=10.0, dt=0.001)
        >>> e = compare.simulate("analytic", grid=fine).energy()   # doctest: +SKIP
        >>> e.residual.abs().max() / e.road_work.abs().max() < 1e-5  # doctest: +SKIP
        True
        """
        from scipy.integrate import cumulative_simpson

        from .constants import G

        D, F, p = self.deflections(), self.forces(), self.params
        road = self.road_input()
        x_m, phi, x_f, x_r, v_m, w, v_f, v_r = self.states.T
        kinetic = 0.5 * (p.m * v_m ** 2 + p.J * w ** 2 + p.m_f * v_f ** 2 + p.m_r * v_r ** 2)
        springs = sum(self._law_energy(k, n, D[f"D_{name}"].to_numpy())
                      for name, k, n in (("sf", p.k_fs, p.s_fs), ("sr", p.k_rs, p.s_rs),
                                         ("tf", p.k_ft, p.s_ft), ("tr", p.k_rt, p.s_rt)))
        g = G if self.solver.get("gravity") else 0.0
        stored = springs + g * (p.m * x_m + p.m_f * x_f + p.m_r * x_r)
        stored = stored - stored[0]
        dissipation = sum(F[f"F_{n}_damper"].to_numpy() * D[f"D_{n}_dot"].to_numpy()
                          for n in ("sf", "sr", "tf", "tr"))
        road_power = (-F["F_tf"].to_numpy() * road["u_f_dot"].to_numpy()
                      - F["F_tr"].to_numpy() * road["u_r_dot"].to_numpy())
        frame = F[[]].copy()
        frame["kinetic"] = kinetic - kinetic[0]
        frame["stored"] = stored
        frame["dissipated"] = cumulative_simpson(dissipation, x=self.time, initial=0.0)
        frame["road_work"] = cumulative_simpson(road_power, x=self.time, initial=0.0)
        frame["residual"] = (frame["kinetic"] + frame["stored"] + frame["dissipated"]
                             - frame["road_work"])
        frame["dissipation_power"] = dissipation
        frame["road_power"] = road_power
        return frame

    def plot(self, names=(OUTPUT_NAME,), ax=None, **line_options):
        """Plot x_m'' (or the given states) against time on `ax` (a new figure if None).

        Returns the axes. The caller's pyplot backend is used; nothing is switched.
        """
        self._require_series()
        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.figure().add_subplot()
        label = line_options.pop("label", self.model)
        for name in names:
            y = self.body_acceleration if name == OUTPUT_NAME else self.state(name)
            ax.plot(self.time, y, label=f"{label}: {name}" if len(names) > 1 else label,
                    **line_options)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(", ".join(f"{n} [{UNITS[n]}]" for n in names))
        ax.legend()
        return ax

    def _require_series(self) -> None:
        if not self.ok or self.states is None:
            raise ValueError(f"this {self.model} run has no time series "
                             f"(status {self.status}: {self.reason or 'no data'})")

    def summary(self) -> dict:
        """JSON-ready record: the CLI's `simulate --json` object."""
        return {
            "model": self.model,
            "kinematics": self.kinematics,
            "status": self.status,
            "reason": self.reason,
            "rms": self.rms,
            "error_estimate": self.error_estimate,
            "accuracy_reached": self.accuracy_reached,
            "accuracy": asdict(self.accuracy),
            "metrics": self.metrics,
            "params": self.params.to_dict(),
            "param_set": self.params.name,
            "solver": self.solver,
            "stats": asdict(self.stats),
            "wall_s": self.stats.wall_s,
        }


def failed(model: str, kinematics: str, params: ParameterSet, solver: dict, reason: str,
           stats: SolverStats | None = None,
           accuracy: AccuracyCheck | None = None) -> Response:
    """A failed run's Response: its `reason`, no result (`accuracy`: what its check recorded
    before it failed, if anything)."""
    return Response(model=model, kinematics=kinematics, params=params, solver=solver,
                    status="failed", reason=reason, stats=stats or SolverStats(),
                    accuracy=accuracy or AccuracyCheck())
