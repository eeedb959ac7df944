"""The paper's figures (Cai & Chen Figs. 3-9) from a :class:`maglevsim.reproduce.Study`.

Each ``fig*`` function draws into the axes it is given (or makes them) and returns them.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "plot_psd"]


def _new(n: int = 1, *, ncols: int = 1, figsize=(7, 4)):
    fig, axes = plt.subplots(n, ncols, figsize=figsize, layout="constrained", squeeze=False)
    return fig, axes.ravel()


def fig3(study, axes=None):
    """Y_g and maximum magnet and car-body accelerations against v/v_c (Fig. 3).

    ``axes``: three Axes (deflection, magnet acceleration, car-body acceleration).
    """
    if axes is None:
        _, axes = _new(3, figsize=(7, 9))
    styles = {"coupled": "-", "uncoupled": "--"}
    colors = {("single", 0.5): "C0", ("two-span", 0.5): "C1", ("two-span", 1.5): "C2"}
    for (gw, coupling), sw in study.fig3.items():
        a = sw.speed_ratio
        for k, xi in enumerate(float(x) for x in sw.obs_xi):
            axes[0].plot(a, sw.max_deflection_ratio[:, k], styles[coupling],
                         color=colors[(gw, xi)], label=f"{gw}, xi = {xi:g}, {coupling}")
        axes[1].plot(a, sw.max_magnet_acceleration, styles[coupling], color=colors[(gw, 0.5)],
                     label=f"{gw}, {coupling}")
        axes[2].plot(a, sw.max_car_acceleration, styles[coupling], color=colors[(gw, 0.5)],
                     label=f"{gw}, {coupling}")
    axes[0].set_ylabel("Y_g = max |w| / y_m (-)")
    axes[1].set_ylabel("max magnet acceleration (m/s^2)")
    axes[2].set_ylabel("max car-body acceleration (m/s^2)")
    for ax in axes:
        ax.set_xlabel("speed ratio v / v_c (-)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", ncol=2)
    axes[0].set_title(f"Fig. 3: 1 car x 1 magnet, {study.preset}")
    return axes


def _histories(results: dict, label: str, ax, quantity: str):
    for key, res in results.items():
        if quantity == "deflection":
            t = res.unit_time - res.unit_time[0]
            ax.plot(t, 1e3 * res.deflection(0.5)[0], label=f"{key} {label}")
        else:
            t = res.time - res.time[0]
            ax.plot(t, res.car_acceleration[0], label=f"{key} {label}")
    ax.set_xlabel("time since the front magnet entered the unit (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def fig4(study, ax=None):
    """Midspan deflection history, 1 car with 1, 2, 4, 8 magnets (Fig. 4)."""
    if ax is None:
        _, (ax,) = _new()
    _histories(study.fig4, "magnet(s)", ax, "deflection")
    ax.set_ylabel("midspan deflection (mm)")
    ax.set_title(f"Fig. 4: 1 car, {study.settings.speed:g} m/s, coupled, {study.preset}")
    return ax


def fig5(study, ax=None):
    """Maximum midspan deflection against speed for 1, 2, 4, 8 magnets (Fig. 5)."""
    if ax is None:
        _, (ax,) = _new()
    for n, sw in study.fig5.items():
        ax.plot(sw.speed, 1e3 * sw.max_deflection[:, 0], marker=".", label=f"{n} magnet(s)")
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("max midspan deflection (mm)")
    ax.set_title(f"Fig. 5: 1 car, coupled, {study.preset}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def fig6(study, ax=None):
    """Midspan deflection history for 1..4 cars x 8 magnets (Fig. 6)."""
    if ax is None:
        _, (ax,) = _new()
    _histories(study.fig6, "car(s)", ax, "deflection")
    ax.set_ylabel("midspan deflection (mm)")
    ax.set_title(f"Fig. 6: 8 magnets per car, {study.settings.speed:g} m/s, {study.preset}")
    return ax


def fig7(study, ax=None):
    """Acceleration of the first car body for 1..4 cars x 8 magnets (Fig. 7)."""
    if ax is None:
        _, (ax,) = _new()
    _histories(study.fig6, "car(s)", ax, "acceleration")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("car 1 body acceleration (m/s^2)")
    ax.set_title(f"Fig. 7: 8 magnets per car, {study.settings.speed:g} m/s, {study.preset}")
    return ax


def plot_psd(spectra: dict, label: str, ax=None, *, criterion=None, fmax: float = 20.0,
             notes: dict | None = None):
    """PSDs (one-sided, g^2/Hz) with their resolution in the legend and a criterion curve.

    ``notes`` (same keys as ``spectra``) adds text to each legend entry, for example the
    ISO 2631-1 a_w and comfort band when no PSD criterion is available.
    """
    notes = notes or {}
    if ax is None:
        _, (ax,) = _new()
    # a periodic steady state has a line spectrum: draw the lines (bins above 1e-12 of the
    # largest; the rest is round-off) as stems, with the resolution in the legend
    top = max(float(np.max(sp.psd)) for sp in spectra.values()) if spectra else 1.0
    for i, (key, sp) in enumerate(spectra.items()):
        keep = (sp.freq > 0) & (sp.freq <= fmax) & (sp.psd > 1e-12 * top)
        color = f"C{i}"
        ax.vlines(sp.freq[keep], 1e-12 * top, sp.psd[keep], color=color, lw=0.8)
        ax.plot(sp.freq[keep], sp.psd[keep], "o", ms=4, color=color,
                label=f"{key:g} {label} (df = {sp.resolution:.3g} Hz)"
                + (f"; {notes[key]}" if key in notes else ""))
    ax.set_yscale("log")
    ax.set_ylim(1e-12 * top, 10 * top)
    if criterion is not None:
        ax.semilogy(criterion.freq, criterion.limit, "k--", lw=1.5,
                    label=f"{criterion.name} ({criterion.units})")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD of car-body acceleration (g^2/Hz)")
    ax.set_xlim(0, fmax)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small")
    return ax


def _iso_notes(results: dict) -> dict:
    """ISO 2631-1 a_w and comfort band of car 1 for each result (legend text)."""
    out = {}
    for key, res in results.items():
        c = res.comfort(duration=0.0, criteria=())[0]
        out[key] = f"ISO 2631-1 a_w = {c['a_w']:.3g} m/s^2, {c['iso_band']}"
    return out


def fig8(study, ax=None, *, criterion=None):
    """PSD of car-1 body acceleration, 1..4 cars at the study speed (Fig. 8)."""
    ax = plot_psd(study.psd_cars, "car(s)", ax, criterion=criterion,
                  notes=_iso_notes(study.fig6))
    ax.set_title(f"Fig. 8: {study.settings.speed:g} m/s, {study.preset}")
    return ax


def fig9(study, ax=None, *, criterion=None):
    """PSD of car-1 body acceleration, 2 cars at several speeds (Fig. 9)."""
    ax = plot_psd(study.psd_speeds, "m/s", ax, criterion=criterion,
                  notes=_iso_notes(study.fig9))
    ax.set_title(f"Fig. 9: 2 cars x 8 magnets, {study.preset}")
    return ax


