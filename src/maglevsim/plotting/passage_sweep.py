"""Plots of passage sweeps and studies (:mod:`maglevsim.batch.passage_sweep`): each metric against
the constant speed of the passage. Every function takes a Dataset (``PassageSweep.to_xarray()``
or a passage study's), draws into ``ax=`` when given and returns the Axes; it never calls
``plt.show()``. The metrics are taken from the Dataset as they come (names, units and long
names from the variables' attributes), so a metric added to
:func:`maglevsim.batch.passage_sweep.passage_metrics` is drawn without being listed here.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from ..errors import ParameterError, choice_words

__all__ = ["plot_metric", "plot_metrics", "headline_metrics", "UNIT_PANEL", "DAF_PANEL"]

#: the panel of :func:`plot_metrics` that holds every unit's peak deflection ratio
UNIT_PANEL = "unit_max_deflection_ratio"


#: the panel of :func:`plot_metrics` that holds every governing DAF (``bridge_daf_<q>``)
DAF_PANEL = "bridge_daf"


def _where(name: str) -> bool:
    """A metric that says where or when (a unit index, x, a time) or repeats a static value:
    not drawn one per panel."""
    return (name.endswith(("_unit", "_x", "_time")) or name.startswith(
        ("bridge_governing_", "bridge_static_max_", "bridge_passes_", "bridge_min_margin_unit_")))


def headline_metrics(ds) -> list[str]:
    """The metrics drawn one per panel: all but the per-unit ones (``unit<k>_...``), the
    governing unit's index and the bridge figures' places and times
    (``bridge_*_unit/_x/_time``, ``bridge_governing_*``) and static maxima; the bridge DAFs
    share one panel (:data:`DAF_PANEL`)."""
    names = [str(k) for k in ds.data_vars]
    out = [k for k in names if not k.startswith("unit") and not _where(k)
           and not k.startswith("bridge_daf_")]
    if any(k.startswith("bridge_daf_") for k in names):
        first = next(i for i, k in enumerate(out) if k.startswith("bridge_")) \
            if any(k.startswith("bridge_") for k in out) else len(out)
        out.insert(first, DAF_PANEL)
    return out


def _lines(ds, name: str, ax, label: str | None = None, **line_kwargs) -> None:
    """``ds[name]`` against ``speed``, one line per point of the other dimensions."""
    if name not in ds.data_vars:
        raise ParameterError("metric", name, choice_words([str(k) for k in ds.data_vars]))
    if "speed" not in ds[name].dims:
        raise ParameterError("metric", name, "a metric over the speed dimension (a zipped "
                             "study has none: plot it from its Dataset)")
    da = ds[name].transpose("speed", ...)
    v = ds["speed"].values
    order = np.argsort(v, kind="stable")
    others = [d for d in da.dims if d != "speed"]
    flat = da.values.reshape(v.size, -1)
    for j in range(flat.shape[1]):
        where = np.unravel_index(j, [ds.sizes[d] for d in others]) if others else ()
        text = ", ".join(f"{d} = {ds[d].values[i]}" for d, i in zip(others, where,
                                                                     strict=True))
        lab = ", ".join(x for x in (label, text) if x) or None
        ax.plot(v[order], flat[order, j], label=lab,
                **{"marker": "o", "markersize": 3, **line_kwargs})


def _ylabel(ds, name: str) -> str:
    units = ds[name].attrs.get("units", "")
    return f"{name} ({units})" if units not in ("", "1") else name


def plot_metric(ds, metric: str = "max_deflection_ratio", ax=None, *, label: str | None = None,
                **line_kwargs):
    """One metric against speed (m/s); the other grid dimensions of a study as one line each.

    Parameters
    ----------
    ds : xarray.Dataset
        A passage sweep's (:meth:`maglevsim.batch.passage_sweep.PassageSweep.to_xarray`) or a
        passage study's Dataset, with a ``speed`` dimension.
    metric : str
        A variable of ``ds``, :data:`UNIT_PANEL` for every unit's peak deflection ratio, or
        :data:`DAF_PANEL` for every governing bridge DAF.
    ax : matplotlib Axes, optional
    label : str, optional
        Names this Dataset's lines in the legend.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    if metric == UNIT_PANEL:
        units = [str(k) for k in ds.data_vars if str(k).startswith("unit")
                 and str(k).endswith("_max_deflection_ratio")]
        for name in sorted(units, key=lambda s: int(s[4:s.index("_")])):
            _lines(ds, name, ax, label=", ".join(x for x in (label, name[:name.index("_")])
                                                 if x), **line_kwargs)
        ax.set_ylabel("peak |w| / y_m of each unit")
    elif metric == DAF_PANEL:
        for name in [str(k) for k in ds.data_vars if str(k).startswith("bridge_daf_")]:
            _lines(ds, name, ax, label=", ".join(x for x in (label, name[len("bridge_daf_"):])
                                                 if x), **line_kwargs)
        ax.set_ylabel("governing DAF over the viaduct")
        ax.set_title("bridge DAFs (dynamic / static max, same train)", fontsize="small")
    else:
        _lines(ds, metric, ax, label=label, **line_kwargs)
        ax.set_ylabel(_ylabel(ds, metric))  # the long name is the variable's attribute
        ax.set_title(metric, fontsize="small")
    ax.set_xlabel("speed v (m/s)")
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize="small")
    return ax


def plot_metrics(ds, metrics: list[str] | None = None):
    """Every headline metric (:func:`headline_metrics`) and the units' peaks
    (:data:`UNIT_PANEL`) against speed, one panel each; returns the first panel's Axes (its
    ``.figure`` is the whole figure)."""
    names = (headline_metrics(ds) + [UNIT_PANEL]) if metrics is None else list(metrics)
    ncol = 3
    nrow = math.ceil(len(names) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.0 * nrow),
                             layout="constrained", squeeze=False)
    for ax, name in zip(axes.flat, names, strict=False):
        plot_metric(ds, name, ax=ax)
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    fig.suptitle(ds.attrs.get("title", "passage sweep"))
    return axes.flat[0]
