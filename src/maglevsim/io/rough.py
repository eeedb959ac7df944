"""Rough-run result files: :class:`maglevsim.runs.rough.RoughResult` <-> xarray <-> netCDF.

``maglevsim_kind = "RoughResult"``; the variables and attributes are the rows of
:data:`maglevsim.runs.schema.ROUGH_FIELDS` (histories over (dof|magnet, time), the profile over
``x``, the band over ``band_edge``, the max deflection over ``xi``) and
:data:`~maglevsim.runs.schema.ROUGH_STATISTICS` (``stat_<name>`` over ``car``), with the case as
TOML in ``case_toml`` (its ``[irregularity]`` table included): the seed, spectrum, band and the
profile itself are in the file. :func:`maglevsim.io.save` / :func:`maglevsim.io.load` dispatch
here; on read every field is checked present with its dims and type, and the sizes against
the case.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..runs import schema
from ..runs.rough import RoughResult
from .steady import (
    ResultFileError,
    _check_attr,
    _check_size,
    _check_var,
    _common_attrs,
    _decode,
    _encode,
    _var,
)

__all__ = ["rough_to_xarray", "rough_from_xarray", "check_rough_dataset"]


def rough_to_xarray(res: RoughResult) -> xr.Dataset:
    """``res`` as an :class:`xarray.Dataset`."""
    magnets = [lab for lab in res.dof_labels if lab.startswith("magnet")]
    coords = {
        "magnet": _var(("magnet",), np.array(magnets, dtype=str), "", "magnet (car.magnet)"),
        "car": _var(("car",), np.arange(1, res.n_cars + 1), "", "car number"),
    }
    data: dict = {}
    attrs = _common_attrs("RoughResult", res.case)
    _encode(schema.ROUGH_FIELDS, lambda n: getattr(res, n), coords, data, attrs)
    _encode(schema.ROUGH_STATISTICS, lambda n: res.statistics[n], coords, data, attrs)
    attrs["title"] = (f"maglevsim rough run: {res.case.name or 'case'} at {res.speed:g} m/s, "
                      f"{res.spectrum or 'measured profile'}, {res.units} units")
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


def check_rough_dataset(ds: xr.Dataset, case) -> None:
    """Every field present with its dims and type; sizes against the case."""
    for f in (*schema.ROUGH_FIELDS, *schema.ROUGH_STATISTICS):
        if f.dims:
            if f.name in ("band", "n_mv") and f.file_name in ds.variables:
                continue  # NaN allowed: a measured profile's band
            _check_var(f, ds)
        else:
            _check_attr(f, ds.attrs)
    veh = case.vehicle
    _check_size(ds, "dof", veh.n_dof, "the degrees of freedom of the case's vehicle")
    _check_size(ds, "magnet", veh.n_magnets_total, "the magnets of the case's vehicle")
    _check_size(ds, "car", veh.n_cars, "vehicle.n_cars of the case")
    if case.irregularity is None:
        raise ResultFileError("case_toml", "a case without [irregularity]",
                              "the case of a rough run (with its [irregularity] table)")


def rough_from_xarray(ds: xr.Dataset) -> RoughResult:
    """Rebuild a :class:`RoughResult` from :func:`rough_to_xarray`'s dataset."""
    from .steady import _dataset

    ds, case = _dataset("RoughResult", ds)
    stats = _decode(schema.ROUGH_STATISTICS, ds)
    return RoughResult(case=case, statistics=stats, **_decode(schema.ROUGH_FIELDS, ds))
