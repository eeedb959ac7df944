"""A design study's results: the multi-dimensional Dataset of :func:`maglevsim.study.run`,
its netCDF file, and what the study's limits make of it (:func:`checks`, :func:`feasible`,
:func:`optimum`).

Split from :mod:`maglevsim.study` (the study file, its grid and its run), which re-exports
these names: ``maglevsim.study.save`` and ``maglevsim.study_data.save`` are the same function.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParameterError
from .runs import schema
from .study import _GRAVITY, OPERATING, Axis, Study, axis_names

__all__ = ["save", "load", "design_dims", "checks", "feasible", "optimum"]



def axis_coords(study: Study) -> dict[str, Any]:
    """The coordinates of a study's axes and linked parameters (name -> (dim, values,
    attrs with units and long name)), on one dimension ``point`` for a zipped grid."""
    from .study import axis_param_of

    coords: dict[str, Any] = {}
    for a in study.axes:
        coords[a.name] = ((study.dims[0] if study.grid == "zip" else a.name), _coord(a),
                          {"units": a.param.units, "long_name": a.param.doc})
    for lname, (aname, values) in study.linked.items():
        p = axis_param_of(lname)
        coords[lname] = (study.dims[0] if study.grid == "zip" else aname,
                         _coord(Axis(lname, values, p)), {"units": p.units, "long_name": p.doc})
    return coords


def study_attrs(study: Study, title: str, **extra: Any) -> dict[str, Any]:
    """The attributes every study Dataset carries (kind, version, the study file, grid, axes,
    linked, limits, optimum, coupling), ``title`` and ``extra``."""
    from ._version import __version__

    return {"maglevsim_kind": "Study", "maglevsim_version": __version__,
            "study_name": study.name, "study_toml": study.text, "grid": study.grid,
            "axes": json.dumps([a.name for a in study.axes]),
            "linked": json.dumps({k: v[0] for k, v in study.linked.items()}),
            "limits": json.dumps(study.limits), "optimum": json.dumps(study.optimum),
            "coupling": study.coupling, **extra, "title": title}


def _coord(a: Axis) -> np.ndarray:
    if a.param.kind == "floats":
        return np.array([json.dumps(list(v)) for v in a.values], dtype=str)
    if a.param.kind == "bool":
        return np.array(a.values, dtype=np.int8)
    if a.param.kind == "choice":
        return np.array(a.values, dtype=str)
    return np.array(a.values, dtype=float if a.param.kind == "float" else np.int64)


def _param_value(case: Any, name: str) -> float:
    table, key = name.split(".", 1)
    obj = {"vehicle": case.vehicle, "guideway": case.guideway, "solver": case.solver,
           "preset_options": None}[table]
    if obj is None:
        obj = case.vehicle if key != "guideway" else case.guideway
        key = {"guideway": "span_type"}.get(key, key)
    return float(getattr(obj, key))


def _dataset(study: Study, items: list, points: list[dict]):
    import xarray as xr


    dims, shape = study.dims, study.shape
    xis = sorted({float(x) for c, _, _ in items for x in c.guideway.observation_points})
    n_car = max(c.vehicle.n_cars for c, _, _ in items)
    sizes = {"xi": len(xis), "car": n_car}
    coords: dict[str, Any] = {"xi": ("xi", np.array(xis), {"units": "1",
                                                            "long_name": "observation point "
                                                            "x / L"}),
                              "car": ("car", np.arange(1, n_car + 1), {"long_name":
                                                                        "car number"})}
    coords.update(axis_coords(study))
    data: dict[str, Any] = {}
    for f in schema.SWEEP_FIELDS:
        extra = f.dims[1:]
        full = shape + tuple(sizes[d] for d in extra)
        if f.dtype == "str":
            arr = np.empty(full, dtype=object)
        elif f.dtype in ("int64", "bool"):
            arr = np.zeros(full, dtype=np.int64 if f.dtype == "int64" else np.int8)
        else:
            arr = np.full(full, np.nan)
        for flat, (pt, (case, _, _)) in enumerate(zip(points, items, strict=True)):
            ix = np.unravel_index(flat, shape)
            value = pt[f.name]
            if not extra:
                arr[ix] = value
            elif extra == ("xi",):
                pos = [xis.index(float(x)) for x in case.guideway.observation_points]
                arr[ix + (pos,)] = value
            else:
                arr[ix + (slice(0, len(value)),)] = value
        if f.dtype == "str":
            arr = arr.astype(str)
        data[f.name] = (dims + extra, arr, {"units": f.units, "long_name": f.long_name})
    per_point = {"critical_speed": ("m/s", "first critical speed v_c",
                                    lambda c: c.guideway.critical_speed),
                 "static_deflection": ("m", "y_m = W L^3 / (48 EI), W the whole vehicle's "
                                       "weight",
                                       lambda c: c.guideway.static_midspan_deflection(
                                           c.vehicle.weight)),
                 "span_length": ("m", "span length L", lambda c: c.guideway.span_length)}
    for name, (units, long_name, fn) in per_point.items():
        arr = np.array([float(fn(c)) for c, _, _ in items]).reshape(shape)
        data[name] = (dims, arr, {"units": units, "long_name": long_name})
    y_m = data["static_deflection"][1]
    data["max_deflection_ratio"] = (dims + ("xi",), data["max_deflection"][1]
                                    / y_m.reshape(shape + (1,)),
                                    {"units": "1", "long_name": "max |w| / y_m"})
    axis_names_ = [a.name for a in study.axes]
    if "speed" in axis_names_:  # the coordinate holds it; add the ratio of each point
        del data["speed"]
        ratio = np.array([v / c.guideway.critical_speed for c, _, v in items]).reshape(shape)
        data["speed_ratio"] = (dims, ratio, {"units": "1", "long_name": "speed ratio v / v_c"})
    if study.optimum:
        target = next(iter(study.optimum.values()))
        data["cost"] = (dims, np.array([_param_value(c, target) for c, _, _ in items])
                        .reshape(shape), {"units": axis_names()[target].units,
                                          "long_name": f"{target} (the optimum's cost)"})
    if study.stability:
        from .stability_map import add_stability

        add_stability(data, items, dims, shape)
    attrs = study_attrs(study, f"maglevsim study: {study.name or 'study'}, "
                               f"{study.n_points} points")
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


# ---------------------------------------------------------------------------------- files
def save(ds, path: str | os.PathLike) -> Path:
    """Write a study's dataset to the netCDF file ``path`` (h5netcdf), atomically."""
    from .io import write_netcdf

    return write_netcdf(ds, path)


def load(path: str | os.PathLike):
    """Read a study's dataset written by :func:`save`."""
    import xarray as xr

    from .io import ENGINE

    p = Path(path)
    try:
        with xr.open_dataset(p, engine=ENGINE) as ds:
            out = ds.load()
    except (OSError, ValueError) as exc:
        raise ParameterError("study result", str(p), f"a netCDF file written by maglevsim "
                             f"study ({type(exc).__name__})") from None
    if out.attrs.get("maglevsim_kind") != "Study":
        raise ParameterError("maglevsim_kind", out.attrs.get("maglevsim_kind"),
                             "'Study' (a file written by maglevsim study)", file=p)
    for name in ("dt_criterion",):
        if name in out and out[name].dtype == object:
            out[name] = out[name].astype(str)
    return out


# ---------------------------------------------------------------------------------- limits
def design_dims(ds) -> list[str]:
    """The design dimensions of a study's dataset (every grid dimension but the speed's)."""
    axes = json.loads(ds.attrs["axes"])
    if ds.attrs.get("grid") == "zip":
        return ["point"]
    return [a for a in axes if a not in OPERATING]


def _operating(ds) -> list[str]:
    return [a for a in json.loads(ds.attrs["axes"]) if a in OPERATING
            and ds.attrs.get("grid") != "zip"]


def checks(ds) -> dict:
    """Each limit of the study as a boolean DataArray over the grid: the limit holds."""
    limits = json.loads(ds.attrs.get("limits", "{}"))
    out = {}
    if "deflection_limit" in limits:
        out["deflection_limit"] = (ds["max_deflection"].max("xi")
                                   <= limits["deflection_limit"] * ds["span_length"])
    if "acceleration_limit_g" in limits:
        out["acceleration_limit_g"] = (ds["max_car_acceleration"]
                                       <= limits["acceleration_limit_g"] * _GRAVITY)
    if "sperling_limit" in limits:
        out["sperling_limit"] = ds["sperling_wz"].max("car") <= limits["sperling_limit"]
    if "a_w_limit" in limits:
        out["a_w_limit"] = ds["a_w"].max("car") <= limits["a_w_limit"]
    return out


def feasible(ds):
    """Whether each design meets every limit at every speed (a boolean DataArray over the
    design dimensions; ``None`` when the study states no limit)."""
    c = checks(ds)
    if not c:
        return None
    ok = None
    for v in c.values():
        ok = v if ok is None else (ok & v)
    ops = _operating(ds)
    return ok.all(ops) if ops else ok


def optimum(ds) -> dict | None:
    """The feasible design of least cost (``[optimum]`` of the study file): its design
    coordinates and cost, or ``None`` (no optimum asked, or no design meets the limits)."""
    opt = json.loads(ds.attrs.get("optimum", "{}"))
    ok = feasible(ds)
    if not opt or ok is None or not bool(ok.any()):
        return None
    ops = _operating(ds)
    cost = ds["cost"].max(ops) if ops else ds["cost"]
    sign = 1.0 if "minimise" in opt else -1.0
    c = np.where(ok.values, sign * cost.transpose(*ok.dims).values, np.inf)
    flat = int(np.argmin(c))  # the first in grid order on a tie
    ix = np.unravel_index(flat, c.shape)
    at = {d: ok[d].values[i].item() for d, i in zip(ok.dims, ix, strict=True)}
    point = {name: coord.values.item() for name, coord in
             ok.isel(dict(zip(ok.dims, ix, strict=True))).coords.items()}
    return {"design": at, "coords": point, "cost": float(sign * c[ix]),
            "parameter": next(iter(opt.values()))}
