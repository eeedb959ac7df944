"""Spectra of accelerations: the one-sided PSD with its resolution, third-octave band mean squares.

numpy and scipy only; accelerations in m/s^2 (or g), time the last axis. With a smooth guideway
the steady-state response is periodic (lines at multiples of v/L): a PSD *level* then depends
on the record length, band mean squares do not. Report both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal as _sig

from ..errors import ParameterError, check_choice, check_int, check_positive
from ..model.vehicle import GRAVITY

_PSD_UNITS = {"g^2/Hz": 1.0, "(m/s^2)^2/Hz": GRAVITY**-2}      # factor to g^2/Hz
_RMS_UNITS = {"m/s^2": 1.0, "g": GRAVITY}                      # factor to m/s^2

# --------------------------------------------------------------------------- spectra
@dataclass(frozen=True, eq=False)
class Spectrum:
    """A one-sided PSD: ``freq`` (n_freq,) Hz from 0 to fs/2; ``psd`` (..., n_freq) in
    ``units`` (``"g^2/Hz"`` or ``"(m/s^2)^2/Hz"``; its integral over frequency is the mean
    square); ``resolution`` = fs / ``segment_length`` (bin width, Hz; segment in samples)."""

    freq: np.ndarray
    psd: np.ndarray
    resolution: float
    units: str
    segment_length: int

    def to(self, units: str) -> Spectrum:
        """The same spectrum in ``units`` (``"g^2/Hz"`` / ``"g"`` or ``"(m/s^2)^2/Hz"``)."""
        units = {"g": "g^2/Hz", "m/s^2": "(m/s^2)^2/Hz"}.get(units, units)
        units = check_choice("units", units, _PSD_UNITS)
        factor = _PSD_UNITS[self.units] / _PSD_UNITS[units]
        return Spectrum(self.freq, self.psd * factor, self.resolution, units,
                        self.segment_length)


def _as_signal(name: str, x) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, type(x).__name__, "an array of numbers") from None
    if a.ndim == 0 or a.shape[-1] < 8:
        raise ParameterError(f"{name}.shape", a.shape, "at least 8 samples along the last axis")
    if not np.all(np.isfinite(a)):
        raise ParameterError(name, "an array with non-finite values", "finite values only")
    return a


def psd(signal, fs, *, segment_length=None, window="hann", method="welch", units="g"):
    """One-sided PSD of an acceleration signal.

    Parameters
    ----------
    signal : array_like, (..., n_time)
        Acceleration, m/s^2 (time last); each segment's mean is removed.
    fs : float
        Sampling frequency, Hz.
    segment_length : int, optional
        Welch segment length in samples, 8 <= segment_length <= n_time (50 % overlap).
        Default: the whole record (one segment, finest resolution fs / n_time: right for the
        periodic response of a smooth guideway; use shorter segments for random signals).
    window : str
        Any scipy window name (default Hann).
    method : {"welch", "periodogram"}
        ``scipy.signal.welch`` or ``scipy.signal.periodogram`` (whole record).
    units : {"g", "m/s^2"}
        Result in g^2/Hz (g = 9.81 m/s^2) or (m/s^2)^2/Hz.

    Returns
    -------
    Spectrum
        ``resolution = fs / segment_length``. PSD *levels* of a line spectrum scale with the
        record length; compare runs with :func:`band_mean_squares`.

    >>> t = np.arange(800) / 100.0
    >>> s = psd(0.1 * np.sin(2 * np.pi * 5.0 * t), 100.0, units="m/s^2")
    >>> float(s.freq[np.argmax(s.psd)]), s.resolution, s.units
    (5.0, 0.125, '(m/s^2)^2/Hz')
    >>> round(float(np.sum(s.psd) * s.resolution), 6)   # mean square A^2 / 2
    0.005
    """
    x = _as_signal("signal", signal)
    fs = check_positive("fs", fs)
    method = check_choice("method", method, ("welch", "periodogram"))
    units = check_choice("units", units, ("g", "m/s^2"))
    n = x.shape[-1]
    if method == "periodogram" and segment_length not in (None, n):
        raise ParameterError("segment_length", segment_length, f"None or {n} (periodogram)")
    nper = n if segment_length is None else check_int("segment_length", segment_length, 8, n)
    try:
        if method == "periodogram":
            freq, p = _sig.periodogram(x, fs=fs, window=window, detrend="constant", axis=-1)
        else:
            freq, p = _sig.welch(x, fs=fs, window=window, nperseg=nper, detrend="constant",
                                 axis=-1)
    except ValueError as exc:
        raise ParameterError("window", window, f"a scipy window name ({exc})") from None
    if units == "g":
        return Spectrum(freq, p / GRAVITY**2, fs / nper, "g^2/Hz", nper)
    return Spectrum(freq, p, fs / nper, "(m/s^2)^2/Hz", nper)


@dataclass(frozen=True, eq=False)
class Bands:
    """Frequency bands: nominal and exact centres, lower and upper edges (all Hz)."""

    nominal: np.ndarray
    centre: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


_R10 = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)


def third_octave_bands(fmin, fmax) -> Bands:
    """One-third-octave bands (IEC 61260-1, base 10) with nominal centres in [fmin, fmax].

    Exact centres 10^(n/10) Hz (1 kHz reference), edges centre * 10^(-+1/20); nominal centres
    are the R10 preferred numbers (..., 0.5, 0.63, 0.8, 1, 1.25, ...).

    >>> b = third_octave_bands(1.0, 2.0)
    >>> b.nominal.tolist()
    [1.0, 1.25, 1.6, 2.0]
    >>> round(float(b.lower[0]), 4), round(float(b.upper[0]), 4)
    (0.8913, 1.122)
    """
    fmin, fmax = check_positive("fmin", fmin), check_positive("fmax", fmax)
    if fmax < fmin:
        raise ParameterError("fmax", fmax, f"a frequency >= fmin = {fmin:g} Hz")
    ns = np.arange(math.floor(10 * math.log10(fmin)) - 1, math.ceil(10 * math.log10(fmax)) + 2)
    nominal = np.array([_R10[n % 10] * 10.0 ** (n // 10) for n in ns])
    keep = (nominal >= fmin * (1 - 1e-9)) & (nominal <= fmax * (1 + 1e-9))
    centre = 10.0 ** (ns[keep] / 10.0)
    return Bands(nominal[keep], centre, centre * 10**-0.05, centre * 10**0.05)


def _cumulative(spectrum: Spectrum, x):
    # mean square below the frequencies x, each bin's power spread evenly over its width
    f, df = spectrum.freq, spectrum.resolution
    xp = np.concatenate(([max(f[0] - df / 2, 0.0)], f[:-1] + df / 2, [f[-1] + df / 2]))
    power = np.cumsum(spectrum.psd * df, axis=-1)
    fp = np.concatenate((np.zeros(power.shape[:-1] + (1,)), power), axis=-1)
    x = np.clip(x, xp[0], xp[-1])
    i = np.clip(np.searchsorted(xp, x, side="right") - 1, 0, len(xp) - 2)
    t = (x - xp[i]) / (xp[i + 1] - xp[i])
    return fp[..., i] * (1.0 - t) + fp[..., i + 1] * t


def band_mean_squares(spectrum: Spectrum, bands):
    """Mean square of the signal in each band: the PSD integrated over the band.

    A bin's power is spread evenly over its width and split between bands by overlap, so a
    spectral line's power (Hann: spread over 3-4 bins) is counted in full whatever the
    resolution, as long as the line lies inside the band. With a smooth guideway the
    response is periodic (lines at multiples of v/L): PSD levels then depend on the record
    length, band mean squares do not.

    Parameters
    ----------
    spectrum : Spectrum
    bands : Bands or array_like (n_bands, 2) of edges (lower, upper), Hz

    Returns
    -------
    centres : ndarray, (n_bands,)
        Nominal centres (Bands) or geometric mean of the edges, Hz.
    mean_square : ndarray, (..., n_bands)
        In g^2 (or (m/s^2)^2, following ``spectrum.units``).

    >>> t = np.arange(4000) / 100.0
    >>> s = psd(np.sin(2 * np.pi * 4.0 * t), 100.0, units="m/s^2", segment_length=500)
    >>> c, ms = band_mean_squares(s, third_octave_bands(3.15, 5.0))
    >>> c.tolist(), np.round(ms, 4).tolist()
    ([3.15, 4.0, 5.0], [0.0, 0.5, 0.0])
    """
    if isinstance(bands, Bands):
        lo, hi, centres = bands.lower, bands.upper, bands.nominal
    else:
        edges = np.asarray(bands, dtype=float)
        if edges.ndim != 2 or edges.shape[1] != 2 or not np.all(edges[:, 1] > edges[:, 0]) \
                or np.any(edges < 0):
            raise ParameterError("bands", edges.shape, "Bands or (n, 2) edges, 0 <= lo < up")
        lo, hi = edges[:, 0], edges[:, 1]
        centres = np.sqrt(lo * hi)
    return centres, _cumulative(spectrum, hi) - _cumulative(spectrum, lo)


