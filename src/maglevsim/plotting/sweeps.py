"""Plots of a speed sweep (:class:`maglevsim.sweep.SweepResult`) against v / v_c. Every
function takes ``ax=`` and returns it, and never calls ``plt.show()``."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..errors import check_choice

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
    top = ax.secondary_xaxis("top", functions=(lambda a: a * v_c, lambda v: v / v_c))
    top.set_xlabel("speed v (m/s)")
    v = sw.case.vehicle
    ax.set_title(f"{v.n_cars} car(s) x {v.n_magnets} magnet(s), {sw.case.guideway.span_type}, "
                 f"{sw.coupling} (v_c = {v_c:.4g} m/s)", fontsize="medium")
    ax.grid(True, alpha=0.3)


def _line(sw, ax, values: np.ndarray, label: str | None, scale: float = 1.0) -> None:
    order = np.argsort(sw.speed_ratio, kind="stable")
    x = sw.speed_ratio[order]
    y = np.asarray(values, dtype=float)[order] * scale
    (line,) = ax.plot(x, y, marker="o", ms=3, label=label)
    bad = ~np.asarray(sw.steady_state, dtype=bool)[order]
    if bad.any():
        ax.plot(x[bad], y[bad], ls="none", marker="x", ms=7, color=line.get_color(),
                label="not steady" if label is None else f"{label}, not steady")


def plot_sweep_deflection_ratio(sw, ax=None):
    """Dynamic amplification max |w| / y_m at every observation point against v / v_c.

    Points where the steady state was not reached are crossed.
    """
    ax = _axes(ax)
    for k, xi in enumerate(sw.obs_xi):
        _line(sw, ax, sw.max_deflection_ratio[:, k], f"xi = x/L = {xi:g}")
    _decorate(sw, ax, "max deflection / y_m (-)")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_sweep_car_acceleration(sw, ax=None, *, units: str = "m/s^2"):
    """Largest car-body acceleration against v / v_c (``units``: ``"m/s^2"`` or ``"g"``)."""
    ax = _axes(ax)
    check_choice("units", units, ("m/s^2", "g"))
    scale = 1.0 if units == "m/s^2" else 1.0 / 9.81
    _line(sw, ax, sw.max_car_acceleration, "max |a|", scale)
    ptp = sw.car_acceleration_peak_to_peak.max(axis=1)
    _line(sw, ax, ptp, "peak to peak (largest car)", scale)
    _decorate(sw, ax, f"car-body acceleration ({units})")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_sweep_magnet_acceleration(sw, ax=None, *, units: str = "m/s^2"):
    """Largest magnet acceleration against v / v_c (``units``: ``"m/s^2"`` or ``"g"``)."""
    ax = _axes(ax)
    check_choice("units", units, ("m/s^2", "g"))
    scale = 1.0 if units == "m/s^2" else 1.0 / 9.81
    _line(sw, ax, sw.max_magnet_acceleration, None, scale)
    _decorate(sw, ax, f"max |magnet acceleration| ({units})")
    if not np.all(sw.steady_state):
        ax.legend(loc="best", fontsize="small")
    return ax


def plot_sweep_comfort(sw, ax=None):
    """ISO 2631-1 a_w (left axis) and Sperling Wz (right axis) of every car against v / v_c."""
    ax = _axes(ax)
    for i in range(sw.a_w.shape[1]):
        _line(sw, ax, sw.a_w[:, i], f"a_w, car {i + 1}")
    _decorate(sw, ax, "ISO 2631-1 a_w (m/s^2)")
    right = ax.twinx()
    for i in range(sw.sperling_wz.shape[1]):
        order = np.argsort(sw.speed_ratio, kind="stable")
        right.plot(sw.speed_ratio[order], sw.sperling_wz[order, i], ls="--", color=f"C{i}",
                   label=f"Wz, car {i + 1}")
    right.set_ylabel("Sperling Wz (-), dashed")
    ax.legend(loc="upper left", fontsize="small")
    return ax


#: the kinds of :func:`plot_sweep` (and of ``maglevsim plot`` for a sweep file)
SWEEP_KINDS = {
    "deflection_ratio": plot_sweep_deflection_ratio,
    "car_acceleration": plot_sweep_car_acceleration,
    "magnet_acceleration": plot_sweep_magnet_acceleration,
    "comfort": plot_sweep_comfort,
}


def plot_sweep(sweep_result, metric: str = "deflection_ratio", ax=None):
    """Draw ``metric`` (one of :data:`SWEEP_KINDS`) of a sweep against v / v_c.

    Parameters
    ----------
    sweep_result : maglevsim.sweep.SweepResult
    metric : {"deflection_ratio", "car_acceleration", "magnet_acceleration", "comfort"}
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
    """
    return SWEEP_KINDS[check_choice("metric", metric, SWEEP_KINDS)](sweep_result, ax=ax)
