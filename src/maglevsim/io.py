"""Result files: :class:`~maglevsim.Result` and :class:`~maglevsim.sweep.SweepResult` as xarray
datasets and netCDF-4 files (written with the ``h5netcdf`` engine).

Layout
------
A single run (``maglevsim_kind = "Result"``), time the last dimension as in the arrays:

* ``displacement``, ``velocity``, ``acceleration`` (dof, time): vehicle DOFs;
* ``magnet_force``, ``guideway_input`` (magnet, time);
* ``unit_modal`` (mode, unit_time): modal history of the reported unit with its free decay;
* ``peak_deflection``, ``peak_deflection_ratio`` (xi); ``unit_peaks`` (unit, xi);
  ``change_history`` (unit_change).

A sweep (``maglevsim_kind = "SweepResult"``): ``max_deflection`` and ``max_deflection_ratio``
(speed, xi), ``car_accel_peak_to_peak`` (speed, car), the other metrics over (speed), with
``speed_ratio`` a coordinate along ``speed``; extra metrics as ``extra_<name>``.

Every variable has ``units`` and ``long_name`` attributes. Both kinds carry the whole case as a
TOML case file in the attribute ``case_toml`` (:func:`maglevsim.config.case_to_toml`; save it
to a file and ``maglevsim run`` / ``maglevsim sweep`` re-run it), the coupling scheme, the
scalar results and ``maglevsim_version``. :func:`load` rebuilds an object equal to the saved
one: floats are stored as float64, so arrays read back bit for bit.

Examples
--------
>>> import maglevsim as ms, numpy as np
>>> res = ms.simulate(ms.presets.cai_chen(n_modes=3), speed_ratio=0.3, coupling="uncoupled")
>>> ds = res.to_xarray()
>>> ds["displacement"].dims, ds.attrs["coupling"]
(('dof', 'time'), 'uncoupled')
>>> back = result_from_xarray(ds)
>>> back.case == res.case and np.array_equal(back.unit_modal, res.unit_modal)
True
"""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from . import __version__
from .config import case_from_dict, case_to_toml
from .errors import ParameterError
from .files import atomic_path
from .results import Result
from .sweep import SweepResult

__all__ = ["save", "load", "to_xarray", "from_xarray", "result_to_xarray", "result_from_xarray",
           "sweep_to_xarray", "sweep_from_xarray", "FORMAT", "ENGINE"]

#: layout version written to ``maglevsim_format``; files of a newer layout are refused
FORMAT = 1

#: the netCDF engine (needs h5py)
ENGINE = "h5netcdf"

_RESULT_SCALARS = {  # attribute -> (type, units, meaning)
    "speed": (float, "m/s", "vehicle speed v"),
    "dt": (float, "s", "RK4 step"),
    "dt_criterion": (str, "", "criterion that chose dt"),
    "steps_per_unit": (int, "", "steps per unit crossing"),
    "static_deflection": (float, "m", "y_m = W L^3 / (48 EI), W the whole vehicle's weight"),
    "units_simulated": (int, "", "guideway units crossed"),
    "steady_state": (bool, "", "steady-state tolerance met (1) or not (0)"),
    "extrapolations": (int, "", "fixed-point extrapolations"),
    "rhs_evals": (int, "", "right-hand-side evaluations"),
    "steps": (int, "", "steps taken"),
    "passes_total": (int, "", "partitioned passes, total"),
    "passes_max": (int, "", "partitioned passes, most in one step"),
}


def _var(dims: tuple[str, ...], data: Any, units: str, long_name: str) -> xr.Variable:
    return xr.Variable(dims, np.asarray(data), attrs={"units": units, "long_name": long_name})


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot store {type(value).__name__} in a result file")


def _common_attrs(kind: str, case, coupling: str) -> dict[str, Any]:
    return {
        "maglevsim_kind": kind,
        "maglevsim_format": FORMAT,
        "maglevsim_version": __version__,
        "coupling": coupling,
        "case_name": case.name,
        "case_toml": case_to_toml(case),
        "critical_speed": float(case.guideway.critical_speed),
        "Conventions": "CF-1.8 (partly): SI units, displacements positive upward",
    }


def _case(ds: xr.Dataset):
    try:
        text = str(ds.attrs["case_toml"])
        return case_from_dict(tomllib.loads(text))
    except (KeyError, tomllib.TOMLDecodeError) as exc:
        raise ParameterError("case_toml", _short(ds.attrs.get("case_toml")),
                             f"the TOML case file of the run ({exc})") from None


def _short(value: Any) -> str:
    text = str(value)
    return text if len(text) < 40 else text[:37] + "..."


def _check_kind(ds: xr.Dataset, kind: str) -> None:
    got = ds.attrs.get("maglevsim_kind")
    if got != kind:
        raise ParameterError("maglevsim_kind", got, f"{kind!r} (a dataset written by maglevsim)")
    fmt = int(ds.attrs.get("maglevsim_format", 0))
    if fmt < 1 or fmt > FORMAT:
        raise ParameterError("maglevsim_format", fmt,
                             f"a layout version from 1 to {FORMAT} (upgrade maglevsim to read "
                             "newer files)")


# ---------------------------------------------------------------------------------- Result
def result_to_xarray(res: Result) -> xr.Dataset:
    """``res`` as an :class:`xarray.Dataset` (module docstring); see :meth:`Result.to_xarray`."""
    magnets = [lab for lab in res.dof_labels if lab.startswith("magnet")]
    n_released = res.unit_peaks.shape[0]
    coords = {
        "time": _var(("time",), res.time, "s", "time of the reported unit's passage"),
        "dof": _var(("dof",), np.array(res.dof_labels, dtype=str), "",
                    "vehicle degree of freedom"),
        "magnet": _var(("magnet",), np.array(magnets, dtype=str), "", "magnet (car.magnet)"),
        "unit_time": _var(("unit_time",), res.unit_time, "s",
                          "time of the reported unit's passage and free vibration"),
        "mode": _var(("mode",), np.arange(1, res.unit_modal.shape[0] + 1), "",
                     "mode number, by frequency"),
        "xi": _var(("xi",), res.obs_xi, "1", "observation point x / L"),
        "unit": _var(("unit",), np.arange(1, n_released + 1), "",
                     "guideway unit, in the order released"),
    }
    data = {
        "displacement": _var(("dof", "time"), res.displacement, "m (rad for pitch)",
                             "vehicle displacement, absolute, upward positive"),
        "velocity": _var(("dof", "time"), res.velocity, "m/s (rad/s for pitch)",
                         "vehicle velocity"),
        "acceleration": _var(("dof", "time"), res.acceleration, "m/s^2 (rad/s^2 for pitch)",
                             "vehicle acceleration"),
        "magnet_force": _var(("magnet", "time"), res.magnet_force, "N",
                             "force of the magnet on the guideway, upward positive"),
        "guideway_input": _var(("magnet", "time"), res.guideway_input, "m",
                               "guideway deflection under the magnet"),
        "unit_modal": _var(("mode", "unit_time"), res.unit_modal, "m",
                           "modal coordinates of the reported unit"),
        "peak_deflection": _var(("xi",), res.peak_deflection, "m",
                                "max |w| over the passage and free vibration"),
        "peak_deflection_ratio": _var(("xi",), res.peak_deflection / res.static_deflection, "1",
                                      "max |w| / y_m"),
        "unit_peaks": _var(("unit", "xi"), res.unit_peaks, "m", "max |w| of each unit released"),
        "change_history": _var(("unit_change",), res.change_history, "1",
                               "change of the entry state per unit, in units of y_m"),
    }
    attrs = _common_attrs("Result", res.case, res.coupling)
    attrs["title"] = (f"maglevsim run: {res.case.name or 'case'} at {res.speed:g} m/s, "
                      f"{res.coupling}")
    for key, (typ, _units, _meaning) in _RESULT_SCALARS.items():
        value = getattr(res, key)
        attrs[key] = int(bool(value)) if typ is bool else typ(value)
    attrs["speed_ratio"] = float(res.speed_ratio)
    attrs["extra_json"] = json.dumps(res.extra, default=_json_default, sort_keys=True)
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


def result_from_xarray(ds: xr.Dataset) -> Result:
    """Rebuild a :class:`Result` from :func:`result_to_xarray`'s dataset."""
    _check_kind(ds, "Result")
    case = _case(ds)

    def arr(name: str, *dims: str) -> np.ndarray:
        return np.asarray(ds[name].transpose(*dims).values)

    scalars = {}
    for key, (typ, _units, _meaning) in _RESULT_SCALARS.items():
        raw = ds.attrs[key]
        scalars[key] = bool(int(raw)) if typ is bool else typ(raw.item() if hasattr(
            raw, "item") else raw)
    return Result(
        case=case, coupling=str(ds.attrs["coupling"]), time=arr("time", "time"),
        dof_labels=tuple(str(s) for s in ds["dof"].values),
        displacement=arr("displacement", "dof", "time"), velocity=arr("velocity", "dof", "time"),
        acceleration=arr("acceleration", "dof", "time"),
        magnet_force=arr("magnet_force", "magnet", "time"),
        guideway_input=arr("guideway_input", "magnet", "time"),
        unit_time=arr("unit_time", "unit_time"),
        unit_modal=arr("unit_modal", "mode", "unit_time"), obs_xi=arr("xi", "xi"),
        peak_deflection=arr("peak_deflection", "xi"),
        unit_peaks=arr("unit_peaks", "unit", "xi"),
        change_history=arr("change_history", "unit_change"),
        extra=json.loads(str(ds.attrs.get("extra_json", "{}"))),
        **scalars,
    )


# ---------------------------------------------------------------------------------- sweep
def sweep_to_xarray(sw: SweepResult) -> xr.Dataset:
    """``sw`` as an :class:`xarray.Dataset` with dims (speed, xi, car)."""
    n_cars = sw.car_accel_peak_to_peak.shape[1]
    coords = {
        "speed": _var(("speed",), sw.speed, "m/s", "vehicle speed v"),
        "speed_ratio": _var(("speed",), sw.speed_ratio, "1", "speed ratio v / v_c"),
        "xi": _var(("xi",), sw.obs_xi, "1", "observation point x / L"),
        "car": _var(("car",), np.arange(1, n_cars + 1), "", "car number"),
    }
    data = {
        "max_deflection": _var(("speed", "xi"), sw.max_deflection, "m",
                               "max |w| over the passage and free vibration"),
        "max_deflection_ratio": _var(("speed", "xi"), sw.max_deflection_ratio, "1",
                                     "max |w| / y_m"),
        "max_car_accel": _var(("speed",), sw.max_car_accel, "m/s^2",
                              "max |car-body acceleration| over all cars"),
        "max_car_accel_car_idx": _var(("speed",), sw.max_car_accel_car_idx, "",
                                      "car (0-based) of max_car_accel"),
        "car_accel_peak_to_peak": _var(("speed", "car"), sw.car_accel_peak_to_peak, "m/s^2",
                                       "car-body acceleration, peak to peak"),
        "max_magnet_accel": _var(("speed",), sw.max_magnet_accel, "m/s^2",
                                 "max |magnet acceleration| over all magnets"),
        "max_magnet_accel_magnet_idx": _var(("speed",), sw.max_magnet_accel_magnet_idx, "",
                                            "magnet (0-based, car-major) of max_magnet_accel"),
        "a_w": _var(("speed", "car"), sw.a_w, "m/s^2",
                    "ISO 2631-1 Wk-weighted r.m.s. car-body acceleration"),
        "sperling_wz": _var(("speed", "car"), sw.sperling_wz, "1",
                            "Sperling ride index Wz, vertical"),
        "units_simulated": _var(("speed",), sw.units_simulated, "", "guideway units crossed"),
        "steady_state": _var(("speed",), np.asarray(sw.steady_state, dtype=np.int8), "",
                             "steady-state tolerance met (1) or not (0)"),
        "dt": _var(("speed",), sw.dt, "s", "RK4 step"),
        "dt_criterion": _var(("speed",), np.array(sw.dt_criterion, dtype=str), "",
                             "criterion that chose dt"),
    }
    for name, values in sw.extra.items():
        values = np.asarray(values)
        dims = ("speed", *(f"{name}_dim{k}" for k in range(1, values.ndim)))
        data[f"extra_{name}"] = _var(dims, values, "", f"extra metric {name}")
    attrs = _common_attrs("SweepResult", sw.case, sw.coupling)
    attrs["title"] = (f"maglevsim sweep: {sw.case.name or 'case'}, {len(sw)} speeds, "
                      f"{sw.coupling}")
    attrs["static_deflection"] = float(sw.static_deflection)
    attrs["extra_names"] = json.dumps(list(sw.extra))
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


def sweep_from_xarray(ds: xr.Dataset) -> SweepResult:
    """Rebuild a :class:`SweepResult` from :func:`sweep_to_xarray`'s dataset."""
    _check_kind(ds, "SweepResult")

    def arr(name: str, *dims: str) -> np.ndarray:
        return np.asarray(ds[name].transpose(*dims).values)

    extra = {}
    for name in json.loads(str(ds.attrs.get("extra_names", "[]"))):
        extra[name] = np.asarray(ds[f"extra_{name}"].values)
    return SweepResult(
        case=_case(ds), coupling=str(ds.attrs["coupling"]), speed=arr("speed", "speed"),
        obs_xi=arr("xi", "xi"), static_deflection=float(ds.attrs["static_deflection"]),
        max_deflection=arr("max_deflection", "speed", "xi"),
        max_car_accel=arr("max_car_accel", "speed"),
        max_car_accel_car_idx=arr("max_car_accel_car_idx", "speed").astype(np.int64),
        car_accel_peak_to_peak=arr("car_accel_peak_to_peak", "speed", "car"),
        max_magnet_accel=arr("max_magnet_accel", "speed"),
        max_magnet_accel_magnet_idx=arr("max_magnet_accel_magnet_idx", "speed").astype(
            np.int64),
        a_w=arr("a_w", "speed", "car"),
        sperling_wz=arr("sperling_wz", "speed", "car"),
        units_simulated=arr("units_simulated", "speed").astype(np.int64),
        steady_state=arr("steady_state", "speed").astype(bool),
        dt=arr("dt", "speed"),
        dt_criterion=tuple(str(s) for s in ds["dt_criterion"].values),
        extra=extra,
    )


# ---------------------------------------------------------------------------------- files
def to_xarray(obj: Result | SweepResult) -> xr.Dataset:
    """The dataset of a :class:`Result` or :class:`SweepResult`."""
    if isinstance(obj, Result):
        return result_to_xarray(obj)
    if isinstance(obj, SweepResult):
        return sweep_to_xarray(obj)
    raise ParameterError("obj", type(obj).__name__, "a maglevsim Result or SweepResult")


def from_xarray(ds: xr.Dataset) -> Result | SweepResult:
    """A :class:`Result` or :class:`SweepResult`, as the dataset's ``maglevsim_kind`` says."""
    kind = ds.attrs.get("maglevsim_kind")
    if kind == "Result":
        return result_from_xarray(ds)
    if kind == "SweepResult":
        return sweep_from_xarray(ds)
    raise ParameterError("maglevsim_kind", kind,
                         "'Result' or 'SweepResult' (a dataset written by maglevsim)")


def save(obj: Result | SweepResult, path: str | os.PathLike) -> Path:
    """Write ``obj`` to the netCDF file ``path`` (engine ``h5netcdf``), atomically.

    The file is written under a temporary name in the same directory and moved into place with
    :func:`os.replace`: an interrupted write never leaves a truncated file at ``path``.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        If the directory cannot be written.
    """
    path = Path(path)
    ds = to_xarray(obj)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine=ENGINE)
    return path


def load(path: str | os.PathLike) -> Result | SweepResult:
    """Read a file written by :func:`save`: a :class:`Result` or a :class:`SweepResult`.

    Raises
    ------
    ParameterError
        If the file cannot be read or was not written by maglevsim.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError("file", str(p), "an existing maglevsim result file (.nc)")
    try:
        ds = xr.load_dataset(p, engine=ENGINE, decode_times=False, decode_timedelta=False)
    except Exception as exc:  # h5py/h5netcdf raise a variety of errors for a foreign file
        raise ParameterError("file", str(p), "a netCDF-4 file written by maglevsim "
                             f"({type(exc).__name__}: {' '.join(str(exc).split())})") from None
    try:
        return from_xarray(ds)
    except ParameterError as exc:
        raise exc.in_file(p) from None
