"""The results schema: every field of :class:`~maglevsim.Result`, :class:`SolverInfo` and
:class:`~maglevsim.batch.sweep.SweepResult`, declared once.

Each table row (:class:`Field`) gives a field's name (the Python attribute and the netCDF
variable or attribute), its dimensions, units, long name and dtype. The tables drive equality
(``==``), the sweep's per-point checkpoints, ``to_xarray`` / ``from_xarray`` and so the netCDF
files (:mod:`maglevsim.io`), :meth:`SweepResult.at` and :meth:`SweepResult.metric`.

Adding a sweep metric is one line in :data:`SWEEP_FIELDS`: a :class:`Field` with a ``point``
function (the value at one speed from a :class:`~maglevsim.batch.sweep.Point`) and, to make
:meth:`SweepResult.metric` / ``peak`` know it, a ``metric`` name.

This module imports only numpy: physics modules may import it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Field", "RESULT_FIELDS", "SOLVER_FIELDS", "SWEEP_HEADER", "SWEEP_FIELDS",
           "JSON_ALIASES", "FORMAT1_NAMES", "DTYPES", "by_name", "values_equal",
           "EMS_RESULT_FIELDS", "STABILITY_FIELDS"]

#: the dtypes a field may have
DTYPES = ("float64", "int64", "bool", "str")


@dataclass(frozen=True)
class Field:
    """One field of a results object.

    Attributes
    ----------
    name : str
        Attribute name; also the netCDF variable (or, for a scalar, attribute) unless ``var``.
    dims : tuple of str
        Dimension names, ``()`` for a scalar (stored as a netCDF attribute).
    units : str
        SI units; ``"1"`` for a dimensionless ratio, ``""`` for counts, indices, flags, labels.
    long_name : str
        What it is, in words.
    dtype : {"float64", "int64", "bool", "str"}
        Arrays of str are kept as tuples of str.
    var : str, optional
        netCDF name when it differs from ``name`` (coordinates: ``obs_xi`` is ``xi``).
    point : callable, optional
        Sweep fields only: ``point(p) -> value`` at one speed, ``p`` a
        :class:`maglevsim.batch.sweep.Point`; a float, int, bool, str or a list of them.
    metric : str, optional
        Sweep fields only: the name :meth:`SweepResult.metric` knows it by (fields with a
        second dimension reduce to their maximum over it, or select ``xi``).
    """

    name: str
    dims: tuple[str, ...]
    units: str
    long_name: str
    dtype: str = "float64"
    var: str | None = None
    point: Callable[[Any], Any] | None = None
    metric: str | None = None

    def __post_init__(self) -> None:
        if self.dtype not in DTYPES:  # pragma: no cover - a programming error in the tables
            raise ValueError(f"field {self.name}: dtype {self.dtype!r} not in {DTYPES}")

    @property
    def file_name(self) -> str:
        """Name in a dataset / netCDF file."""
        return self.var or self.name

    def coerce(self, value: Any) -> Any:
        """``value`` as this field's type: a Python scalar for ``dims == ()``, else an ndarray
        (a tuple for ``dtype == "str"``)."""
        if not self.dims:
            if self.dtype == "str":
                return str(value)
            raw = value.item() if hasattr(value, "item") else value
            return {"float64": float, "int64": int, "bool": bool}[self.dtype](raw)
        if self.dtype == "str":
            return tuple(str(s) for s in np.asarray(value).ravel())
        return np.asarray(value, dtype=self.dtype)


def values_equal(a: Any, b: Any) -> bool:
    """Exact equality of two field values (arrays: same shape, dtype kind and values)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.dtype.kind != b.dtype.kind:
            return False
        return bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))
    return a == b


def by_name(fields: tuple[Field, ...]) -> dict[str, Field]:
    """``{field.name: field}``."""
    return {f.name: f for f in fields}


# ---------------------------------------------------------------------------------- Result
#: :class:`maglevsim.Result`, besides ``case`` (stored as TOML) and ``solver``
RESULT_FIELDS: tuple[Field, ...] = (
    Field("speed", (), "m/s", "vehicle speed v"),
    Field("coupling", (), "", "coupling scheme", "str"),
    Field("static_deflection", (), "m", "y_m = W L^3 / (48 EI), W the whole vehicle's weight"),
    Field("time", ("time",), "s", "time of the reported unit's passage"),
    Field("dof_labels", ("dof",), "", "vehicle degree of freedom", "str", var="dof"),
    Field("displacement", ("dof", "time"), "m (rad for pitch)",
          "vehicle displacement, absolute, upward positive"),
    Field("velocity", ("dof", "time"), "m/s (rad/s for pitch)", "vehicle velocity"),
    Field("acceleration", ("dof", "time"), "m/s^2 (rad/s^2 for pitch)", "vehicle acceleration"),
    Field("magnet_force", ("magnet", "time"), "N",
          "force of the magnet on the guideway, upward positive"),
    Field("guideway_input", ("magnet", "time"), "m", "guideway deflection under the magnet"),
    Field("unit_time", ("unit_time",), "s",
          "time of the reported unit's passage and free vibration"),
    Field("unit_modal", ("mode", "unit_time"), "m", "modal coordinates of the reported unit"),
    Field("obs_xi", ("xi",), "1", "observation point x / L", var="xi"),
    Field("max_deflection", ("xi",), "m", "max |w| over the passage and free vibration"),
    Field("unit_peaks", ("unit", "xi"), "m", "max |w| of each unit released"),
)

#: :class:`maglevsim.runs.result.SolverInfo`: how the run was computed
SOLVER_FIELDS: tuple[Field, ...] = (
    Field("dt", (), "s", "RK4 step"),
    Field("dt_criterion", (), "", "criterion that chose dt", "str"),
    Field("steps_per_unit", (), "", "steps per unit crossing", "int64"),
    Field("dt_aligned", (), "", "every magnet reaches every support at a step boundary",
          "bool"),
    Field("stability_limit", (), "s", "RK4 stability limit of dt"),
    Field("n_slots", (), "", "guideway units held in the ring of slots", "int64"),
    Field("units_simulated", (), "", "guideway units crossed", "int64"),
    Field("steady_state", (), "", "steady-state tolerance met (1) or not (0)", "bool"),
    Field("message", (), "", "how the run ended", "str"),
    Field("extrapolations", (), "", "fixed-point extrapolations", "int64"),
    Field("rhs_evals", (), "", "right-hand-side evaluations", "int64"),
    Field("steps", (), "", "steps taken", "int64"),
    Field("passes_total", (), "", "partitioned passes, total", "int64"),
    Field("passes_max", (), "", "partitioned passes, most in one step", "int64"),
    Field("change_history", ("unit_change",), "1",
          "change of the entry state per unit, in units of one car's y_m"),
)


# ---------------------------------------------------------------------------------- sweep
#: :class:`maglevsim.batch.sweep.SweepResult` besides ``case``: one value for the whole sweep
SWEEP_HEADER: tuple[Field, ...] = (
    Field("coupling", (), "", "coupling scheme", "str"),
    Field("static_deflection", (), "m", "y_m = W L^3 / (48 EI), W the whole vehicle's weight"),
    Field("obs_xi", ("xi",), "1", "observation point x / L", var="xi"),
)

#: :class:`maglevsim.batch.sweep.SweepResult`: one value per speed (speed the first dimension);
#: ``p`` is a :class:`maglevsim.batch.sweep.Point` (``p.result``, ``p.car``, ``p.magnet``,
#: ``p.ride``). Add a metric here, in one line.
SWEEP_FIELDS: tuple[Field, ...] = (
    Field("speed", ("speed",), "m/s", "vehicle speed v", point=lambda p: p.result.speed),
    Field("max_deflection", ("speed", "xi"), "m", "max |w| over the passage and free vibration",
          point=lambda p: p.result.max_deflection.tolist(), metric="deflection"),
    Field("max_car_acceleration", ("speed",), "m/s^2",
          "max |car-body acceleration| over all cars",
          point=lambda p: p.car.max(), metric="car_acceleration"),
    Field("max_car_acceleration_car_idx", ("speed",), "",
          "car (0-based) of max_car_acceleration", "int64", point=lambda p: p.car.argmax()),
    Field("car_acceleration_peak_to_peak", ("speed", "car"), "m/s^2",
          "car-body acceleration, peak to peak over the last (steady) unit period",
          point=lambda p: p.result.car_acceleration_peak_to_peak.tolist(),
          metric="car_acceleration_peak_to_peak"),
    Field("max_magnet_acceleration", ("speed",), "m/s^2",
          "max |magnet acceleration| over all magnets",
          point=lambda p: p.magnet.max(), metric="magnet_acceleration"),
    Field("max_magnet_acceleration_magnet_idx", ("speed",), "",
          "magnet (0-based, car-major) of max_magnet_acceleration", "int64",
          point=lambda p: p.magnet.argmax()),
    Field("a_w", ("speed", "car"), "m/s^2",
          "ISO 2631-1 Wk-weighted r.m.s. car-body acceleration",
          point=lambda p: [c["a_w"] for c in p.ride], metric="a_w"),
    Field("sperling_wz", ("speed", "car"), "1", "Sperling ride index Wz, vertical",
          point=lambda p: [c["sperling_wz"] for c in p.ride], metric="sperling_wz"),
    Field("units_simulated", ("speed",), "", "guideway units crossed", "int64",
          point=lambda p: p.result.units_simulated),
    Field("steady_state", ("speed",), "", "steady-state tolerance met (1) or not (0)", "bool",
          point=lambda p: p.result.steady_state),
    Field("dt", ("speed",), "s", "RK4 step", point=lambda p: p.result.dt),
    Field("dt_criterion", ("speed",), "", "criterion that chose dt", "str",
          point=lambda p: p.result.dt_criterion),
)


# ---------------------------------------------------------------------------------- old names
#: keys of ``maglevsim run --json`` (:meth:`maglevsim.Result.summary`) that other tools read
#: and that therefore stay, next to the current names: frozen key -> current key
JSON_ALIASES = {
    "max_car_accel": "max_car_acceleration",
    "max_car_accel_g": "max_car_acceleration_g",
    "car_accel_peak_to_peak": "car_acceleration_peak_to_peak",
    "max_magnet_accel": "max_magnet_acceleration",
    "max_magnet_accel_g": "max_magnet_acceleration_g",
}

#: netCDF variables of layout 1 (maglevsim_format = 1) renamed since: old -> current
FORMAT1_NAMES = {
    "peak_deflection": "max_deflection",
    "peak_deflection_ratio": "max_deflection_ratio",
    "max_car_accel": "max_car_acceleration",
    "max_car_accel_car_idx": "max_car_acceleration_car_idx",
    "car_accel_peak_to_peak": "car_acceleration_peak_to_peak",
    "max_magnet_accel": "max_magnet_acceleration",
    "max_magnet_accel_magnet_idx": "max_magnet_acceleration_magnet_idx",
}


# ---------------------------------------------------------------------------------- EMS runs
#: the fields of :class:`maglevsim.runs.ems_result.EmsResult` in its netCDF file
#: (``io.save_ems`` / ``io.load_ems``; kind ``"ems_result"``): histories over (magnet, time)
EMS_RESULT_FIELDS: tuple[Field, ...] = (
    Field("time", ("time",), "s", "time"),
    Field("dof_labels", ("dof",), "", "vehicle degree of freedom", "str", var="dof"),
    Field("displacement", ("dof", "time"), "m", "vehicle displacement (upward)"),
    Field("velocity", ("dof", "time"), "m/s", "vehicle velocity"),
    Field("gap", ("magnet", "time"), "m", "magnet gap"),
    Field("gap_rate", ("magnet", "time"), "m/s", "magnet gap rate"),
    Field("current", ("magnet", "time"), "A", "coil current"),
    Field("voltage", ("magnet", "time"), "V", "coil voltage"),
    Field("magnet_force", ("magnet", "time"), "N", "magnet attraction C_e (i / gap)^2"),
    Field("guideway_input", ("magnet", "time"), "m", "guideway displacement under the magnet"),
    Field("electrical_input", ("magnet", "time"), "J", "electrical energy input, int u i dt"),
    Field("resistive_loss", ("magnet", "time"), "J", "resistive loss, int R i^2 dt"),
    Field("modal", ("slot", "mode", "time"), "m", "modal displacement of each slot"),
    Field("modal_velocity", ("slot", "mode", "time"), "m/s", "modal velocity of each slot"),
    Field("speed", (), "m/s", "speed (0: hover at standstill)"),
    Field("x_front", (), "m", "front magnet position at t = 0"),
    Field("dt", (), "s", "RK4 step"),
    Field("status", (), "", "how the run ended: ok, contact, loss_of_levitation, "
          "current_limit, voltage_limit, diverged", "str"),
    Field("event_time", (), "s", "time of the event that ended the run (NaN: none)"),
    Field("event_magnet", (), "", "magnet of the event (-1: none)", "int64"),
    Field("message", (), "", "the status line", "str"),
)


# ---------------------------------------------------------------------------------- rough run
#: :class:`maglevsim.runs.rough.RoughResult`, besides ``case`` (stored as TOML) and ``statistics``
#: (:data:`ROUGH_STATISTICS`): a rough-guideway run with its profile, seed, spectrum and band
ROUGH_FIELDS: tuple[Field, ...] = (
    Field("speed", (), "m/s", "vehicle speed v"),
    Field("coupling", (), "", "coupling scheme", "str"),
    Field("time", ("time",), "s", "time from the start (front magnet at x = 0)"),
    Field("dof_labels", ("dof",), "", "vehicle degree of freedom", "str", var="dof"),
    Field("displacement", ("dof", "time"), "m (rad for pitch)",
          "vehicle displacement, absolute, upward positive"),
    Field("velocity", ("dof", "time"), "m/s (rad/s for pitch)", "vehicle velocity"),
    Field("acceleration", ("dof", "time"), "m/s^2 (rad/s^2 for pitch)", "vehicle acceleration"),
    Field("magnet_force", ("magnet", "time"), "N",
          "force of the magnet on the guideway, upward positive"),
    Field("guideway_input", ("magnet", "time"), "m",
          "guideway deflection plus irregularity under the magnet"),
    Field("profile_x", ("x",), "m", "profile position (front magnet at 0 at t = 0)", var="x"),
    Field("profile_r", ("x",), "m", "vertical irregularity r(x), upward positive"),
    Field("spectrum", (), "", "spectrum of the profile (or PSD file, harmonic; empty: "
          "measured)", "str"),
    Field("band", ("band_edge",), "m", "wavelength band (lambda_min, lambda_max); NaN: "
          "measured profile"),
    Field("dx", (), "m", "profile step"),
    Field("seed", (), "", "seed of a single run (-1: none)", "int64"),
    Field("master_seed", (), "", "Monte Carlo master seed (-1: none)", "int64"),
    Field("sample", (), "", "Monte Carlo sample index (-1: none)", "int64"),
    Field("settle", (), "m", "travel left out of the statistics"),
    Field("units", (), "", "guideway units crossed", "int64"),
    Field("dt", (), "s", "RK4 step"),
    Field("record_every", (), "", "steps between recorded samples", "int64"),
    Field("steps", (), "", "RK4 steps", "int64"),
    Field("rhs_evals", (), "", "right-hand-side evaluations", "int64"),
    Field("max_deflection", ("xi",), "m", "max |w| over the released units"),
    Field("obs_xi", ("xi",), "1", "observation point x / L", var="xi"),
    Field("rigid_guideway", (), "", "guideway held rigid", "bool"),
    Field("profile_metadata", (), "", "JSON: what made the profile (spectrum formula, "
          "constants, source, band, seed, spawn key, dx, lines)", "str"),
)

#: the statistics of a rough run over (car,), file name ``stat_<name>``
ROUGH_STATISTICS: tuple[Field, ...] = (
    Field("rms", ("car",), "m/s^2", "r.m.s. car-body acceleration (mean removed), after "
          "settling", var="stat_rms"),
    Field("max", ("car",), "m/s^2", "max |car-body acceleration|, after settling",
          var="stat_max"),
    Field("a_w", ("car",), "m/s^2", "ISO 2631-1 Wk-weighted r.m.s. (spectral)", var="stat_a_w"),
    Field("sperling_wz", ("car",), "1", "Sperling's ride index Wz", var="stat_sperling_wz"),
    Field("n_mv", ("car",), "1", "EN 12299 mean comfort index N_MV (simplified, vertical)",
          var="stat_n_mv"),
    Field("iso_band", ("car",), "", "ISO 2631-1 Annex C comfort band", "str",
          var="stat_iso_band"),
    Field("en_band", ("car",), "", "EN 12299 comfort band of N_MV", "str", var="stat_en_band"),
)


# ---------------------------------------------------------------------------------- stability
#: :class:`maglevsim.stability.periodic.PeriodicStability` with a result (``Result.stability``,
#: ``EmsResult.stability``): netCDF attributes ``stability_<name>``, written when the result
#: has it (files written before it existed have none: ``stability`` is then ``None``)
STABILITY_FIELDS: tuple[Field, ...] = (
    Field("verdict", (), "", "stability of the periodic steady state: stable, unstable, "
          "marginal or not computed", "str", var="stability_verdict"),
    Field("spectral_radius", (), "1", "spectral radius of the unit-to-unit map (NaN: not "
          "computed; inf: a unit period ran away)", var="stability_spectral_radius"),
    Field("rate", (), "1/s", "ln(rho) / T_u: growth (> 0) or decay rate of the slowest "
          "perturbation", var="stability_rate"),
    Field("method", (), "", "columns or arnoldi (empty: not computed)", "str",
          var="stability_method"),
    Field("state_size", (), "", "entry-state size of the unit-to-unit map", "int64",
          var="stability_state_size"),
    Field("unit_periods", (), "", "unit periods integrated for the monodromy", "int64",
          var="stability_unit_periods"),
    Field("estimated_unit_periods", (), "", "estimated cost, unit periods", "int64",
          var="stability_estimated_unit_periods"),
    Field("fixed_point_found", (), "", "the periodic steady state (fixed point) was found",
          "bool", var="stability_fixed_point_found"),
    Field("reason", (), "", "why it was not computed", "str", var="stability_reason"),
)
