"""Result files: :class:`~maglevsim.Result` and :class:`~maglevsim.SweepResult` as xarray
datasets and netCDF-4 files (written with the ``h5netcdf`` engine).

Layout
------
The variables, their dimensions, units and long names are the tables of
:mod:`maglevsim.runs.schema`: a field with dimensions is a variable (a coordinate when it is named
after its one dimension), a scalar field an attribute (bools as 0/1).

A single run (``maglevsim_kind = "Result"``, :data:`~maglevsim.runs.schema.RESULT_FIELDS` and
:data:`~maglevsim.runs.schema.SOLVER_FIELDS`), time the last dimension as in the arrays:
``displacement``, ``velocity``, ``acceleration`` (dof, time); ``magnet_force``,
``guideway_input`` (magnet, time); ``unit_modal`` (mode, unit_time); ``max_deflection`` (xi);
``unit_peaks`` (unit, xi); ``change_history`` (unit_change); also ``max_deflection_ratio``
(xi, derived).

A sweep (``maglevsim_kind = "SweepResult"``, :data:`~maglevsim.runs.schema.SWEEP_FIELDS`):
``max_deflection`` (speed, xi), ``car_acceleration_peak_to_peak``, ``a_w``, ``sperling_wz``
(speed, car), the other metrics over (speed), with ``speed_ratio`` a coordinate along
``speed`` and ``max_deflection_ratio`` (speed, xi) derived; extra metrics as ``extra_<name>``.

Every variable has ``units`` and ``long_name`` attributes. Both kinds carry the whole case as a
TOML case file in the attribute ``case_toml`` (:func:`maglevsim.config.case_to_toml`; save it
to a file and ``maglevsim run`` / ``maglevsim sweep`` re-run it) and ``maglevsim_version``.
:func:`load` rebuilds an object equal to the saved one: floats are stored as float64, so arrays
read back bit for bit. Files of layout 1 (maglevsim_format = 1, before the names of
:data:`~maglevsim.runs.schema.FORMAT1_NAMES` changed) still load.

Reading checks the content against the schema tables before anything is built
(:func:`check_dataset`): every field's attribute or variable is there, with the field's
dimensions and type; floats are finite (except :data:`NONFINITE_OK`); the lengths of the
dimensions agree with the case in ``case_toml`` and with each other; ``maglevsim_format`` is
an integer. A file that fails raises :class:`ResultFileError` (a
:class:`~maglevsim.errors.ParameterError`) naming the file and what is wrong. A field added to
a table is checked without further code.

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

import gc
import io as _io
import json
import math
import os
import sys
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .._version import __version__
from ..batch.sweep import SweepResult
from ..config.case import case_from_dict, case_to_toml
from ..errors import MISSING, ParameterError, Shown
from ..files import atomic_write
from ..runs import schema
from ..runs.result import Result, SolverInfo, run_message
from .modal import modal_arrays, modal_variables

__all__ = ["save", "load", "write_netcdf", "to_xarray", "from_xarray", "result_to_xarray",
           "ems_to_xarray", "save_ems", "load_ems",
           "result_from_xarray",
           "sweep_to_xarray", "sweep_from_xarray", "check_dataset", "ResultFileError", "FORMAT",
           "ENGINE", "NONFINITE_OK"]

#: layout version written to ``maglevsim_format``; files of a newer layout are refused
FORMAT = 2

#: the netCDF engine (needs h5py)
ENGINE = "h5netcdf"

#: float fields that may hold NaN or inf in a file written by maglevsim (``inf``: no step
#: restricts the stability; ``NaN``: unknown in a layout-1 file); every other float is finite
NONFINITE_OK = frozenset({"stability_limit", "spectral_radius", "rate"})


class ResultFileError(ParameterError):
    """A result file (or dataset) whose content is not what maglevsim writes: a missing
    variable or attribute, a wrong type, NaN, dimensions that do not agree."""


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
    text = ds.attrs.get("case_toml", MISSING)
    if not isinstance(text, str):
        raise ResultFileError("case_toml", _shown(text), "the TOML case file of the run")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError("case_toml", _short(text),
                             f"the TOML case file of the run ({exc})") from None
    solver = doc.get("solver")
    if isinstance(solver, dict) and "support_record" not in solver:
        # written before SolverSettings.support_record: its histories hold the kernel's record
        # of the span a magnet on a support enters (docs/architecture.md, "Support instants")
        solver["support_record"] = "entering"
    # user modal data: rebuilt from the arrays stored beside case_toml (modal_io.py)
    return case_from_dict(doc, modal_arrays=modal_arrays(ds))


def _short(value: Any) -> str:
    text = str(value)
    return text if len(text) < 40 else text[:37] + "..."


def _check_kind(ds: xr.Dataset, kind: str) -> int:
    got = ds.attrs.get("maglevsim_kind")
    if got != kind:
        raise ParameterError("maglevsim_kind", got, f"{kind!r} (a dataset written by maglevsim)")
    raw = ds.attrs.get("maglevsim_format", MISSING)
    if not _is_int(raw):
        raise ResultFileError("maglevsim_format", _shown(raw),
                              f"an integer layout version from 1 to {FORMAT}")
    fmt = int(raw)
    if fmt < 1 or fmt > FORMAT:
        raise ParameterError("maglevsim_format", fmt,
                             f"a layout version from 1 to {FORMAT} (upgrade maglevsim to read "
                             "newer files)")
    return fmt


def _upgrade_format1(ds: xr.Dataset, case) -> xr.Dataset:
    """A layout-1 dataset in the current layout: renamed variables, the solver's step facts
    from ``extra_json``, a ``message`` made from the counters (what is missing is left
    missing, for :func:`check_dataset` to name)."""
    ds = ds.rename({old: new for old, new in schema.FORMAT1_NAMES.items()
                    if old in ds and new not in ds})
    if ds.attrs.get("maglevsim_kind") == "Result":
        attrs = dict(ds.attrs)
        try:
            extra = json.loads(str(attrs.pop("extra_json", "{}")))
            if not isinstance(extra, dict):
                raise ValueError("not a JSON object")
            attrs.setdefault("dt_aligned", int(bool(extra.get("aligned", False))))
            attrs.setdefault("stability_limit", float(extra.get("stability_limit", np.nan)))
            attrs.setdefault("n_slots", int(extra.get("n_slots", 0)))
        except (ValueError, TypeError) as exc:
            raise ResultFileError("extra_json", _short(ds.attrs.get("extra_json")),
                                  f"a JSON object of the solver's step facts ({exc})") from None
        if (_is_int(attrs.get("steady_state")) and _is_int(attrs.get("units_simulated"))
                and "change_history" in ds.variables):
            attrs.setdefault("message", run_message(
                bool(int(attrs["steady_state"])), int(attrs["units_simulated"]),
                np.asarray(ds["change_history"].values).ravel(), case.solver.steady_tol,
                case.solver.max_units))
        ds = ds.assign_attrs(attrs)
    return ds


def _dataset(kind: str, ds: xr.Dataset):
    """Checked dataset of ``kind`` in the current layout, and its case."""
    fmt = _check_kind(ds, kind)
    case = _case(ds)
    if fmt == 1:
        ds = _upgrade_format1(ds, case)
    check_dataset(ds, case)
    return ds, case


# ---------------------------------------------------------------------------------- checks
_WORDS = {"float64": "a finite number", "int64": "an integer", "bool": "0 or 1",
          "str": "a string"}
_KINDS = {"float64": "f", "int64": "iu", "bool": "iub", "str": "USO"}


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_number(value: Any) -> bool:
    return (isinstance(value, (int, float, np.integer, np.floating))
            and not isinstance(value, (bool, np.bool_)))


def _shown(value: Any) -> Any:
    if value is MISSING:
        return value
    if isinstance(value, np.ndarray):
        return Shown(f"<array of shape {value.shape}>")
    if isinstance(value, np.generic):
        value = value.item()
    return _short(value) if isinstance(value, str) else value


def _fail(name: str, value: Any, allowed: str) -> ResultFileError:
    return ResultFileError(name, value, allowed)


def _attr_ok(f: schema.Field, value: Any) -> bool:
    if f.dtype == "str":
        return isinstance(value, str)
    if f.dtype == "int64":
        return _is_int(value)
    if f.dtype == "bool":
        return _is_int(value) and int(value) in (0, 1)
    return _is_number(value) and (f.name in NONFINITE_OK or math.isfinite(float(value)))


def _check_attr(f: schema.Field, attrs: dict) -> None:
    value = attrs.get(f.file_name, MISSING)
    if value is MISSING or not _attr_ok(f, value):
        what = _WORDS[f.dtype] if f.name not in NONFINITE_OK else "a number"
        raise _fail(f.file_name, _shown(value),
                    f"an attribute {f.file_name}: {what} ({f.long_name}"
                    + (f", {f.units}" if f.units not in ("", "1") else "") + ")")


def _check_var(f: schema.Field, ds: xr.Dataset) -> None:
    name = f.file_name
    dims = ", ".join(f.dims)
    if name not in ds.variables:
        raise _fail(name, MISSING, f"a variable {name} over ({dims}) ({f.long_name})")
    var = ds.variables[name]
    if sorted(map(str, var.dims)) != sorted(f.dims):
        raise _fail(name, Shown(f"<a variable over ({', '.join(map(str, var.dims))})>"),
                    f"a variable over ({dims})")
    values = np.asarray(var.values)
    if values.dtype.kind not in _KINDS[f.dtype] or (
            values.dtype.kind == "O" and not all(isinstance(v, str) for v in values.flat)):
        raise _fail(name, Shown(f"<values of type {values.dtype}>"),
                    f"values of type {f.dtype}" + (" (0 or 1)" if f.dtype == "bool" else ""))
    if f.dtype == "bool" and not np.isin(values, (0, 1)).all():
        raise _fail(name, Shown("<values other than 0 and 1>"), "flags, 0 or 1")
    if values.dtype.kind == "f" and f.name not in NONFINITE_OK:
        bad = int(np.count_nonzero(~np.isfinite(values)))
        if bad:
            raise _fail(name, Shown(f"<{bad} NaN or infinite of {values.size} values>"),
                        "finite numbers (maglevsim never writes NaN or inf here)")


def _check_size(ds: xr.Dataset, dim: str, expected: int, why: str) -> None:
    got = ds.sizes.get(dim)
    if got is not None and got != expected:
        raise _fail(f"dimension {dim}", Shown(f"<length {got}>"), f"length {expected} ({why})")


def check_dataset(ds: xr.Dataset, case) -> None:
    """Check a dataset (current layout) against the schema tables and its ``case``.

    Every field of the tables of the dataset's kind is present as an attribute or variable
    with the field's dimensions and type, floats are finite (but :data:`NONFINITE_OK`), and
    the lengths of the dimensions agree with the case and with each other.

    Raises
    ------
    ResultFileError
        Naming the attribute, variable or dimension and what was expected.
    """
    kind = ds.attrs.get("maglevsim_kind")
    if kind == "RoughResult":  # a rough-guideway run (maglevsim.io.rough)
        from .rough import check_rough_dataset

        return check_rough_dataset(ds, case)
    tables = ((schema.RESULT_FIELDS, schema.SOLVER_FIELDS) if kind == "Result"
              else (schema.SWEEP_HEADER, schema.SWEEP_FIELDS))
    for table in tables:
        for f in table:
            if f.dims:
                _check_var(f, ds)
            else:
                _check_attr(f, ds.attrs)
    veh, gw = case.vehicle, case.guideway
    obs = np.asarray(gw.observation_points, dtype=float)
    _check_size(ds, "xi", obs.size, "the observation points of the case's guideway")
    if not np.allclose(ds.variables["xi"].values, obs, rtol=1e-12, atol=0.0):
        raise _fail("xi", Shown(f"<{np.asarray(ds.variables['xi'].values).tolist()}>"),
                    f"the case's observation points {obs.tolist()}")
    if kind == "Result":
        _check_size(ds, "dof", veh.n_dof, "the degrees of freedom of the case's vehicle")
        _check_size(ds, "magnet", veh.n_magnets_total, "the magnets of the case's vehicle")
        _check_size(ds, "mode", gw.n_modes, "guideway.n_modes of the case")
        units = int(ds.attrs["units_simulated"])
        _check_size(ds, "unit_change", units, "units_simulated, one change per unit")
        n_unit = ds.sizes["unit"]
        if not 1 <= n_unit <= units:
            raise _fail("dimension unit", Shown(f"<length {n_unit}>"),
                        f"from 1 to units_simulated = {units} (the units released)")
        for dim in ("time", "unit_time"):
            if ds.sizes[dim] < 1:
                raise _fail(f"dimension {dim}", Shown("<length 0>"), "at least one step")
        last = ds["unit_peaks"].transpose("unit", "xi").values[-1]
        if not np.array_equal(ds["max_deflection"].values, last):
            raise _fail("max_deflection", Shown("<values>"),
                        "the last row of unit_peaks (the peaks of the reported unit)")
    else:
        _check_size(ds, "car", veh.n_cars, "vehicle.n_cars of the case")
        if ds.sizes["speed"] < 1:
            raise _fail("dimension speed", Shown("<length 0>"), "at least one speed")
        names = ds.attrs.get("extra_names", "[]")
        try:
            names = json.loads(names) if isinstance(names, str) else None
        except ValueError:
            names = None
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise _fail("extra_names", _shown(ds.attrs.get("extra_names")),
                        "a JSON list of the names of the extra metrics")
        for name in names:
            var = ds.variables.get(f"extra_{name}")
            if var is None:
                raise _fail(f"extra_{name}", MISSING,
                            f"a variable extra_{name} over (speed, ...) (in extra_names)")
            if not var.dims or var.dims[0] != "speed" or var.dtype.kind not in "fiub":
                raise _fail(f"extra_{name}",
                            Shown(f"<{var.dtype} over ({', '.join(map(str, var.dims))})>"),
                            "numbers over (speed, ...)")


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
    data.update(modal_variables(res.case))  # user modal data: the file self-contained
    _encode(schema.RESULT_FIELDS, lambda n: getattr(res, n), coords, data, attrs)
    _encode(schema.SOLVER_FIELDS, lambda n: getattr(res.solver, n), coords, data, attrs)
    attrs["title"] = (f"maglevsim run: {res.case.name or 'case'} at {res.speed:g} m/s, "
                      f"{res.coupling}")
    attrs["speed_ratio"] = float(res.speed_ratio)
    _encode_stability(res.stability, attrs)
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


def _encode_stability(stab, attrs: dict) -> None:
    """``schema.STABILITY_FIELDS`` of a result's stability (if it has one) into ``attrs``."""
    if stab is not None:
        _encode(schema.STABILITY_FIELDS, lambda n: getattr(stab, n), {}, {}, attrs)


def _decode_stability(ds: xr.Dataset):
    """The stability of a result file (``None`` if it has none: written before it existed)."""
    if "stability_verdict" not in ds.attrs:
        return None
    from ..stability.periodic import PeriodicStability

    for f in schema.STABILITY_FIELDS:
        _check_attr(f, ds.attrs)
    return PeriodicStability(**_decode(schema.STABILITY_FIELDS, ds))


def result_from_xarray(ds: xr.Dataset) -> Result:
    """Rebuild a :class:`Result` from :func:`result_to_xarray`'s dataset (or a layout-1 one)."""
    ds, case = _dataset("Result", ds)
    solver = SolverInfo(**_decode(schema.SOLVER_FIELDS, ds))
    return Result(case=case, solver=solver, stability=_decode_stability(ds),
                  **_decode(schema.RESULT_FIELDS, ds))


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
    data.update(modal_variables(sw.case))  # user modal data: the file self-contained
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
             for name in json.loads(ds.attrs.get("extra_names", "[]"))}
    return SweepResult(case=case, data=_decode(schema.SWEEP_FIELDS, ds), extra=extra,
                       **_decode(schema.SWEEP_HEADER, ds))


# ---------------------------------------------------------------------------------- files
def to_xarray(obj: Result | SweepResult) -> xr.Dataset:
    """The dataset of a :class:`Result` or :class:`SweepResult`."""
    if isinstance(obj, Result):
        return result_to_xarray(obj)
    if isinstance(obj, SweepResult):
        return sweep_to_xarray(obj)
    if type(obj).__name__ == "RoughResult":  # maglevsim.runs.rough (imported only if used)
        from .rough import rough_to_xarray

        return rough_to_xarray(obj)  # type: ignore[arg-type]
    raise ParameterError("obj", type(obj).__name__, "a maglevsim Result or SweepResult")


def from_xarray(ds: xr.Dataset) -> Result | SweepResult:
    """A :class:`Result` or :class:`SweepResult`, as the dataset's ``maglevsim_kind`` says."""
    kind = ds.attrs.get("maglevsim_kind")
    if kind == "Result":
        return result_from_xarray(ds)
    if kind == "SweepResult":
        return sweep_from_xarray(ds)
    if kind == "RoughResult":
        from .rough import rough_from_xarray

        return rough_from_xarray(ds)  # type: ignore[return-value]
    raise ParameterError("maglevsim_kind", kind,
                         "'Result' or 'SweepResult' (a dataset written by maglevsim)")


def save(obj: Result | SweepResult, path: str | os.PathLike) -> Path:
    """Write ``obj`` to the netCDF file ``path`` (engine ``h5netcdf``), atomically.

    The file is built in memory and written under a temporary name in the same directory, then
    moved into place with :func:`os.replace`: an interrupted write never leaves a truncated
    file at ``path``, and a failing disk (full, a file-size limit) is a plain ``OSError`` of
    that write. (HDF5 never sees the failing disk: when its own writes fail, it prints
    tracebacks while freeing its objects and can crash the process when it closes the file.)

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        If the file cannot be written.
    """
    return write_netcdf(to_xarray(obj), path)


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write the Dataset ``ds`` to the netCDF file ``path`` as :func:`save` does: built in
    memory by ``h5netcdf``, then written atomically (:func:`maglevsim.files.atomic_write`)."""
    buf = _io.BytesIO()
    ds.to_netcdf(buf, engine=ENGINE)  # type: ignore[call-overload]  # a file object: allowed
    return atomic_write(path, buf.getvalue())


def _read_quietly(p: Path) -> tuple[xr.Dataset | None, str | None]:
    """``(dataset, None)`` or ``(None, why it failed)``; a failed open's half-made h5netcdf
    file is freed here without the "Exception ignored in File.close" lines its finalizer
    would print (and no warnings are shown)."""
    hook = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                return xr.load_dataset(p, engine=ENGINE, decode_times=False,
                                       decode_timedelta=False), None
            except Exception as exc:  # h5py/h5netcdf raise many kinds for a foreign file
                what = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
            gc.collect()
            return None, what
    finally:
        sys.unraisablehook = hook


def load(path: str | os.PathLike) -> Result | SweepResult:
    """Read a file written by :func:`save`: a :class:`Result` or a :class:`SweepResult`.

    The content is checked first (:func:`check_dataset`); the warnings h5py, h5netcdf and
    xarray give about foreign files are not shown.

    Raises
    ------
    ParameterError
        If the file cannot be read or was not written by maglevsim;
        :class:`ResultFileError` (a ParameterError) if its content is not what maglevsim
        writes. The message starts with the file name.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError("file", str(p), "an existing maglevsim result file (.nc)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds, what = _read_quietly(p)
        if ds is None:
            raise ParameterError("file", str(p), f"a netCDF-4 file written by maglevsim "
                                 f"({what})")
        try:
            return from_xarray(ds)
        except ParameterError as exc:
            raise exc.in_file(p) from None
        except Exception as exc:  # a check missed: still one line naming the file
            raise ResultFileError("file", str(p), "a file written by maglevsim "
                                  f"({type(exc).__name__}: {' '.join(str(exc).split())})"
                                  ) from None


# ---------------------------------------------------------------------------------- bridge
def bridge_to_xarray(bridge) -> xr.Dataset:
    """A :class:`maglevsim.bridge.BridgeResult` as a Dataset (``maglevsim_kind`` =
    ``"BridgeResult"``; written, not read back by :func:`load`).

    Variables: the histories ``deflection, slope, moment, shear, acceleration`` (x, time) and
    ``reactions`` (support, time); per x ``<q>_max``, ``<q>_min``, ``<q>_static_max``,
    ``<q>_static_min``, ``<q>_daf``; per support ``reactions_max``, ``reactions_min``,
    ``reactions_static_max``, ``reactions_daf``. Signs: :mod:`maglevsim.bridge.beam`.
    """
    from ..bridge import HISTORIES

    h = bridge.history
    coords = {"x": _var(("x",), bridge.x, "m", "position along the unit"),
              "time": _var(("time",), bridge.time, "s", "time (unit passage and free "
                           "vibration)"),
              "support": _var(("support",), bridge.supports, "m", "support position")}
    data = {}
    for q, u in HISTORIES.items():
        data[q] = _var(("x", "time"), h.get(q), u, q)
        env = bridge.envelope(q)
        data[f"{q}_max"] = _var(("x",), env["max"], u, f"max of {q} over time")
        data[f"{q}_min"] = _var(("x",), env["min"], u, f"min of {q} over time")
        if q != "acceleration":
            data[f"{q}_static_max"] = _var(("x",), bridge.static[f"{q}_max"], u,
                                           f"static max of {q} under the same train")
            data[f"{q}_static_min"] = _var(("x",), bridge.static[f"{q}_min"], u,
                                           f"static min of {q} under the same train")
            data[f"{q}_daf"] = _var(("x",), bridge.daf(q), "1", f"dynamic amplification of {q}")
    env = bridge.envelope("reactions")
    data["reactions"] = _var(("support", "time"), h.reactions, "N",
                             "support reaction (upward)")
    data["reactions_max"] = _var(("support",), env["max"], "N", "max reaction")
    data["reactions_min"] = _var(("support",), env["min"], "N", "min reaction")
    data["reactions_static_max"] = _var(("support",), bridge.static["reactions_max"], "N",
                                        "static max reaction under the same train")
    data["reactions_daf"] = _var(("support",), bridge.daf("reactions"), "1",
                                 "dynamic amplification of the reaction")
    attrs = _common_attrs("BridgeResult", bridge.case)
    attrs.update(speed=float(bridge.speed), n_modes=int(h.n_modes),
                 static_correction=int(h.static_correction),
                 deflection_ratio_ym=float(bridge.deflection_ratio_ym),
                 title=f"maglevsim bridge quantities at {bridge.speed:g} m/s")
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


def save_bridge(bridge, path: str | os.PathLike) -> Path:
    """Write :func:`bridge_to_xarray` of ``bridge`` to the netCDF file ``path``."""
    return write_netcdf(bridge_to_xarray(bridge), path)


__all__ += ["bridge_to_xarray", "save_bridge"]
# ---------------------------------------------------------------------------------- EMS runs
def ems_to_xarray(res) -> xr.Dataset:
    """The Dataset of an :class:`maglevsim.runs.ems_result.EmsResult` (``schema.EMS_RESULT_FIELDS``;
    kind ``"ems_result"``; limits as attributes ``current_limit_time`` / ``_magnet``, ...)."""
    coords: dict = {}
    data: dict = {}
    attrs = _common_attrs("ems_result", res.case)
    _encode(schema.EMS_RESULT_FIELDS, lambda name: getattr(res, name), coords, data, attrs)
    for key in ("current_limit", "voltage_limit"):
        t, m = getattr(res, key)
        attrs[f"{key}_time"] = float(t)
        attrs[f"{key}_magnet"] = int(m)
    coords["magnet"] = _var(("magnet",), np.asarray(res.magnet_labels, dtype=str), "",
                            "magnet")
    _encode_stability(getattr(res, "stability", None), attrs)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def save_ems(res, path: str | os.PathLike) -> Path:
    """Write an EMS run's result to the netCDF file ``path`` (atomically, as :func:`save`)."""
    return write_netcdf(ems_to_xarray(res), path)


def load_ems(path: str | os.PathLike):
    """Read a file written by :func:`save_ems` back into an
    :class:`~maglevsim.runs.ems_result.EmsResult` (the case from ``case_toml``).

    Raises
    ------
    ResultFileError
        For a file that is not an EMS result of this format (naming the file and what).
    """
    from ..runs.ems_result import EmsResult

    p = Path(path)
    ds, why = _read_quietly(p)
    if ds is None:
        raise ResultFileError("file", str(p), f"a maglevsim netCDF file ({why})")
    try:
        _check_kind(ds, "ems_result")
        case = _case(ds)
        for f in schema.EMS_RESULT_FIELDS:
            if f.dims:
                _check_var(f, ds)
            elif f.name != "event_time":  # NaN when the run ended normally
                _check_attr(f, ds.attrs)
            elif not _is_number(ds.attrs.get(f.name)):
                raise _fail(f.name, _shown(ds.attrs.get(f.name, MISSING)),
                            "an attribute event_time: a number (s; NaN: no event)")
        values = _decode(schema.EMS_RESULT_FIELDS, ds)
        values["stability"] = _decode_stability(ds)
    except ParameterError as exc:
        raise exc.in_file(p) from None
    values["dof_labels"] = tuple(values["dof_labels"])
    def limit(key: str) -> tuple[float, int]:
        return (float(ds.attrs.get(f"{key}_time", np.nan)),
                int(ds.attrs.get(f"{key}_magnet", -1)))

    return EmsResult(case=case, **values, current_limit=limit("current_limit"),
                     voltage_limit=limit("voltage_limit"))


# --------------------------------------------------------- bridge quantities of a passage
def save_passage_bridge(bridge, path: str | os.PathLike, *, histories: bool = False) -> Path:
    """Write a :class:`maglevsim.bridge.PassageBridge` to the netCDF file ``path``
    (atomically; layout: :func:`maglevsim.io.passage.passage_bridge_to_xarray`)."""
    from .passage import passage_bridge_to_xarray

    return write_netcdf(passage_bridge_to_xarray(bridge, histories=histories), path)


def load_passage_bridge(path: str | os.PathLike) -> xr.Dataset:
    """Read a file written by :func:`save_passage_bridge`: its Dataset, checked to be one
    (kind ``"PassageBridge"``, a known format); ``json.loads(ds.attrs["summary_json"])`` is
    the summary.

    Raises
    ------
    ParameterError
        A file that cannot be read or is not a passage's bridge quantities (naming the file).
    """
    p = Path(path)
    ds, why = _read_quietly(p)
    if ds is None:
        raise ResultFileError("file", str(p), f"a maglevsim netCDF file ({why})")
    try:
        _check_kind(ds, "PassageBridge")
        for name in ("summary_json", "case_toml"):
            if not isinstance(ds.attrs.get(name), str):
                raise ResultFileError(name, _shown(ds.attrs.get(name, MISSING)),
                                      "a JSON / TOML text attribute")
    except ParameterError as exc:
        raise exc.in_file(p) from None
    return ds


__all__ += ["save_passage_bridge", "load_passage_bridge"]
