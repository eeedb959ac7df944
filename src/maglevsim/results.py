"""Results of a run: arrays (time last), the case that made them and how they were computed
(:class:`SolverInfo`); no live models. The fields are declared in :mod:`maglevsim.schema`;
conversion to xarray and files lives in :mod:`maglevsim.io` (imported only when asked for)."""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from . import schema
from .case import Case
from .errors import ParameterError, brief, check_nonnegative, check_numbers
from .vehicle import GRAVITY

__all__ = ["Result", "SolverInfo", "run_message"]


def run_message(steady_state: bool, units_simulated: int, change_history: np.ndarray,
                steady_tol: float, max_units: int) -> str:
    """How a run ended, in one sentence (:attr:`SolverInfo.message`)."""
    if steady_state:
        return f"steady state after {int(units_simulated)} units"
    last = (f" (last change {float(change_history[-1]):.3g} y_m)"
            if np.size(change_history) else "")
    return (f"steady-state tolerance {steady_tol:g} not met within max_units = "
            f"{int(max_units)}{last}")


@dataclass(frozen=True, eq=False)
class SolverInfo:
    """How a run was computed: the step, the cost counters and how it ended.

    The fields are :data:`maglevsim.schema.SOLVER_FIELDS`; each is also readable on the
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
        Change of the entry state per unit, in units of y_m (1).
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


@dataclass(frozen=True, eq=False)
class Result:
    """The steady-state passage of one guideway unit.

    Array attributes have time as the last axis. The fields are
    :data:`maglevsim.schema.RESULT_FIELDS` (plus ``case`` and ``solver``); every field of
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
                and all(schema.values_equal(getattr(self, f.name), getattr(other, f.name))
                        for f in schema.RESULT_FIELDS))

    __hash__ = None  # type: ignore[assignment]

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
        floats (JSON writes them as ``"0.5"``). The keys of :data:`maglevsim.schema.JSON_ALIASES`
        (``max_car_accel``, ...) are kept next to their current names for the tools that read
        the JSON.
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
            "car_acceleration_peak_to_peak": [float(v) for v in np.ptp(car, axis=1)],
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
        return out

    def periodic_car_acceleration(self, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Car-body accelerations over at least ``duration`` s, from the steady-state period.

        In steady state on a smooth guideway the response repeats every unit crossing
        ``L_u / v`` (= ``steps_per_unit`` steps); the last simulated period is repeated a whole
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
        n = self.steps_per_unit
        period = self.car_acceleration[:, -n:]
        reps = max(1, int(np.ceil(duration / (n * self.dt) - 1e-9)))
        acc = np.tile(period, (1, reps))
        return np.arange(acc.shape[1]) * self.dt, acc

    def comfort(self, *, duration: float = 20.0, criteria=None) -> list[dict]:
        """Ride comfort of each car body (:func:`maglevsim.comfort.comfort_summary`).

        Computed on :meth:`periodic_car_acceleration` over ``duration`` s (whole periods, so
        the PSD resolution is ``1 / record length``; rectangular window, exact lines): PSD
        (g^2/Hz), third-octave band mean squares, ISO 2631-1 a_w and comfort band, Sperling
        Wz, margins against the criteria. Indices other than the PSD do not depend on
        ``duration``; ``duration=0`` uses one period (cheapest).
        """
        from . import comfort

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

    def plot(self, kind: str = "midspan_deflection", ax=None):
        """Draw one of :data:`maglevsim.plotting.KINDS`; returns the matplotlib Axes."""
        from . import plotting

        return plotting.plot_result(self, kind, ax=ax)


def _solver_property(f: schema.Field) -> property:
    def get(self: Result):
        return getattr(self.solver, f.name)

    unit = f" ({f.units})" if f.units else ""
    return property(get, doc=f"{f.long_name}{unit}: ``self.solver.{f.name}``.")


for _f in schema.SOLVER_FIELDS:  # res.dt, res.units_simulated, ...: read from res.solver
    setattr(Result, _f.name, _solver_property(_f))
del _f
