"""Plots of one run (:class:`maglevsim.Result`). Every function takes ``ax=`` and
returns it, and never calls ``plt.show()``.

Overlays: pass the ``ax`` of an earlier plot and a ``label`` per run. ``label`` names the
run's lines (``"run A"``; ``"run A, xi = 0.5"`` when the plot draws several), further keyword
arguments go to every :meth:`matplotlib.axes.Axes.plot` call of the run (``color="C1"``,
``linestyle="--"``), the title is set only on an axes without one, and there is one legend,
redrawn with every run's entries once.
"""

from __future__ import annotations

import matplotlib.pyplot as plt

from ..errors import check_choice

__all__ = ["KINDS", "plot_result", "plot_midspan_deflection", "plot_car_acceleration",
           "plot_magnet_acceleration"]


def _axes(ax):
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    return ax


def _name(label: str | None, part: str | None, n_lines: int) -> str | None:
    """The legend entry of one line of a run: ``part`` alone, ``label`` alone when the run
    draws one line, else ``"label, part"``."""
    if label is None:
        return part
    if part is None or n_lines == 1:
        return label
    return f"{label}, {part}"


def _title(ax, text: str) -> None:
    if not ax.get_title():
        ax.set_title(text)


def _legend(ax) -> None:
    """One legend with every labelled line of ``ax``, each label once."""
    handles, labels = ax.get_legend_handles_labels()
    seen: dict[str, object] = {}
    for h, lab in zip(handles, labels, strict=True):
        seen.setdefault(lab, h)
    if seen:
        ax.legend(list(seen.values()), list(seen), loc="best", fontsize="small")


def plot_midspan_deflection(result, ax=None, *, units: str = "mm", label: str | None = None,
                            **line_kwargs):
    """Deflection of the reported unit at each observation point against time.

    Parameters
    ----------
    result : maglevsim.Result
    ax : matplotlib Axes, optional
        Draw into it (overlay); default a new figure.
    units : {"mm", "m", "y_m"}
        Display units (``y_m``: divided by the static deflection).
    label : str, optional
        Names this run's lines in the legend (module docstring).
    **line_kwargs
        Passed to :meth:`matplotlib.axes.Axes.plot`.
    """
    ax = _axes(ax)
    scale = {"mm": 1e3, "m": 1.0, "y_m": 1.0 / result.static_deflection}[
        check_choice("units", units, ("mm", "m", "y_m"))]
    ylabel = {"mm": "deflection (mm)", "m": "deflection (m)",
              "y_m": "deflection / y_m (-)"}[units]
    w = result.deflection(result.obs_xi)
    t = result.unit_time - result.unit_time[0]
    for xi, row in zip(result.obs_xi, w, strict=True):
        ax.plot(t, row * scale, label=_name(label, f"xi = {xi:g}", len(w)), **line_kwargs)
    t_leave = result.time[-1] + result.dt - result.unit_time[0]
    ax.axvline(t_leave, color="0.6", lw=0.8, ls="--", label="rear magnet leaves")
    ax.set_xlabel("time since the front magnet entered the unit (s)")
    ax.set_ylabel(ylabel)
    v = result.case.vehicle
    _title(ax, f"{v.n_cars} car(s) x {v.n_magnets} magnet(s), {result.speed:g} m/s, "
               f"{result.coupling}")
    _legend(ax)
    ax.grid(True, alpha=0.3)
    return ax


def plot_car_acceleration(result, ax=None, *, units: str = "m/s^2", label: str | None = None,
                          **line_kwargs):
    """Car-body heave acceleration of every car over the reported passage (``label``,
    ``line_kwargs``: as :func:`plot_midspan_deflection`)."""
    ax = _axes(ax)
    check_choice("units", units, ("m/s^2", "g"))
    scale = 1.0 if units == "m/s^2" else 1.0 / 9.81
    t = result.time - result.time[0]
    acc = result.car_acceleration
    for i, row in enumerate(acc):
        ax.plot(t, row * scale, label=_name(label, f"car {i + 1}", len(acc)), **line_kwargs)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"car-body acceleration ({units})")
    _legend(ax)
    ax.grid(True, alpha=0.3)
    return ax


def plot_magnet_acceleration(result, ax=None, *, units: str = "m/s^2",
                             label: str | None = None, **line_kwargs):
    """Acceleration of every magnet over the reported passage (``label``, ``line_kwargs``:
    as :func:`plot_midspan_deflection`; beyond 8 magnets only ``label`` enters the legend)."""
    ax = _axes(ax)
    check_choice("units", units, ("m/s^2", "g"))
    scale = 1.0 if units == "m/s^2" else 1.0 / 9.81
    t = result.time - result.time[0]
    acc = result.magnet_acceleration
    kwargs = {"linewidth": 0.8, **line_kwargs}
    for i, row in enumerate(acc):
        if acc.shape[0] <= 8:
            name = _name(label, f"magnet {i + 1}", acc.shape[0])
        else:
            name = label if i == 0 else None
        ax.plot(t, row * scale, label=name, **kwargs)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"magnet acceleration ({units})")
    _legend(ax)
    ax.grid(True, alpha=0.3)
    return ax


KINDS = {
    "midspan_deflection": plot_midspan_deflection,
    "car_acceleration": plot_car_acceleration,
    "magnet_acceleration": plot_magnet_acceleration,
}


def plot_result(result, kind: str, ax=None, *, label: str | None = None, **line_kwargs):
    """Dispatch to the plot called ``kind`` (one of :data:`KINDS`)."""
    return KINDS[check_choice("kind", kind, KINDS)](result, ax=ax, label=label, **line_kwargs)
