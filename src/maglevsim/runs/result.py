"""Results of a run: arrays (time last), the case that made them and how they were computed
(:class:`SolverInfo`); no live models. The fields are declared in :mod:`maglevsim.runs.schema`;
conversion to xarray and files lives in :mod:`maglevsim.io` (imported only when asked for)."""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..errors import ParameterError, brief, check_choice, check_nonnegative, check_numbers
from ..model.case import Case
from ..model.vehicle import GRAVITY
from . import schema

if TYPE_CHECKING:
    from ..stability.periodic import PeriodicStability

__all__ = ["Result", "SolverInfo", "run_message"]


def _g(x: float) -> str:
    """A number in four significant digits (reprs)."""
    return f"{float(x):.4g}"


def html_table(title: str, rows: list[tuple[str, str]]) -> str:
    """A small HTML table of (quantity, value) rows under a bold title (``_repr_html_``)."""
    from html import escape

    body = "".join(f"<tr><td style='text-align:left'>{escape(k)}</td>"
                   f"<td style='text-align:left'>{escape(v)}</td></tr>" for k, v in rows)
    return (f"<div><b>{escape(title)}</b><table><tbody>{body}</tbody></table></div>")


def case_line(case: Case, coupling: str) -> str:
    """The case in a few words: ``cai-chen: 2 cars x 8 magnets, single, 10 modes, coupled``."""
    v, gw = case.vehicle, case.guideway
    name = f"{case.name}: " if case.name else ""
    return (f"{name}{v.n_cars} car{'s' if v.n_cars != 1 else ''} x {v.n_magnets} "
            f"magnet{'s' if v.n_magnets != 1 else ''}, {gw.span_type} span, "
            f"{gw.n_modes} modes, {coupling}")


def run_message(steady_state: bool, units_simulated: int, change_history: np.ndarray,
                steady_tol: float, max_units: int) -> str:
    """How a run ended, in one sentence (:attr:`SolverInfo.message`)."""
    if steady_state:
        return f"steady state after {int(units_simulated)} units"
    last = (f" (last change {float(change_history[-1]):.3g} car y_m)"
            if np.size(change_history) else "")
    return (f"steady-state tolerance {steady_tol:g} not met within max_units = "
            f"{int(max_units)}{last}")


@dataclass(frozen=True, eq=False)
class SolverInfo:
    """How a run was computed: the step, the cost counters and how it ended.

    The fields are :data:`maglevsim.runs.schema.SOLVER_FIELDS`; each is also readable on the
    :class:`Result` (``res.dt`` is ``res.solver.dt``). Equality (``==``) is exact.

    Attributes
    ----------
    dt : float
        Step used, s.
    dt_criterion : str
        Which criterion chose dt.
    steps_per_unit : int
        Steps per unit crossing time ``L_u / v``.
    dt_aligned : bool
        Whether every magnet reaches every support at a step boundary.
    stability_limit : float
        RK4 stability limit of dt, s.
    n_slots : int
        Guideway units held in the solver's ring of slots.
    units_simulated : int
        Guideway units crossed.
    steady_state : bool
        Whether the steady-state tolerance was met within ``max_units``.
    message : str
        How the run ended, in words.
    extrapolations, rhs_evals, steps, passes_total, passes_max : int
        Cost counters: fixed-point extrapolations, right-hand-side evaluations, steps, and
        partitioned passes (iterated/staggered: total, and the most in one step).
    change_history : ndarray, (n_checks,)
        Change of the entry state per unit, in units of y_m of one car's weight (1; the
        steady-state test's scale, :func:`maglevsim.solver.steady.steady_scale`).
    """

    dt: float
    dt_criterion: str
    steps_per_unit: int
    dt_aligned: bool
    stability_limit: float
    n_slots: int
    units_simulated: int
    steady_state: bool
    message: str
    extrapolations: int
    rhs_evals: int
    steps: int
    passes_total: int
    passes_max: int
    change_history: np.ndarray

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SolverInfo):
            return NotImplemented
        return all(schema.values_equal(getattr(self, f.name), getattr(other, f.name))
                   for f in schema.SOLVER_FIELDS)

    __hash__ = None  # type: ignore[assignment]

    @property
    def passes_mean(self) -> float:
        """Partitioned passes per step, on average."""
        return self.passes_total / max(1, self.steps)

    def _summary_rows(self) -> list[tuple[str, str]]:
        n = int(np.size(self.change_history))
        last = f", last {_g(self.change_history[-1])} car y_m" if n else ""
        return [
            ("ended", self.message),
            ("dt", f"{_g(self.dt)} s ({self.dt_criterion}; stability limit "
                   f"{_g(self.stability_limit)} s; "
                   f"{'aligned' if self.dt_aligned else 'not aligned'})"),
            ("steps", f"{self.steps} ({self.steps_per_unit} per unit, "
                      f"{self.units_simulated} units, {self.n_slots} slots)"),
            ("cost", f"{self.rhs_evals} rhs evaluations, {self.extrapolations} extrapolations, "
                     f"passes {self.passes_total} (max {self.passes_max} per step)"),
            ("change_history", f"{n} values{last}"),
        ]

    def __repr__(self) -> str:
        return "SolverInfo(" + "; ".join(f"{k}: {v}" for k, v in self._summary_rows()) + ")"

    def _repr_html_(self) -> str:
        return html_table("SolverInfo", self._summary_rows())


@dataclass(frozen=True, eq=False)
class Result:
    """The steady-state passage of one guideway unit.

    Array attributes have time as the last axis. The fields are
    :data:`maglevsim.runs.schema.RESULT_FIELDS` (plus ``case`` and ``solver``); every field of
    :class:`SolverInfo` is also an attribute (``res.dt``, ``res.units_simulated``,
    ``res.steady_state``, ...). Equality (``==``) compares the case and every field exactly.

    Attributes
    ----------
    case : Case
    speed : float
        m/s.
    coupling : str
    time : ndarray, (n_t,)
        s, covering the passage of the reported unit (front magnet entering to rear leaving),
        or the whole run with ``SolverSettings(keep_history=True)``.
    dof_labels : tuple of str
    displacement, velocity, acceleration : ndarray, (n_dof, n_t)
        Vehicle DOFs (m, m/s, m/s^2; rad for pitch), absolute (static sag included).
    magnet_force : ndarray, (n_magnets, n_t)
        Force F_ij of each magnet on the guideway, N (upward positive).
    guideway_input : ndarray, (n_magnets, n_t)
        Guideway deflection u_ij under each magnet, m.
    unit_time : ndarray, (n_u,)
        s, the reported unit's passage followed by its free vibration.
    unit_modal : ndarray, (n_modes, n_u)
        Its modal coordinates, m.
    obs_xi : ndarray, (n_obs,)
        Observation points x / L.
    max_deflection : ndarray, (n_obs,)
        max |w| at the observation points over passage and free vibration, m.
    unit_peaks : ndarray, (n_released, n_obs)
        The same for every unit released, in order (shows the approach to steady state), m.
    static_deflection : float
        y_m = W L^3 / (48 EI) with W the whole vehicle's weight, m.
    solver : SolverInfo
        The step, the cost counters and how the run ended.
    stability : maglevsim.stability.periodic.PeriodicStability or None
        The stability of the periodic steady state (spectral radius of the unit-to-unit map,
        verdict, rate), or "not computed" and why (``simulate(stability=...)``); ``None``
        for a result file written before it existed.
    """

    case: Case
    speed: float
    coupling: str
    time: np.ndarray
    dof_labels: tuple[str, ...]
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    magnet_force: np.ndarray
    guideway_input: np.ndarray
    unit_time: np.ndarray
    unit_modal: np.ndarray
    obs_xi: np.ndarray
    max_deflection: np.ndarray
    unit_peaks: np.ndarray
    static_deflection: float
    solver: SolverInfo
    stability: PeriodicStability | None = None
    if TYPE_CHECKING:  # SolverInfo's fields, read through to self.solver (below the class)
        dt: ClassVar[float]
        dt_criterion: ClassVar[str]
        steps_per_unit: ClassVar[int]
        dt_aligned: ClassVar[bool]
        stability_limit: ClassVar[float]
        n_slots: ClassVar[int]
        units_simulated: ClassVar[int]
        steady_state: ClassVar[bool]
        message: ClassVar[str]
        extrapolations: ClassVar[int]
        rhs_evals: ClassVar[int]
        steps: ClassVar[int]
        passes_total: ClassVar[int]
        passes_max: ClassVar[int]
        change_history: ClassVar[np.ndarray]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Result):
            return NotImplemented
        return (self.case == other.case and self.solver == other.solver
                and self.stability == other.stability
                and all(schema.values_equal(getattr(self, f.name), getattr(other, f.name))
                        for f in schema.RESULT_FIELDS))

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------ display
    def _summary_rows(self) -> list[tuple[str, str]]:
        ratios = ", ".join(f"{_g(r)} at xi = {xi:g}" for xi, r in self.deflection_ratio.items())
        duration = float(self.time[-1] - self.time[0]) if self.time.size else 0.0
        return [
            ("case", case_line(self.case, self.coupling)),
            ("speed", f"{_g(self.speed)} m/s (v/v_c = {_g(self.speed_ratio)})"),
            ("max deflection / y_m", f"{ratios} (y_m = {_g(self.static_deflection)} m)"),
            ("max |car acceleration|", f"{_g(np.abs(self.car_acceleration).max())} m/s^2"),
            ("max |magnet acceleration|",
             f"{_g(np.abs(self.magnet_acceleration).max())} m/s^2"),
            ("histories", f"{self.time.size} samples over {_g(duration)} s, "
                          f"{len(self.dof_labels)} DOFs; unit: {self.unit_time.size} samples"),
            ("solver", f"{self.solver.message}, dt = {_g(self.dt)} s ({self.dt_criterion})"),
        ] + ([("stability", self.stability.text())] if self.stability is not None else [])

    def __repr__(self) -> str:
        rows = self._summary_rows()
        return ("<Result " + rows[0][1] + "\n"
                + "\n".join(f"  {k}: {v}" for k, v in rows[1:]) + ">")

    def _repr_html_(self) -> str:
        return html_table("maglevsim Result", self._summary_rows())

    def to_dataframe(self, which: str = "vehicle"):
        """The histories as a :class:`pandas.DataFrame`, units in ``df.attrs["units"]``.

        Parameters
        ----------
        which : {"vehicle", "deflection"}
            ``"vehicle"``: indexed by :attr:`time` (``"time"``, s), one column per DOF and
            quantity, ``<dof>_displacement`` (m; rad for pitch), ``<dof>_velocity`` (m/s),
            ``<dof>_acceleration`` (m/s^2) in the order of :attr:`dof_labels` (``car1``,
            ``pitch1``, ``magnet1.1``, ...), then per magnet ``<magnet>_force`` (N, on the
            guideway, upward) and ``<magnet>_guideway_input`` (m).
            ``"deflection"``: indexed by :attr:`unit_time` (``"unit_time"``, s), the reported
            unit's deflection at each observation point, ``w_xi<xi>`` (m, :meth:`deflection`).

        Examples
        --------
        >>> df = res.to_dataframe()                                  # doctest: +SKIP
        >>> df.attrs["units"]["car1_acceleration"]                   # doctest: +SKIP
        'm/s^2'
        """
        import pandas as pd

        which = check_choice("which", which, ("vehicle", "deflection"))
        cols: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        if which == "deflection":
            for xi, row in zip(self.obs_xi, self.deflection(self.obs_xi), strict=True):
                cols[f"w_xi{xi:g}"] = row
                units[f"w_xi{xi:g}"] = "m"
            df = pd.DataFrame(cols, index=pd.Index(self.unit_time, name="unit_time"))
            df.attrs["units"] = {"unit_time": "s", **units}
            return df
        for i, lab in enumerate(self.dof_labels):
            rot = lab.startswith("pitch")
            for name, arr, u, u_rot in (("displacement", self.displacement, "m", "rad"),
                                        ("velocity", self.velocity, "m/s", "rad/s"),
                                        ("acceleration", self.acceleration, "m/s^2",
                                         "rad/s^2")):
                cols[f"{lab}_{name}"] = arr[i]
                units[f"{lab}_{name}"] = u_rot if rot else u
        magnets = [lab for lab in self.dof_labels if lab.startswith("magnet")]
        for j, lab in enumerate(magnets):
            cols[f"{lab}_force"] = self.magnet_force[j]
            units[f"{lab}_force"] = "N"
            cols[f"{lab}_guideway_input"] = self.guideway_input[j]
            units[f"{lab}_guideway_input"] = "m"
        df = pd.DataFrame(cols, index=pd.Index(self.time, name="time"))
        df.attrs["units"] = {"time": "s", **units}
        return df

    # ------------------------------------------------------------------ derived
    @property
    def critical_speed(self) -> float:
        """v_c, m/s."""
        return self.case.guideway.critical_speed

    @property
    def speed_ratio(self) -> float:
        """v / v_c."""
        return self.speed / self.critical_speed

    @property
    def deflection_ratio(self) -> dict[float, float]:
        """Y_g = max |w| / y_m keyed by xi (``{0.5: ..., 1.5: ...}``)."""
        return {float(xi): float(p / self.static_deflection)
                for xi, p in zip(self.obs_xi, self.max_deflection, strict=True)}

    def _rows(self, prefix: str) -> np.ndarray:
        return np.array([i for i, lab in enumerate(self.dof_labels) if lab.startswith(prefix)])

    @property
    def car_acceleration(self) -> np.ndarray:
        """Car-body heave accelerations, m/s^2, (n_cars, n_t)."""
        return self.acceleration[self._rows("car")]

    @property
    def magnet_acceleration(self) -> np.ndarray:
        """Magnet accelerations, m/s^2, (n_magnets, n_t)."""
        return self.acceleration[self._rows("magnet")]

    def deflection(self, xi: float | np.ndarray) -> np.ndarray:
        """Deflection of the reported unit at ``xi = x / L`` over ``unit_time``, m, (n_x, n_u)."""
        gw = self.case.guideway
        xs = check_numbers("xi", xi, scalar=True, allowed="a finite number or a list of them "
                           "(x / L)")
        return gw.deflection(self.unit_modal, np.array(xs) * gw.span_length)

    def summary(self) -> dict:
        """Scalar metrics (SI; accelerations also in g) as a JSON-able dict.

        This is the document ``maglevsim run --json`` prints. Deflections are keyed by xi as
        floats (JSON writes them as ``"0.5"``). The keys of
        :data:`maglevsim.runs.schema.JSON_ALIASES`
        (``max_car_accel``, ...) are kept next to their current names for the tools that read
        the JSON. ``"stability"``: :meth:`PeriodicStability.summary
        <maglevsim.stability.periodic.PeriodicStability.summary>` of :attr:`stability` (absent
        for a result read from a file written before it existed).
        """
        car = self.car_acceleration
        mag = self.magnet_acceleration
        max_car = float(np.abs(car).max())
        max_mag = float(np.abs(mag).max())
        out = {
            "speed": float(self.speed),
            "speed_ratio": float(self.speed_ratio),
            "critical_speed": float(self.critical_speed),
            "crossing_frequency": float(self.speed / self.case.guideway.span_length),
            "static_deflection": float(self.static_deflection),
            "max_deflection": {float(xi): float(p) for xi, p in
                               zip(self.obs_xi, self.max_deflection, strict=True)},
            "max_deflection_ratio": self.deflection_ratio,
            "max_car_acceleration": max_car,
            "max_car_acceleration_g": max_car / GRAVITY,
            "car_acceleration_peak_to_peak": [float(v) for v in
                                              self.car_acceleration_peak_to_peak],
            "max_magnet_acceleration": max_mag,
            "max_magnet_acceleration_g": max_mag / GRAVITY,
            "units_simulated": int(self.units_simulated),
            "steady_state": bool(self.steady_state),
            "message": self.solver.message,
            "dt": float(self.dt),
            "dt_criterion": self.dt_criterion,
            "coupling": self.coupling,
            "n_cars": self.case.vehicle.n_cars,
            "n_magnets": self.case.vehicle.n_magnets,
            "guideway": self.case.guideway.span_type,
            "n_modes": self.case.guideway.n_modes,
            "extrapolations": int(self.extrapolations),
            "rhs_evals": int(self.rhs_evals),
            "steps": int(self.steps),
            "passes_max": int(self.passes_max),
            "passes_mean": float(self.solver.passes_mean),
        }
        for old, new in schema.JSON_ALIASES.items():
            out[old] = out[new]
        if self.stability is not None:  # the periodic steady state's (issue 13)
            out["stability"] = self.stability.summary()
        return out

    @property
    def last_period(self) -> slice:
        """The samples of the last simulated unit period (``L_u / v``): in steady state, the
        one period of the periodic response (the passage before it spans unit crossings
        that are not yet periodic)."""
        n = self.steps_per_unit
        if self.time.size > 1:  # a history recorded every k-th step holds n / k per period
            n = max(1, int(round(n * self.dt / float(self.time[1] - self.time[0]))))
        return slice(max(0, self.time.size - n), self.time.size)

    @property
    def car_acceleration_peak_to_peak(self) -> np.ndarray:
        """Peak-to-peak car-body acceleration of each car over :attr:`last_period`, m/s^2,
        (n_cars,)."""
        return np.ptp(self.car_acceleration[:, self.last_period], axis=1)

    def periodic_car_acceleration(self, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Car-body accelerations over at least ``duration`` s, from the steady-state period.

        In steady state on a smooth guideway the response repeats every unit crossing
        ``L_u / v`` (= ``steps_per_unit`` steps; :attr:`last_period` of the recorded ones); the
        last simulated period is repeated a whole
        number of times, so a rectangular-window periodogram of it has exact lines at multiples
        of ``v / L_u``. Meaningful only for ``steady_state`` results.

        Returns
        -------
        time : ndarray, (n,)
            s, from 0.
        acceleration : ndarray, (n_cars, n)
            m/s^2.
        """
        duration = check_nonnegative("duration", duration,
                                     allowed="a finite number >= 0 (s)")
        period = self.car_acceleration[:, self.last_period]
        h = self.dt * int(self.case.solver.record_every)  # the recorded samples' spacing
        reps = max(1, int(np.ceil(duration / (period.shape[1] * h) - 1e-9)))
        acc = np.tile(period, (1, reps))
        return np.arange(acc.shape[1]) * h, acc

    def comfort(self, *, duration: float = 20.0, criteria=None) -> list[dict]:
        """Ride comfort of each car body (:func:`maglevsim.comfort.comfort_summary`).

        Computed on :meth:`periodic_car_acceleration` over ``duration`` s (whole periods, so
        the PSD resolution is ``1 / record length``; rectangular window, exact lines): PSD
        (g^2/Hz), third-octave band mean squares, ISO 2631-1 a_w and comfort band, Sperling
        Wz, margins against the criteria. Indices other than the PSD do not depend on
        ``duration``; ``duration=0`` uses one period (cheapest).
        """
        from .. import comfort

        if criteria is not None:
            allowed = "None or a list of criterion names or paths (['iso2631-comfort'])"
            if isinstance(criteria, (str, bytes, os.PathLike)) or not isinstance(
                    criteria, Iterable):
                raise ParameterError("criteria", brief(criteria), allowed)
            criteria = list(criteria)
            for i, c in enumerate(criteria):
                if not isinstance(c, (str, os.PathLike)):
                    raise ParameterError(f"criteria[{i}]", brief(c), allowed)
        t, acc = self.periodic_car_acceleration(duration)
        return comfort.comfort_summary(t, acc, criteria=criteria, window="boxcar")

    def plot(self, kind: str = "midspan_deflection", ax=None, *, label: str | None = None,
             **line_kwargs):
        """Draw one of :data:`maglevsim.plotting.KINDS`; returns the matplotlib Axes.

        Parameters
        ----------
        kind : str
            ``"midspan_deflection"``, ``"car_acceleration"`` or ``"magnet_acceleration"``.
        ax : matplotlib Axes, optional
            Draw into it (to overlay runs); default a new figure.
        label : str, optional
            Names this run's lines in the (one) legend.
        **line_kwargs
            Passed to :meth:`matplotlib.axes.Axes.plot` (``color``, ``linestyle``, ...), and
            ``units`` to the plot function.

        Examples
        --------
        >>> ax = res_a.plot(label="coupled")                         # doctest: +SKIP
        >>> res_b.plot(ax=ax, label="uncoupled", linestyle="--")     # doctest: +SKIP
        """
        from .. import plotting

        return plotting.plot_result(self, kind, ax=ax, label=label, **line_kwargs)


def _solver_property(f: schema.Field) -> property:
    def get(self: Result):
        return getattr(self.solver, f.name)

    unit = f" ({f.units})" if f.units else ""
    return property(get, doc=f"{f.long_name}{unit}: ``self.solver.{f.name}``.")


for _f in schema.SOLVER_FIELDS:  # res.dt, res.units_simulated, ...: read from res.solver
    setattr(Result, _f.name, _solver_property(_f))
del _f
