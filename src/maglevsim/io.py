"""Result files: :class:`~maglevsim.Result` and :class:`~maglevsim.sweep.SweepResult` as xarray
datasets and netCDF-4 files (written with the ``h5netcdf`` engine).

Layout
------
The variables, their dimensions, units and long names are the tables of
:mod:`maglevsim.schema`: a field with dimensions is a variable (a coordinate when it is named
after its one dimension), a scalar field an attribute (bools as 0/1).

A single run (``maglevsim_kind = "Result"``, :data:`~maglevsim.schema.RESULT_FIELDS` and
:data:`~maglevsim.schema.SOLVER_FIELDS`), time the last dimension as in the arrays:
``displacement``, ``velocity``, ``acceleration`` (dof, time); ``magnet_force``,
``guideway_input`` (magnet, time); ``unit_modal`` (mode, unit_time); ``max_deflection`` (xi);
``unit_peaks`` (unit, xi); ``change_history`` (unit_change); also ``max_deflection_ratio``
(xi, derived).

A sweep (``maglevsim_kind = "SweepResult"``, :data:`~maglevsim.schema.SWEEP_FIELDS`):
``max_deflection`` (speed, xi), ``car_acceleration_peak_to_peak``, ``a_w``, ``sperling_wz``
(speed, car), the other metrics over (speed), with ``speed_ratio`` a coordinate along
``speed`` and ``max_deflection_ratio`` (speed, xi) derived; extra metrics as ``extra_<name>``.

Every variable has ``units`` and ``long_name`` attributes. Both kinds carry the whole case as a
TOML case file in the attribute ``case_toml`` (:func:`maglevsim.config.case_to_toml`; save it
to a file and ``maglevsim run`` / ``maglevsim sweep`` re-run it) and ``maglevsim_version``.
:func:`load` rebuilds an object equal to the saved one: floats are stored as float64, so arrays
read back bit for bit. Files of layout 1 (maglevsim_format = 1, before the names of
:data:`~maglevsim.schema.FORMAT1_NAMES` changed) still load.

Examples
--------
>>> import maglevsim as ms, numpy as np
>>> res = ms.simulate(ms.presets.cai_chen(n_modes=3), speed_ratio=0.3, coupling="uncoupled")
>>> ds = to_xarray(res)
>>> ds["displacement"].dims, ds.attrs["coupling"]
(('dof', 'time'), 'uncoupled')
>>> from_xarray(ds) == res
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

from . import __version__, schema
from .config import case_from_dict, case_to_toml
from .errors import ParameterError
from .files import atomic_path
from .results import Result, SolverInfo, run_message
from .sweep import SweepResult

__all__ = ["save", "load", "to_xarray", "from_xarray", "result_to_xarray", "result_from_xarray",
           "sweep_to_xarray", "sweep_from_xarray", "FORMAT", "ENGINE"]

#: layout version written to ``maglevsim_format``; files of a newer layout are refused
FORMAT = 2

#: the netCDF engine (needs h5py)
ENGINE = "h5netcdf"


def _var(dims: tuple[str, ...], data: Any, units: str, long_name: str) -> xr.Variable:
    return xr.Variable(dims, np.asarray(data), attrs={"units": units, "long_name": long_name})


def _encode(fields: tuple[schema.Field, ...], get, coords: dict, data: dict,
            attrs: dict) -> None:
    """Add the fields (values from ``get(name)``) to coords / data variables / attributes."""
    for f in fields:
        value = get(f.name)
        if not f.dims:
            attrs[f.file_name] = int(bool(value)) if f.dtype == "bool" else f.coerce(value)
            continue
        arr = np.asarray(value, dtype=str if f.dtype == "str" else
                         np.int8 if f.dtype == "bool" else None)
        target = coords if f.dims == (f.file_name,) else data
        target[f.file_name] = _var(f.dims, arr, f.units, f.long_name)


def _decode(fields: tuple[schema.Field, ...], ds: xr.Dataset) -> dict[str, Any]:
    """The fields' values from a dataset written by :func:`_encode`."""
    out = {}
    for f in fields:
        if not f.dims:
            raw = ds.attrs[f.file_name]
            out[f.name] = bool(int(raw)) if f.dtype == "bool" else f.coerce(raw)
        else:
            values = ds[f.file_name].transpose(*f.dims).values
            out[f.name] = f.coerce(values.astype(bool) if f.dtype == "bool" else values)
    return out


def _common_attrs(kind: str, case) -> dict[str, Any]:
    return {
        "maglevsim_kind": kind,
        "maglevsim_format": FORMAT,
        "maglevsim_version": __version__,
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


def _check_kind(ds: xr.Dataset, kind: str) -> int:
    got = ds.attrs.get("maglevsim_kind")
    if got != kind:
        raise ParameterError("maglevsim_kind", got, f"{kind!r} (a dataset written by maglevsim)")
    fmt = int(ds.attrs.get("maglevsim_format", 0))
    if fmt < 1 or fmt > FORMAT:
        raise ParameterError("maglevsim_format", fmt,
                             f"a layout version from 1 to {FORMAT} (upgrade maglevsim to read "
                             "newer files)")
    return fmt


def _upgrade_format1(ds: xr.Dataset, case) -> xr.Dataset:
    """A layout-1 dataset in the current layout: renamed variables, the solver's step facts
    from ``extra_json``, a ``message`` made from the counters."""
    ds = ds.rename({old: new for old, new in schema.FORMAT1_NAMES.items() if old in ds})
    if ds.attrs.get("maglevsim_kind") == "Result":
        attrs = dict(ds.attrs)
        extra = json.loads(str(attrs.pop("extra_json", "{}")))
        attrs.setdefault("dt_aligned", int(bool(extra.get("aligned", False))))
        attrs.setdefault("stability_limit", float(extra.get("stability_limit", np.nan)))
        attrs.setdefault("n_slots", int(extra.get("n_slots", 0)))
        attrs.setdefault("message", run_message(
            bool(int(attrs["steady_state"])), int(attrs["units_simulated"]),
            ds["change_history"].values, case.solver.steady_tol, case.solver.max_units))
        ds = ds.assign_attrs(attrs)
    return ds


def _dataset(kind: str, ds: xr.Dataset):
    """Checked dataset of ``kind`` in the current layout, and its case."""
    fmt = _check_kind(ds, kind)
    case = _case(ds)
    return (_upgrade_format1(ds, case) if fmt == 1 else ds), case


# ---------------------------------------------------------------------------------- Result
def result_to_xarray(res: Result) -> xr.Dataset:
    """``res`` as an :class:`xarray.Dataset` (module docstring)."""
    magnets = [lab for lab in res.dof_labels if lab.startswith("magnet")]
    coords = {
        "magnet": _var(("magnet",), np.array(magnets, dtype=str), "", "magnet (car.magnet)"),
        "mode": _var(("mode",), np.arange(1, res.unit_modal.shape[0] + 1), "",
                     "mode number, by frequency"),
        "unit": _var(("unit",), np.arange(1, res.unit_peaks.shape[0] + 1), "",
                     "guideway unit, in the order released"),
    }
    data = {"max_deflection_ratio": _var(("xi",), res.max_deflection / res.static_deflection,
                                         "1", "max |w| / y_m")}
    attrs = _common_attrs("Result", res.case)
    _encode(schema.RESULT_FIELDS, lambda n: getattr(res, n), coords, data, attrs)
    _encode(schema.SOLVER_FIELDS, lambda n: getattr(res.solver, n), coords, data, attrs)
    attrs["title"] = (f"maglevsim run: {res.case.name or 'case'} at {res.speed:g} m/s, "
                      f"{res.coupling}")
    attrs["speed_ratio"] = float(res.speed_ratio)
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


def result_from_xarray(ds: xr.Dataset) -> Result:
    """Rebuild a :class:`Result` from :func:`result_to_xarray`'s dataset (or a layout-1 one)."""
    ds, case = _dataset("Result", ds)
    solver = SolverInfo(**_decode(schema.SOLVER_FIELDS, ds))
    return Result(case=case, solver=solver, **_decode(schema.RESULT_FIELDS, ds))


# ---------------------------------------------------------------------------------- sweep
def sweep_to_xarray(sw: SweepResult) -> xr.Dataset:
    """``sw`` as an :class:`xarray.Dataset` with dims (speed, xi, car)."""
    coords = {
        "speed_ratio": _var(("speed",), sw.speed_ratio, "1", "speed ratio v / v_c"),
        "car": _var(("car",), np.arange(1, sw.car_acceleration_peak_to_peak.shape[1] + 1), "",
                    "car number"),
    }
    data = {"max_deflection_ratio": _var(("speed", "xi"), sw.max_deflection_ratio, "1",
                                         "max |w| / y_m")}
    attrs = _common_attrs("SweepResult", sw.case)
    _encode(schema.SWEEP_HEADER, lambda n: getattr(sw, n), coords, data, attrs)
    _encode(schema.SWEEP_FIELDS, lambda n: sw.data[n], coords, data, attrs)
    for name, values in sw.extra.items():
        values = np.asarray(values)
        dims = ("speed", *(f"{name}_dim{k}" for k in range(1, values.ndim)))
        data[f"extra_{name}"] = _var(dims, values, "", f"extra metric {name}")
    attrs["title"] = (f"maglevsim sweep: {sw.case.name or 'case'}, {len(sw)} speeds, "
                      f"{sw.coupling}")
    attrs["extra_names"] = json.dumps(list(sw.extra))
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


def sweep_from_xarray(ds: xr.Dataset) -> SweepResult:
    """Rebuild a :class:`SweepResult` from :func:`sweep_to_xarray`'s dataset (or a layout-1
    one)."""
    ds, case = _dataset("SweepResult", ds)
    extra = {name: np.asarray(ds[f"extra_{name}"].values)
             for name in json.loads(str(ds.attrs.get("extra_names", "[]")))}
    return SweepResult(case=case, data=_decode(schema.SWEEP_FIELDS, ds), extra=extra,
                       **_decode(schema.SWEEP_HEADER, ds))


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
