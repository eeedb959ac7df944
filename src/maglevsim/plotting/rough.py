"""Plots of a rough-guideway run (:class:`maglevsim.runs.rough.RoughResult`).

* ``"profile"``: r(x), mm, over the run;
* ``"profile_psd"``: the profile's periodogram (Welch) against the target spectrum
  S(Omega) in the band;
* ``"acceleration_psd"``: each car body's acceleration PSD (Welch, after settling), the
  frequency-domain estimate ``|H|^2 S_t`` of :mod:`maglevsim.model.roughness.frequency` when the
  profile came from a spectrum (rigid-guideway reference), the ISO 2631-1 comfort band and
  EN 12299 N_MV of each car in the legend, and a PSD criterion file (``criterion=``) if given;
* ``"history"``: the car bodies' accelerations over time, the settling length shaded.

Every function takes ``ax=`` and returns it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["ROUGH_KINDS", "plot", "plot_profile", "plot_profile_psd",
           "plot_acceleration_psd", "plot_history"]

#: the segment of the Welch estimates, s of record (resolution 0.1 Hz; judgement: below the
#: 0.5 Hz lower end of the comfort band with 5 bins to spare)
SEGMENT_SECONDS = 10.0


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4))
    return ax


def _welch(x: np.ndarray, fs: float, seconds: float):
    from scipy import signal

    nper = int(min(x.shape[-1], max(16, round(seconds * fs))))
    return signal.welch(x, fs=fs, nperseg=nper, window="hann", axis=-1)


def plot_profile(res, ax=None, **kw: Any):
    """The profile r(x), mm."""
    ax = _axes(ax)
    ax.plot(res.profile_x, 1e3 * res.profile_r, lw=0.6, **kw)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("r (mm)")
    ax.set_title(f"irregularity profile: {res.spectrum or 'measured'}, seed {res.seed}")
    return ax


def plot_profile_psd(res, ax=None, **kw: Any):
    """The profile's Welch PSD (segments of 1/4 of its length) against the target S(Omega)."""
    ax = _axes(ax)
    fs_x = 1.0 / res.dx  # samples per m
    n, s = _welch(res.profile_r, fs_x, res.profile_x.size * res.dx / 4.0)
    omega = 2 * np.pi * n[1:]
    ax.loglog(omega, s[1:] / (2 * np.pi), lw=0.8, label="profile (Welch)", **kw)
    if res.spectrum not in ("", "harmonic", "given") and np.all(np.isfinite(res.band)):
        from ..model.roughness import get_spectrum, list_spectra

        if res.spectrum in list_spectra():
            spec = get_spectrum(res.spectrum)
            w = np.geomspace(2 * np.pi / res.band[1], 2 * np.pi / res.band[0], 200)
            scale = float(res.case.irregularity.scale) if res.case.irregularity else 1.0
            ax.loglog(w, scale**2 * spec.psd(w), "k--", lw=1.2, label=f"target {res.spectrum}")
    ax.set_xlabel("wavenumber Omega (rad/m)")
    ax.set_ylabel("S(Omega) (m^2/(rad/m))")
    ax.set_title("profile PSD against the target")
    ax.legend()
    return ax


def plot_acceleration_psd(res, ax=None, *, criterion=None, **kw: Any):
    """Car-body acceleration PSDs after settling, with the frequency-domain estimate."""
    ax = _axes(ax)
    m = res.settled
    fs = res.sample_rate
    f, s = _welch(res.car_acceleration[:, m], fs, SEGMENT_SECONDS)
    st = res.statistics
    for i in range(s.shape[0]):
        ax.loglog(f[1:], s[i, 1:], lw=0.8, label=(
            f"car {i + 1}: a_w {st['a_w'][i]:.3g} m/s^2 ({st['iso_band'][i]}), "
            f"N_MV {st['n_mv'][i]:.2f} ({st['en_band'][i]})"), **kw)
    if (res.spectrum not in ("", "harmonic", "given") and np.all(np.isfinite(res.band))
            and res.rigid_guideway):
        from ..model.roughness import get_spectrum, list_spectra
        from ..runs.frequency import carbody_acceleration_psd

        if res.spectrum in list_spectra():
            scale = float(res.case.irregularity.scale) if res.case.irregularity else 1.0
            ff = np.geomspace(max(f[1], 0.1), fs / 2, 400)
            ref = carbody_acceleration_psd(res.case.vehicle, get_spectrum(res.spectrum),
                                           res.speed, ff, band=tuple(res.band))
            for i in range(ref.shape[0]):
                ax.loglog(ff, scale**2 * ref[i], "k--", lw=1.0,
                          label="|H|^2 S_t (rigid guideway)" if i == 0 else None)
    if criterion is not None:
        from ..comfort import GRAVITY, load_criterion

        c = load_criterion(criterion)
        if c.kind == "psd":
            fac = GRAVITY**2 if c.units == "g^2/Hz" else 1.0
            ax.loglog(c.freq, np.asarray(c.limit) * fac, "r-", lw=1.5, label=c.name)
    ax.axvspan(0.5, 80.0, color="0.92", zorder=0, label="ISO 2631-1 comfort range 0.5-80 Hz")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD ((m/s^2)^2/Hz)")
    ax.set_title(f"car-body acceleration at {res.speed:g} m/s (Welch, "
                 f"{1 / SEGMENT_SECONDS:g} Hz resolution)")
    ax.legend(fontsize=7)
    return ax


def plot_history(res, ax=None, **kw: Any):
    """Car-body accelerations over time; the settling time shaded."""
    ax = _axes(ax)
    for i, a in enumerate(res.car_acceleration):
        ax.plot(res.time, a, lw=0.5, label=f"car {i + 1}", **kw)
    ax.axvspan(0.0, res.settle / res.speed, color="0.9", zorder=0,
               label="settling (left out of the statistics)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("car-body acceleration (m/s^2)")
    ax.set_title("car-body acceleration")
    ax.legend(fontsize=7)
    return ax


ROUGH_KINDS = {"profile": plot_profile, "profile_psd": plot_profile_psd,
               "acceleration_psd": plot_acceleration_psd, "history": plot_history}


def plot(res, kind: str = "acceleration_psd", ax=None, **kw: Any):
    """Draw ``kind`` (:data:`ROUGH_KINDS`) of ``res``."""
    from ..errors import check_choice

    kind = check_choice("kind", kind, tuple(ROUGH_KINDS))
    return ROUGH_KINDS[kind](res, ax=ax, **kw)
