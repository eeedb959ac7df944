"""Design studies over rough guideways: speed x roughness (any ``irregularity.*`` axis) with
Monte Carlo samples.

A study whose base case has an ``[irregularity]`` table (:mod:`maglevsim.study`) runs every
point as :func:`maglevsim.batch.montecarlo.monte_carlo` would: ``irregularity.samples`` samples from
its master seed, all points' samples handed together to :func:`maglevsim.batch.sweep.run_points`
(pool, Dask; no checkpoints). Axes may be ``irregularity.<key>``
(:data:`maglevsim.model.irregularity.IRREGULARITY` and ``irregularity.spectrum``, e.g.
``"irregularity.spectrum" = ["fra-3", "fra-4", "fra-5"]``).

The Dataset: dimensions the axes, ``car`` and ``sample``; for each statistic of
:data:`maglevsim.runs.rough.STATISTICS` its mean over the samples under the statistic's own name
(``a_w``, ``sperling_wz``: the study's ``a_w_limit`` / ``sperling_limit`` and
``plotting.study``'s ``a_w`` / ``sperling_wz`` metrics then read them), ``<name>_std``
(ddof 1), ``<name>_p5``, ``<name>_p50``, ``<name>_p95`` and every sample's value
``<name>_samples`` (..., sample, car).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from .errors import Shown
from .model.params import Param

__all__ = ["axis_names", "run"]


def axis_names() -> dict[str, Param]:
    """The ``irregularity.<key>`` axis names -> their parameter."""
    from .model.irregularity import IRREGULARITY
    from .model.roughness import list_spectra

    out = {"irregularity.spectrum": Param("spectrum", "choice", "irregularity spectrum",
                                          choices=tuple(list_spectra()))}
    out.update({f"irregularity.{k}": p for k, p in IRREGULARITY.items()
                if p.kind in ("float", "int", "bool")})
    return out


def run(study, items: list, *, workers: int = 1, scheduler: str = "processes",
        address: Any = None, progress=None):
    """Run the samples of every point (``items``: :func:`maglevsim.study.cases`) and return
    the Dataset (module docstring)."""
    import xarray as xr

    from .batch.montecarlo import PERCENTILES, sample_statistics
    from .batch.runner import run_points
    from .errors import ParameterError
    from .runs.rough import STATISTICS

    for key in study.limits:  # never dropped silently: only the comfort limits apply here
        if key not in ("a_w_limit", "sperling_limit"):
            raise ParameterError(f"limits.{key}", study.limits[key], "a_w_limit or "
                                 "sperling_limit in a study over a rough guideway (the "
                                 "statistics of a rough run are comfort statistics)")
    if study.optimum:
        raise ParameterError("optimum", Shown("{...}"), "no [optimum] in a study over a "
                             "rough guideway (not yet: its statistics are distributions)")
    runs = []
    owners = []
    n_samples = 0
    for k, (case, coupling, speed) in enumerate(items):
        irr = case.irregularity
        master = irr.seed if irr.master_seed is None else irr.master_seed
        n_samples = max(n_samples, irr.samples)
        for i in range(irr.samples):
            runs.append((replace(case, irregularity=replace(irr, master_seed=int(master),
                                                            sample=i)), coupling, speed))
            owners.append((k, i))
    out = run_points(runs, workers=workers, scheduler=scheduler, address=address,
                     progress=progress, work=sample_statistics)
    dims, shape = study.dims, study.shape
    n_car = max(c.vehicle.n_cars for c, _, _ in items)
    data: dict[str, Any] = {}
    from .study_data import axis_coords, study_attrs

    coords: dict[str, Any] = {"car": ("car", np.arange(1, n_car + 1), {"long_name": "car"}),
                              "sample": ("sample", np.arange(n_samples),
                                         {"long_name": "Monte Carlo sample"})}
    coords.update(axis_coords(study))
    for name, (units, long) in STATISTICS.items():
        arr = np.full((len(items), n_samples, n_car), np.nan)
        for (k, i), pt in zip(owners, out, strict=True):
            arr[k, i, : len(pt[name])] = pt[name]
        full = arr.reshape(shape + (n_samples, n_car))
        attrs = {"units": units, "long_name": long}
        data[f"{name}_samples"] = (dims + ("sample", "car"), full, attrs)
        data[name] = (dims + ("car",), np.nanmean(full, axis=-2),
                      {**attrs, "long_name": f"{long}: mean over the samples"})
        data[f"{name}_std"] = (dims + ("car",), (np.nanstd(full, axis=-2, ddof=1)
                                                 if n_samples > 1 else np.zeros(
                                                     shape + (n_car,))),
                               {**attrs, "long_name": f"{long}: standard deviation"})
        for q in PERCENTILES:
            data[f"{name}_p{q:g}"] = (dims + ("car",), np.nanpercentile(full, q, axis=-2),
                                      {**attrs, "long_name": f"{long}: {q:g}th percentile"})
    # read by the study CLI and plots (non-steady points are flagged there): a rough run is a
    # fixed length, complete when it returns, so every point is 1
    data["steady_state"] = (dims, np.ones(shape, dtype=np.int8),
                            {"units": "", "long_name": "run complete (a rough run has a fixed "
                             "length, no steady state: always 1)"})
    data["span_length"] = (dims, np.array([c.guideway.span_length for c, _, _ in items])
                           .reshape(shape), {"units": "m", "long_name": "span length L"})
    import json

    attrs = study_attrs(study, f"maglevsim rough study: {study.name or 'study'}, "
                               f"{study.n_points} points x {n_samples} samples",
                        optimum=json.dumps({}), rough="1")
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)
