"""The paper's figures (Cai & Chen Figs. 3-9) from a :class:`maglevsim.paper.reproduce.Study`.

Each ``fig*`` function draws into the axes it is given (or makes them) and returns them.
Labels use mathtext; overlapping curves differ in line style and marker as well as colour;
the paper's own numbers (:data:`maglevsim.paper.numbers.ANCHORS`) are drawn as black
markers. Spectra (Figs. 8-9) are drawn as the mean square of each harmonic line (PSD x
resolution, g^2), which does not depend on the record length, over at most 10 decades.
:data:`RC` holds the settings a journal wants (TrueType fonts in PDF and PS, no Type 3).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["fig3", "fig3_readings", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "plot_psd",
           "RC", "STYLES", "DECADES"]

#: matplotlib settings of every paper figure: TrueType (Type 42) fonts embedded in PDF/PS
RC: dict = {"pdf.fonttype": 42, "ps.fonttype": 42, "font.size": 9.0, "axes.titlesize": 9.0,
            "legend.fontsize": 7.0, "savefig.bbox": "tight"}
#: line style and marker of the k-th curve of a figure (told apart without colour too)
STYLES = (("-", "o"), ("--", "s"), ("-.", "^"), (":", "D"), ((0, (5, 1, 1, 1)), "v"))
#: decades shown below the strongest line of a spectrum
DECADES = 10

_ACC = r"m/s$^2$"


def _new(n: int = 1, *, ncols: int = 1, figsize=(7, 4)):
    fig, axes = plt.subplots(n, ncols, figsize=figsize, layout="constrained", squeeze=False)
    return fig, axes.ravel()


_MARKERS = "os^Dv<>ph*X"


def _style(k: int, n_points: int) -> dict:
    ls, _ = STYLES[k % len(STYLES)]
    return {"ls": ls, "marker": _MARKERS[k % len(_MARKERS)], "ms": 3.5,
            "markevery": max(1, n_points // 12), "color": f"C{k % 10}" if k < 10 else "k",
            "lw": 1.2}


def _reading(study) -> str:
    return f"{study.preset}, Table 1 {getattr(study, 'table1', 'per-car')}"


def _anchors(ax, figure: str) -> None:
    from ..paper.numbers import ANCHORS

    first = True
    for a in ANCHORS:
        if a.figure != figure or a.x is None:
            continue
        if a.y is None:
            ax.axvline(a.x, color="k", ls=":", lw=1.0,
                       label="paper: " + a.what if first else None)
        else:
            ax.plot([a.x], [a.y], "kX", ms=8, label="the paper's values (its text)"
                    if first else None)
            ax.annotate(f"paper {a.y:g} at {a.x:g}", (a.x, a.y), xytext=(6, 4),
                        textcoords="offset points", fontsize=7)
            first = False


def fig3(study, axes=None):
    """$Y_g$ and maximum magnet and car-body accelerations against $v/v_c$ (Fig. 3).

    ``axes``: three Axes (deflection, magnet acceleration, car-body acceleration).
    """
    if axes is None:
        _, axes = _new(3, figsize=(7, 9))
    colors = {("single", 0.5): "C0", ("two-span", 0.5): "C1", ("two-span", 1.5): "C2"}
    marks = {("single", 0.5): "o", ("two-span", 0.5): "s", ("two-span", 1.5): "^"}
    styles = {"coupled": "-", "uncoupled": "--"}
    for (gw, coupling), sw in study.fig3.items():
        a = sw.speed_ratio
        kw = {"markevery": max(1, a.size // 12), "ms": 3.5, "lw": 1.2}
        fill = {"mfc": "none"} if coupling == "uncoupled" else {}
        for k, xi in enumerate(float(x) for x in sw.obs_xi):
            axes[0].plot(a, sw.max_deflection_ratio[:, k], styles[coupling],
                         color=colors[(gw, xi)], marker=marks[(gw, xi)], **kw, **fill,
                         label=rf"{gw}, $\xi$ = {xi:g}, {coupling}")
        for ax, y in ((axes[1], sw.max_magnet_acceleration), (axes[2], sw.max_car_acceleration)):
            ax.plot(a, y, styles[coupling], color=colors[(gw, 0.5)], marker=marks[(gw, 0.5)],
                    **kw, **fill, label=f"{gw}, {coupling}")
    _anchors(axes[0], "fig3")
    axes[0].set_ylabel(r"$Y_g = \max|w| / y_m$ (-)")
    axes[1].set_ylabel(r"max magnet acceleration $|\ddot y_p|$ (" + _ACC + ")")
    axes[2].set_ylabel(r"max car-body acceleration $|\ddot y_s|$ (" + _ACC + ")")
    for ax in axes:
        ax.set_xlabel(r"speed ratio $v / v_c$ (-)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", ncol=2)
    axes[0].set_title(f"Fig. 3: 1 car x 1 magnet, {_reading(study)}")
    return axes


def fig3_readings(study, axes=None):
    """The coupled single-span Y_g of every reading of the paper (:mod:`maglevsim.paper.variants`)
    against v/v_c, with the paper's peaks; below, the staggered scheme's relative difference
    from the coupled reference."""
    if axes is None:
        _, axes = _new(2, figsize=(7, 8))
    rows = [r for r in study.fig3_variants if r.ran]
    base = rows[0]
    for k, r in enumerate(rows):
        axes[0].plot(r.speed_ratio, r.coupled, label=r.name, **_style(k, r.speed_ratio.size))
    axes[0].plot(base.speed_ratio, base.uncoupled, color="k", lw=1.0, ls=":",
                 label="uncoupled (baseline)")
    _anchors(axes[0], "fig3")
    axes[0].set_ylabel(r"coupled $Y_g = \max|w(L/2)| / y_m$ (-)")
    axes[0].set_title("Fig. 3, single span, 1 car x 1 magnet: every reading of the paper")
    stag = next((r for r in rows if r.name.startswith("staggered")), None)
    if stag is not None:
        err = np.abs(stag.coupled - base.coupled) / base.coupled
        axes[1].semilogy(stag.speed_ratio, np.maximum(err, 1e-16), "o-", ms=3,
                         label="|staggered - coupled| / coupled")
        axes[1].set_ylabel(r"relative difference of $Y_g$ (-)")
    for ax in axes:
        ax.set_xlabel(r"speed ratio $v / v_c$ (-)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="x-small", ncol=2)
    return axes


def _deflections(results: dict, label: str, ax):
    from ..paper.reproduce import deflection_history

    for k, (key, res) in enumerate(results.items()):
        t, w = deflection_history(res)
        ax.plot(t, 1e3 * w, label=f"{key} {label}", **_style(k, t.size))
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("time since the front magnet entered the span (s)")
    ax.set_ylabel(r"midspan deflection $w(L/2)$ (mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def fig4(study, ax=None):
    """Midspan deflection history, 1 car with 1, 2, 4, 8 magnets (Fig. 4), to the end of the
    free vibration."""
    if ax is None:
        _, (ax,) = _new()
    _deflections(study.fig4, "magnet(s)", ax)
    ax.set_title(f"Fig. 4: 1 car, {study.settings.speed:g} m/s, coupled, {_reading(study)}")
    return ax


def fig5(study, ax=None):
    """Maximum midspan deflection against speed for 1, 2, 4, 8 magnets (Fig. 5)."""
    if ax is None:
        _, (ax,) = _new()
    for k, (n, sw) in enumerate(study.fig5.items()):
        ax.plot(sw.speed, 1e3 * sw.max_deflection[:, 0], label=f"{n} magnet(s)",
                **_style(k, sw.speed.size))
    _anchors(ax, "fig5")
    ax.set_xlabel(r"speed $v$ (m/s)")
    ax.set_ylabel(r"max midspan deflection $\max|w(L/2)|$ (mm)")
    ax.set_title(f"Fig. 5: 1 car, coupled, {_reading(study)}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def fig6(study, ax=None):
    """Midspan deflection history for 1..4 cars x 8 magnets (Fig. 6), to the end of the free
    vibration."""
    if ax is None:
        _, (ax,) = _new()
    _deflections(study.fig6, "car(s)", ax)
    ax.set_title(f"Fig. 6: 8 magnets per car, {study.settings.speed:g} m/s, {_reading(study)}")
    return ax


def fig7(study, axes=None):
    """Acceleration of the first car body for 1..4 cars x 8 magnets (Fig. 7), one panel per
    train (small multiples on a shared scale), the last steady period shaded."""
    n = len(study.fig6)
    if axes is None:
        _, axes = _new(n, figsize=(7, 1.6 * n + 0.6))
    for k, (m, res) in enumerate(study.fig6.items()):
        ax = axes[k]
        t = res.time - res.time[0]
        ax.plot(t, res.car_acceleration[0], **{**_style(k, t.size), "marker": None})
        last = res.last_period
        ax.axvspan(t[last][0], t[last][-1], color="0.9", zorder=0,
                   label="last steady period (peak to peak "
                   f"{res.car_acceleration_peak_to_peak[0]:.3g} " + _ACC + ")")
        ax.set_ylabel(r"$\ddot y_{s1}$ (" + _ACC + ")")
        ax.set_title(f"{m} car(s)", loc="left", fontsize="small")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", loc="upper right")
        if k > 0:
            ax.sharey(axes[0])
    axes[-1].set_xlabel("time (s)")
    axes[0].figure.suptitle(f"Fig. 7: car 1 body acceleration, 8 magnets per car, "
                            f"{study.settings.speed:g} m/s, {_reading(study)}", fontsize=9)
    return axes


def plot_psd(spectra: dict, label: str, ax=None, *, criterion=None, fmax: float = 20.0,
             notes: dict | None = None, offset: float = 0.0):
    """Spectra as the mean square of each line (PSD x resolution, g^2), at most
    :data:`DECADES` decades below the strongest line.

    A periodic steady state has a line spectrum; a line's PSD level grows with the record
    length, its mean square does not. ``notes`` (same keys as ``spectra``) adds text to each
    legend entry. ``criterion`` (a PSD limit, g^2/Hz) is drawn times the resolution of the
    first spectrum (the limit of one line at that resolution). ``offset`` (Hz) draws the k-th
    of n series ``(k - (n - 1) / 2) offset`` to the side, so that coinciding lines stay
    apart (the legend says so).
    """
    notes = notes or {}
    if ax is None:
        _, (ax,) = _new()
    power = {k: (sp.psd[0] if sp.psd.ndim > 1 else sp.psd) * sp.resolution
             for k, sp in spectra.items()}
    top = max((float(np.max(p)) for p in power.values()), default=1.0)
    floor = top * 10.0 ** -DECADES
    n = max(len(spectra), 1)
    for i, (key, sp) in enumerate(spectra.items()):
        p = power[key]
        keep = (sp.freq > 0) & (sp.freq <= fmax) & (p > floor)
        ls, mk = STYLES[i % len(STYLES)]
        shift = (i - (n - 1) / 2) * offset
        f = sp.freq[keep] + shift
        ax.vlines(f, floor, p[keep], color=f"C{i}", lw=0.8, linestyles=ls)
        ax.plot(f, p[keep], mk, ms=4, color=f"C{i}", mfc="none" if i % 2 else f"C{i}",
                label=f"{key:g} {label} (lines at multiples of v/L; "
                f"$\\Delta f$ = {sp.resolution:.3g} Hz)"
                + (f"; {notes[key]}" if key in notes else "")
                + (f"; drawn {shift:+.2g} Hz aside" if offset else ""))
    ax.set_yscale("log")
    ax.set_ylim(floor, 10 * top)
    if criterion is not None and spectra:
        df = next(iter(spectra.values())).resolution
        ax.semilogy(criterion.freq, criterion.limit * df, "k--", lw=1.5,
                    label=f"{criterion.name} x $\\Delta f$")
    ax.set_xlabel(r"frequency $f$ (Hz)")
    ax.set_ylabel(r"mean square of each line, PSD $\times\,\Delta f$ ($g^2$)")
    ax.set_xlim(0, fmax)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small")
    return ax


def _iso_notes(results: dict) -> dict:
    """ISO 2631-1 a_w and comfort band of car 1 for each result (legend text)."""
    out = {}
    for key, res in results.items():
        c = res.comfort(duration=0.0, criteria=())[0]
        out[key] = f"ISO 2631-1 $a_w$ = {c['a_w']:.3g} " + _ACC
    return out


def fig8(study, ax=None, *, criterion=None):
    """Line spectrum of car-1 body acceleration, 1..4 cars at the study speed (Fig. 8)."""
    ax = plot_psd(study.psd_cars, "car(s)", ax, criterion=criterion,
                  notes=_iso_notes(study.fig6), offset=0.08)
    ax.set_title(f"Fig. 8: {study.settings.speed:g} m/s, 8 magnets per car, {_reading(study)}")
    return ax


def fig9(study, ax=None, *, criterion=None):
    """Line spectrum of car-1 body acceleration, 2 cars at several speeds (Fig. 9)."""
    ax = plot_psd(study.psd_speeds, "m/s", ax, criterion=criterion,
                  notes=_iso_notes(study.fig9))
    ax.set_title(f"Fig. 9: 2 cars x 8 magnets, {_reading(study)}")
    return ax
