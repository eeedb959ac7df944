"""Plots of the EMS stability analysis (:mod:`maglevsim.stability.ems`): eigenvalues in the
complex plane and a root locus over a controller gain. Every function takes ``ax=`` and
returns it, and never calls ``plt.show()``.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["plot_eigenvalues", "plot_root_locus", "stability_figure", "plot_stability_map"]


def _axes(ax):
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4.5), layout="constrained")
    return ax


def plot_eigenvalues(stability, ax=None, label: str | None = None, **kwargs):
    """The eigenvalues (Re in 1/s, Im / 2 pi in Hz) with the imaginary axis marked; the
    dominant one circled. ``stability``: a :class:`maglevsim.stability.ems.Stability`."""
    ax = _axes(ax)
    lam = np.asarray(stability.eigenvalues)
    ax.plot(lam.real, lam.imag / (2 * np.pi), linestyle="none",
            **{"marker": "x", "label": label or "eigenvalues", **kwargs})
    top = lam[0]
    ax.plot([top.real], [abs(top.imag) / (2 * np.pi)], linestyle="none", marker="o",
            markersize=10, markerfacecolor="none", color="C3",
            label=f"dominant: {stability.verdict}, margin {stability.margin:.3g} 1/s")
    ax.axvline(0.0, color="k", linewidth=0.8)
    ax.set_xlabel("Re(lambda) (1/s)")
    ax.set_ylabel("Im(lambda) / 2 pi (Hz)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def plot_root_locus(gains: Sequence[float], eigenvalues: np.ndarray, gain: str, ax=None,
                    units: str = "", xlim: tuple[float, float] | None = None):
    """The root locus: the eigenvalues of every gain value, coloured by the gain.

    ``eigenvalues``: (n_gains, n_states) complex (:func:`maglevsim.stability.ems.root_locus`).
    """
    ax = _axes(ax)
    g = np.repeat(np.asarray(gains, dtype=float), eigenvalues.shape[1])
    lam = np.asarray(eigenvalues).ravel()
    sc = ax.scatter(lam.real, lam.imag / (2 * np.pi), c=g, s=8, cmap="viridis")
    ax.figure.colorbar(sc, ax=ax, label=f"{gain} ({units})" if units else gain)
    ax.axvline(0.0, color="k", linewidth=0.8)
    ax.set_xlabel("Re(lambda) (1/s)")
    ax.set_ylabel("Im(lambda) / 2 pi (Hz)")
    if xlim is not None:
        ax.set_xlim(*xlim)
    ax.set_title(f"root locus over {gain}", fontsize="medium")
    ax.grid(True, alpha=0.3)
    return ax


def _zoom(ax, lam: np.ndarray, left: float, right: float) -> None:
    """x from ``left`` to ``right`` (1/s), y to the eigenvalues inside it (Hz)."""
    ax.set_xlim(left, right)
    inside = lam[(lam.real >= left) & (lam.real <= right)]
    top = float(np.abs(inside.imag).max(initial=0.0)) / (2 * np.pi)
    ax.set_ylim(-1.1 * top - 1.0, 1.1 * top + 1.0)


def stability_figure(stability, gains: Sequence[float], locus: np.ndarray, gain: str,
                     units: str = "", title: str = ""):
    """Two panels: the eigenvalues near the imaginary axis and the root locus; returns the
    first axes (its ``figure`` holds both)."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained")
    plot_eigenvalues(stability, ax=a)
    lam = np.asarray(stability.eigenvalues)
    # zoom on the slow part of the spectrum: the real parts within 20x the dominant one's
    # distance from the axis (or the 10 rightmost), the fast electrical poles off the plot
    span = max(20 * abs(lam[0].real), float(np.sort(np.abs(lam.real))[:10].max()), 1.0)
    _zoom(a, lam, -span, max(span * 0.1, 1.1 * lam[0].real))
    loc = np.asarray(locus).ravel()
    plot_root_locus(gains, locus, gain, ax=b, units=units)
    _zoom(b, loc, -span, max(span * 0.1, 1.1 * float(loc.real.max())))
    if title:
        fig.suptitle(title, fontsize="medium")
    return a


def plot_stability_map(smap: dict, ax=None):
    """A gain x speed stability map (:func:`maglevsim.stability_map.gain_speed_map`): the
    spectral radius of the unit-to-unit map in colour (log scale), the boundary rho = 1 as
    a contour, unstable points marked with x."""
    from matplotlib.colors import LogNorm

    ax = _axes(ax)
    g, v = smap["values"], smap["speeds"]
    rho = np.asarray(smap["spectral_radius"], dtype=float)
    shown = np.where(np.isfinite(rho), rho, np.nan)
    finite = shown[np.isfinite(shown) & (shown > 0)]
    lo = float(finite.min()) if finite.size else 1e-3
    hi = float(max(finite.max(), 1.01)) if finite.size else 10.0
    mesh = ax.pcolormesh(v, g, shown, shading="nearest", cmap="RdYlGn_r",
                         norm=LogNorm(vmin=min(lo, 0.99), vmax=hi))
    ax.figure.colorbar(mesh, ax=ax, label="spectral radius rho (-; < 1 stable)")
    if len(g) > 1 and len(v) > 1 and np.nanmin(shown) < 1 < np.nanmax(np.where(
            np.isfinite(rho), rho, 1e300)):
        ax.contour(v, g, np.where(np.isfinite(rho), rho, 1e3), levels=[1.0], colors="k",
                   linewidths=1.2)
    bad = ~(rho < 1.0)
    vv, gg = np.meshgrid(v, g)
    ax.plot(vv[bad], gg[bad], ls="none", marker="x", color="k", label="unstable")
    ax.set_xlabel("speed v (m/s)")
    ax.set_ylabel(smap["gain"])
    ax.set_title("stability of the periodic steady state", fontsize="medium")
    if bad.any():
        ax.legend(fontsize="small")
    return ax
