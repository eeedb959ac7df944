"""Plots of a speed sweep (:class:`maglevsim.batch.sweep.SweepResult`) against v / v_c. Every
function takes ``ax=`` and returns it, and never calls ``plt.show()``.

Overlays work as for one run (:mod:`maglevsim.plotting.results`): ``ax`` of an earlier plot,
``label`` naming this sweep's lines, further keyword arguments to every line. The top axis in
m/s (and the right axis of ``comfort``) is added once per axes: it is the first sweep's
(``v = (v / v_c) v_c`` with that sweep's v_c) and is left out when an overlaid sweep's v_c
differs from it, so no axis shows a scale that is wrong for some of the lines.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..errors import check_choice
from .results import _legend, _name, _title

__all__ = ["SWEEP_KINDS", "plot_sweep", "plot_sweep_deflection_ratio",
           "plot_sweep_car_acceleration", "plot_sweep_magnet_acceleration", "plot_sweep_comfort"]


def _axes(ax):
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    return ax


def _decorate(sw, ax, ylabel: str) -> None:
    ax.set_xlabel("speed ratio v / v_c (-)")
    ax.set_ylabel(ylabel)
    v_c = sw.critical_speed
    known = getattr(ax, "_maglevsim_v_c", None)
    if known is None:  # the first sweep on this axes: its speed axis on top
        top = ax.secondary_xaxis("top", functions=(lambda a: a * v_c, lambda v: v / v_c))
        top.set_xlabel("speed v (m/s)")
        ax._maglevsim_v_c = v_c
        ax._maglevsim_top = top
    elif known != v_c and getattr(ax, "_maglevsim_top", None) is not None:
        ax._maglevsim_top.remove()  # sweeps of different v_c: no common speed axis
        ax._maglevsim_top = None
    v = sw.case.vehicle
    _title(ax, f"{v.n_cars} car(s) x {v.n_magnets} magnet(s), {sw.case.guideway.span_type}, "
               f"{sw.coupling} (v_c = {v_c:.4g} m/s)")
    ax.title.set_fontsize("medium")
    ax.grid(True, alpha=0.3)


def _line(sw, ax, values: np.ndarray, label: str | None, scale: float = 1.0,
          **line_kwargs) -> None:
    order = np.argsort(sw.speed_ratio, kind="stable")
    x = sw.speed_ratio[order]
    y = np.asarray(values, dtype=float)[order] * scale
    (line,) = ax.plot(x, y, label=label, **{"marker": "o", "markersize": 3, **line_kwargs})
    bad = ~np.asarray(sw.steady_state, dtype=bool)[order]
    if bad.any():
        ax.plot(x[bad], y[bad], linestyle="none", marker="x", markersize=7,
                color=line.get_color(),
                label="not steady" if label is None else f"{label}, not steady")


def plot_sweep_deflection_ratio(sw, ax=None, *, label: str | None = None, **line_kwargs):
    """Dynamic amplification max |w| / y_m at every observation point against v / v_c.

    Points where the steady state was not reached are crossed. ``label`` names this sweep's
    lines (``"label, xi = x/L = 0.5"`` with several observation points); ``line_kwargs`` go
    to :meth:`matplotlib.axes.Axes.plot`.
    """
    ax = _axes(ax)
    n = len(sw.obs_xi)
    for k, xi in enumerate(sw.obs_xi):
        _line(sw, ax, sw.max_deflection_ratio[:, k], _name(label, f"xi = x/L = {xi:g}", n),
              **line_kwargs)
    _decorate(sw, ax, "max deflection / y_m (-)")
    _legend(ax)
    return ax


def plot_sweep_car_acceleration(sw, ax=None, *, units: str = "m/s^2", label: str | None = None,
                                **line_kwargs):
    """Largest car-body acceleration against v / v_c (``units``: ``"m/s^2"`` or ``"g"``)."""
    ax = _axes(ax)
    check_choice("units", units, ("m/s^2", "g"))
    scale = 1.0 if units == "m/s^2" else 1.0 / 9.81
    _line(sw, ax, sw.max_car_acceleration, _name(label, "max |a|", 2), scale, **line_kwargs)
    ptp = sw.car_acceleration_peak_to_peak.max(axis=1)
    _line(sw, ax, ptp, _name(label, "peak to peak (largest car)", 2), scale, **line_kwargs)
    _decorate(sw, ax, f"car-body acceleration ({units})")
    _legend(ax)
    return ax


def plot_sweep_magnet_acceleration(sw, ax=None, *, units: str = "m/s^2",
                                   label: str | None = None, **line_kwargs):
    """Largest magnet acceleration against v / v_c (``units``: ``"m/s^2"`` or ``"g"``)."""
    ax = _axes(ax)
    check_choice("units", units, ("m/s^2", "g"))
    scale = 1.0 if units == "m/s^2" else 1.0 / 9.81
    _line(sw, ax, sw.max_magnet_acceleration, label, scale, **line_kwargs)
    _decorate(sw, ax, f"max |magnet acceleration| ({units})")
    _legend(ax)
    return ax


def plot_sweep_comfort(sw, ax=None, *, label: str | None = None, **line_kwargs):
    """ISO 2631-1 a_w (left axis) and Sperling Wz (right axis, dashed) of every car against
    v / v_c. The right axis is made once per axes and reused by overlaid sweeps."""
    ax = _axes(ax)
    n = sw.a_w.shape[1]
    lines = []
    for i in range(n):
        before = len(ax.lines)
        _line(sw, ax, sw.a_w[:, i], _name(label, f"a_w, car {i + 1}", n), **line_kwargs)
        lines.append(ax.lines[before])
    _decorate(sw, ax, "ISO 2631-1 a_w (m/s^2)")
    right = getattr(ax, "_maglevsim_right", None)
    if right is None:
        right = ax.twinx()
        right.set_ylabel("Sperling Wz (-), dashed")
        ax._maglevsim_right = right
    order = np.argsort(sw.speed_ratio, kind="stable")
    for i in range(sw.sperling_wz.shape[1]):
        kwargs = {**line_kwargs, "linestyle": "--", "color": lines[i].get_color()}
        right.plot(sw.speed_ratio[order], sw.sperling_wz[order, i],
                   label=_name(label, f"Wz, car {i + 1}", n), **kwargs)
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", fontsize="small")
    return ax


#: the kinds of :func:`plot_sweep` (and of ``maglevsim plot`` for a sweep file)
SWEEP_KINDS = {
    "deflection_ratio": plot_sweep_deflection_ratio,
    "car_acceleration": plot_sweep_car_acceleration,
    "magnet_acceleration": plot_sweep_magnet_acceleration,
    "comfort": plot_sweep_comfort,
}


def plot_sweep(sweep_result, metric: str = "deflection_ratio", ax=None, *,
               label: str | None = None, **line_kwargs):
    """Draw ``metric`` (one of :data:`SWEEP_KINDS`) of a sweep against v / v_c.

    Parameters
    ----------
    sweep_result : maglevsim.batch.sweep.SweepResult
    metric : {"deflection_ratio", "car_acceleration", "magnet_acceleration", "comfort"}
    ax : matplotlib Axes, optional
        Draw into it (overlay); default a new figure.
    label : str, optional
        Names this sweep's lines in the legend.
    **line_kwargs
        Passed to :meth:`matplotlib.axes.Axes.plot` (``color``, ``linestyle``, ...).

    Returns
    -------
    matplotlib Axes
    """
    return SWEEP_KINDS[check_choice("metric", metric, SWEEP_KINDS)](sweep_result, ax=ax,
                                                                    label=label, **line_kwargs)
