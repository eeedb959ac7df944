"""Ride comfort: acceleration PSD, ISO 2631-1 Wk weighting, Sperling's Wz, criteria tables.

Stands alone (numpy and scipy only). Accelerations come in m/s^2, time is the last axis.

What is shipped
---------------
* ``psd`` (one-sided, resolution stated), third-octave band mean squares.
* ISO 2631-1:1997 frequency weighting Wk (analogue, Annex A, and a digital version), the
  weighted r.m.s. a_w and the comfort labels of its Annex C.
* Sperling's ride index Wz (vertical), one documented spectral variant (:func:`sperling_wz`).
* Criteria as data files in ``maglevsim/data/criteria/`` (CSV with ``# key: value`` header
  lines, every file citing its source). Shipped: ``iso2631-comfort`` (kind ``"rms"``, the
  a_w bands of ISO 2631-1:1997 Annex C.2.3). **Not shipped: the UTACV (Urban Tracked Air
  Cushion Vehicle) PSD ride-comfort curve** that the founding paper plots in its Figs. 8-9: no
  public source giving its breakpoints could be found, and its values are not invented here.
  ``load_criterion("utacv")`` raises a :class:`~maglevsim.errors.ParameterError` saying so. Any
  PSD criterion with a citable source can be loaded from a file with ``load_criterion(path)``.

With a smooth guideway the steady-state response is periodic (lines at multiples of v/L): a
PSD *level* then depends on the record length, band mean squares do not. Report both.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal as _sig

from .errors import ParameterError, check_choice, check_int, check_positive
from .model.vehicle import GRAVITY

__all__ = ["Spectrum", "psd", "Bands", "third_octave_bands", "band_mean_squares", "WK_PARAMETERS",
           "wk_response", "wk_magnitude", "wk_filter", "weighted_rms", "iso_comfort_band",
           "iso_comfort_labels", "sperling_weighting", "sperling_wz", "Criterion",
           "CriterionFileError", "load_criterion", "list_criteria", "criterion_margin",
           "comfort_summary"]

CRITERIA_DIR = Path(__file__).parent / "data" / "criteria"
#: the criterion file format, shipped in the package beside the criteria
CRITERIA_README = CRITERIA_DIR / "README.md"
_PSD_UNITS = {"g^2/Hz": 1.0, "(m/s^2)^2/Hz": GRAVITY**-2}      # factor to g^2/Hz
_RMS_UNITS = {"m/s^2": 1.0, "g": GRAVITY}                      # factor to m/s^2
_ALIASES = {"iso2631": "iso2631-comfort"}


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


# --------------------------------------------------------------------------- ISO 2631-1
WK_PARAMETERS = {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63,
                 "f5": 2.37, "Q5": 0.91, "f6": 3.35, "Q6": 0.91}
"""Wk parameters of ISO 2631-1:1997 Annex A (Hz; band-limit Q = 1/sqrt 2; gain 1)."""


def _wk_sections():
    """Analogue Wk as four sections (b, a, characteristic frequency in Hz), s in rad/s.

    High-pass H_h = s^2/(s^2 + sqrt2 w1 s + w1^2), low-pass H_l = w2^2/(s^2 + sqrt2 w2 s +
    w2^2), a-v transition H_t = (1 + s/w3)/(1 + s/(Q4 w4) + s^2/w4^2), upward step
    H_s = (w5/w6)^2 (1 + s/(Q5 w5) + s^2/w5^2)/(1 + s/(Q6 w6) + s^2/w6^2)
    (ISO 2631-1:1997 Annex A), w_i = 2 pi f_i.
    """
    p = WK_PARAMETERS
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6"))
    r2 = math.sqrt(2.0)
    return [
        ([1.0, 0.0, 0.0], [1.0, r2 * w1, w1**2], p["f1"]),
        ([w2**2], [1.0, r2 * w2, w2**2], p["f2"]),
        ([w4**2 / w3, w4**2], [1.0, w4 / p["Q4"], w4**2], p["f4"]),
        ([1.0, w5 / p["Q5"], w5**2], [1.0, w6 / p["Q6"], w6**2], math.sqrt(p["f5"] * p["f6"])),
    ]


def wk_response(freq):
    """Analogue ISO 2631-1 Wk response H_h H_l H_t H_s (complex, dimensionless); freq in Hz.

    >>> [round(float(wk_magnitude(f)), 3) for f in (0.5, 1, 2, 4, 8, 16)]
    [0.418, 0.482, 0.531, 0.967, 1.036, 0.769]
    """
    s = 2j * np.pi * np.asarray(freq, dtype=float)
    h = np.ones_like(s)
    for b, a, _ in _wk_sections():
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h


def wk_magnitude(freq):
    """|Wk(freq)| of :func:`wk_response` (dimensionless); freq in Hz."""
    return np.abs(wk_response(freq))


def wk_filter(fs):
    """Digital Wk filter as second-order sections (``scipy.signal.sosfilt`` format).

    Method: each analogue section of :func:`wk_response` is mapped by the bilinear transform,
    prewarped at its own characteristic frequency (f1, f2, f4 and sqrt(f5 f6)) clipped to at
    most fs/4, so that each corner lands where it should. The bilinear transform compresses
    frequencies towards fs/2: the magnitude matches the analogue |Wk| to 1 % for f <= fs/20
    and to 4 % for f <= fs/8 (f <= 80 Hz, fs >= 20 Hz; checked in the tests). For a
    sampling rate close to the band of interest use ``weighted_rms(..., method="spectral")``.
    ``fs`` in Hz; returns ``sos`` (4, 6).

    >>> from scipy import signal
    >>> _, h = signal.sosfreqz(wk_filter(400.0), worN=[8.0], fs=400.0)
    >>> round(float(abs(h[0])), 3)       # analogue |Wk(8 Hz)| = 1.0364
    1.037
    """
    fs = check_positive("fs", fs)
    return _sections_sos(_wk_sections(), fs)


def _sections_sos(sections, fs: float) -> np.ndarray:
    """Second-order sections of analogue sections ``(b, a, fc)`` (s in rad/s, fc Hz): the
    bilinear transform of each, prewarped at its fc clipped to fs/4 (:func:`wk_filter`)."""
    rows = []
    for b, a, fc in sections:
        wc = 2 * np.pi * min(fc, fs / 4)
        bz, az = _sig.bilinear(b, a, fs=wc / (2 * math.tan(wc / (2 * fs))))
        rows.append(np.concatenate((np.pad(bz, (3 - len(bz), 0)), az)))
    return np.array(rows)


def weighted_rms(acc, fs, *, method="filter", segment_length=None, discard=0.0,
                 window="hann"):
    """ISO 2631-1 frequency-weighted r.m.s. acceleration a_w (Wk, vertical), m/s^2.

    Parameters
    ----------
    acc : array_like, (..., n_time)
        Acceleration, m/s^2; ``fs`` the sampling frequency, Hz.
    method : {"filter", "spectral"}
        ``"filter"``: :func:`wk_filter` applied in time (zero initial state), r.m.s. of the
        output after ``discard`` seconds. ``"spectral"``: a_w^2 = integral |Wk(f)|^2 S(f) df
        with the analogue Wk and S from :func:`psd` (``segment_length`` as there).
    discard : float
        Filter method: seconds dropped at the start of the output (the transient of the
        0.4 Hz high-pass lasts a few seconds). Returns a_w, m/s^2 (float or ndarray (...)).

    >>> x = np.sin(2 * np.pi * 8.0 * np.arange(6000) / 100.0)
    >>> round(float(weighted_rms(x, 100.0, method="spectral")), 4)   # 1.0364 / sqrt 2
    0.7328
    """
    x = _as_signal("acc", acc)
    fs = check_positive("fs", fs)
    method = check_choice("method", method, ("filter", "spectral"))
    if method == "spectral":
        return _aw_spectral(psd(x, fs, segment_length=segment_length, window=window,
                                units="m/s^2"))
    else:
        skip = int(round(float(discard) * fs))
        if not 0 <= skip <= x.shape[-1] - 8:
            raise ParameterError("discard", discard,
                                 f"0 <= discard <= {(x.shape[-1] - 8) / fs:g} s")
        y = _sig.sosfilt(wk_filter(fs), x, axis=-1)[..., skip:]
        a2 = np.mean(y**2, axis=-1)
    a = np.sqrt(a2)
    return float(a) if np.ndim(a) == 0 else a


def _aw_spectral(s: Spectrum):
    """a_w (m/s^2) from the PSD ``s`` in (m/s^2)^2/Hz: the spectral method of
    :func:`weighted_rms`."""
    a = np.sqrt(np.sum(wk_magnitude(s.freq) ** 2 * s.psd, axis=-1) * s.resolution)
    return float(a) if np.ndim(a) == 0 else a


@lru_cache(maxsize=1)
def _iso_bands():
    return load_criterion("iso2631-comfort")


def _rms_labels(c: Criterion, value, name="a_w"):
    """(all labels whose [lower, upper) holds value, the most severe one) of an rms criterion."""
    x = float(np.asarray(value, dtype=float))
    if not (math.isfinite(x) and x >= 0):
        raise ParameterError(name, value, "a finite number >= 0")
    rows = list(zip(c.labels, c.limit, strict=True))
    severe = [lab for lab, (lo, _) in rows if lo <= x]
    return [lab for lab, (lo, hi) in rows if lo <= x < hi], (severe[-1] if severe else None)


def iso_comfort_labels(a_w) -> list[str]:
    """All ISO 2631-1:1997 Annex C.2.3 comfort labels whose range contains a_w (m/s^2).

    The published ranges overlap; lower limits are inclusive, upper limits exclusive.

    >>> iso_comfort_labels(0.55)
    ['a little uncomfortable', 'fairly uncomfortable']
    """
    return _rms_labels(_iso_bands(), a_w)[0]


def iso_comfort_band(a_w) -> str:
    """One ISO 2631-1:1997 Annex C.2.3 comfort label for a_w (m/s^2).

    The standard's ranges overlap (< 0.315 not uncomfortable; 0.315-0.63 a little;
    0.5-1.0 fairly; 0.8-1.6 uncomfortable; 1.25-2.5 very; > 2.0 extremely uncomfortable).
    Resolution used here: in an overlap the more severe label wins, i.e. a band starts at
    its published lower limit (0.315, 0.5, 0.8, 1.25, 2.0 m/s^2). All matching labels:
    :func:`iso_comfort_labels`.

    >>> iso_comfort_band(0.2), iso_comfort_band(0.55), iso_comfort_band(2.2)
    ('not uncomfortable', 'fairly uncomfortable', 'extremely uncomfortable')
    """
    return _rms_labels(_iso_bands(), a_w)[1]


# --------------------------------------------------------------------------- Sperling
_WZ_CONST = (100.0 * math.sqrt(2.0)) ** 0.3      # = 4.417 (quoted as 4.42)


def sperling_weighting(freq):
    """Sperling's vertical weighting B_s(f) (dimensionless), freq in Hz.

    B_s(f) = 0.588 sqrt[(1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.277 f^2)^2 + (1.563 f -
    0.0368 f^3)^2)] (horizontal: 1.25 B_s), as attributed in public code to K. V. Gangadharan
    et al., "Experimental and analytical ride comfort evaluation of a railway coach", Eqs. 7-8
    (some copies print 0.2777 for 0.277); an independent MATLAB implementation has
    B_w = 0.737 [same bracket] and B_s = B_w / 1.25 (the same curve to 0.3 %).

    >>> round(float(sperling_weighting(1.0)), 4), round(float(sperling_weighting(5.0)), 4)
    (0.4891, 0.8128)
    """
    f = np.asarray(freq, dtype=float)
    return 0.588 * np.sqrt((1.911 * f**2 + (0.25 * f**2) ** 2)
                           / ((1 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2))


def sperling_wz(acc, fs, *, segment_length=None, band=(0.5, 40.0), window="hann"):
    """Sperling's ride index Wz, vertical, spectral (energy) form.

    The variant implemented (one of several in use) is

        Wz = (100 sqrt2 a_B)^0.3 ~= 4.42 a_B^0.3,  a_B^2 = integral_band B_s(f)^2 S(f) df,

    S the one-sided PSD of the acceleration in (m/s^2)^2/Hz, B_s :func:`sperling_weighting`.
    Source: J. Forstberg, "Ride comfort and motion sickness in tilting trains", TRITA-FKT
    Report 2000:28, KTH Stockholm, 2000, Eq. 3.1 (4.42 times the B_s-weighted r.m.s. to the
    power 0.3), as quoted with that citation in public code (the report itself could not be
    checked); a second, independent implementation computes (integral 2 S B_s^2 df, in
    cm^2/s^4)^(1/6.67), the same number. For one sine of peak A (m/s^2) it is Sperling's
    single-frequency index Wz = (a^3 B_s(f)^3)^(1/10), a = 100 A in cm/s^2. Several lines
    add their weighted *powers*, Wz^(20/3) = sum_i Wz_i^(20/3); the line-sum variant
    (sum_i Wz_i^10)^(1/10) is not reproduced (it depends on how a spectrum is cut into lines).

    Parameters
    ----------
    acc : array_like, (..., n_time)
        Vertical acceleration, m/s^2; ``fs`` sampling frequency, Hz; ``segment_length`` as
        in :func:`psd`; ``band``: frequencies integrated, Hz (0.5-40 Hz; 0.5-30 Hz is also
        in use). Returns Wz, float or ndarray (...).

    >>> t = np.arange(6000) / 100.0
    >>> round(float(sperling_wz(0.1 * np.sin(2 * np.pi * 5.0 * t), 100.0)), 3)
    1.875
    """
    lo, hi = (check_positive("band", b) for b in band)
    if hi <= lo:
        raise ParameterError("band", band, "(low, high) with 0 < low < high, Hz")
    return _wz_spectral(psd(acc, fs, segment_length=segment_length, window=window,
                            units="m/s^2"), lo, hi)


def _wz_spectral(s: Spectrum, lo: float = 0.5, hi: float = 40.0):
    """Sperling's Wz from the PSD ``s`` in (m/s^2)^2/Hz over ``[lo, hi]`` Hz
    (:func:`sperling_wz`)."""
    m = (s.freq >= lo) & (s.freq <= hi)
    a2 = np.sum(sperling_weighting(s.freq[m]) ** 2 * s.psd[..., m], axis=-1) * s.resolution
    wz = _WZ_CONST * a2**0.15
    return float(wz) if np.ndim(wz) == 0 else wz


# --------------------------------------------------------------------------- criteria
@dataclass(frozen=True, eq=False)
class Criterion:
    """A comfort criterion read from a data file (``path``), citing its ``source``.

    ``kind`` ``"psd"``: a limit curve, ``freq`` (n,) Hz, ``limit`` (n,) in ``units`` (g^2/Hz
    or (m/s^2)^2/Hz). ``kind`` ``"rms"``: bands of a weighted r.m.s., ``freq`` the (2,)
    frequency range (Hz), ``limit`` (n, 2) [lower, upper] in ``units`` (m/s^2 or g),
    ``labels`` their names.
    """

    name: str
    freq: np.ndarray
    limit: np.ndarray
    units: str
    source: str
    kind: str
    labels: tuple = ()
    description: str = ""
    path: str = ""


class CriterionFileError(ParameterError):
    """A criterion file is malformed; the message names the file and the problem."""

    def __init__(self, path, problem: str):
        super().__init__("criterion_file", str(path), problem)
        self.args = (f"criterion file {str(path)!r}: {problem}",)


_HEADER_KEYS = ("name", "kind", "units", "source", "description", "freq_range", "weighting")
_UTACV_MISSING = (
    "a shipped criterion or the path of a criterion CSV file. The UTACV (Urban Tracked Air "
    "Cushion Vehicle) PSD ride-comfort curve is not shipped: no public source for its "
    "breakpoints was found, and maglevsim does not invent them. If you have a citable source, "
    f"write the curve as a CSV file (format: {CRITERIA_README}) and load it by path")


def list_criteria() -> list[str]:
    """Names of the shipped criteria (``maglevsim/data/criteria/*.csv``).

    >>> list_criteria()
    ['iso2631-comfort']
    """
    return sorted(p.stem for p in CRITERIA_DIR.glob("*.csv"))


def load_criterion(name_or_path) -> Criterion:
    """Read and validate a criterion: a shipped name (see :func:`list_criteria`) or a path.

    File format: ``# key: value`` header lines (``name``, ``kind`` = psd|rms, ``units``,
    ``source`` (required, non-empty), ``description``, ``freq_range`` (rms: "lo, hi" Hz),
    ``weighting``), then a CSV table with a header row: ``freq,limit`` (psd; frequencies
    > 0 and strictly increasing, limits positive and finite) or ``label,lower,upper`` (rms;
    0 <= lower < upper, both increasing, only the last upper may be ``inf``).

    Raises :class:`ParameterError` for an unknown name (``"utacv"``: not shipped, see the
    module docstring) and :class:`CriterionFileError` (one) naming the file and the problem.

    >>> c = load_criterion("iso2631-comfort")
    >>> c.kind, c.units, c.labels[0], float(c.limit[0, 1])
    ('rms', 'm/s^2', 'not uncomfortable', 0.315)
    """
    text = str(name_or_path)
    name = _ALIASES.get(text, text)
    path = Path(text)
    if not (isinstance(name_or_path, Path) or text.endswith(".csv") or "/" in text):
        path = CRITERIA_DIR / f"{name}.csv"
        if not path.is_file():
            if name.lower().startswith("utacv"):
                raise ParameterError("criterion", text, _UTACV_MISSING)
            known = list_criteria()
            close = difflib.get_close_matches(name, known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ParameterError("criterion", text, "one of " + ", ".join(map(repr, known))
                                 + " or the path of a criterion CSV file" + hint
                                 + f" (format: {CRITERIA_README})")
    if not path.is_file():
        raise CriterionFileError(path, "no such file")
    return _parse_criterion(path)


def _parse_criterion(path: Path) -> Criterion:
    def bad(problem):
        return CriterionFileError(path, f"{problem} (format: {CRITERIA_README})")

    def num(n, cell):
        try:
            return float(cell)
        except ValueError:
            raise bad(f"line {n}: {cell!r} is not a number") from None

    head, rows = {}, []
    for n, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        line = raw.strip()
        key, sep, value = line[1:].partition(":")
        key = key.strip().lower()
        if line.startswith("#") and sep and key not in _HEADER_KEYS:
            close = difflib.get_close_matches(key, _HEADER_KEYS, n=1)
            raise bad(f"unknown header key {key!r} on line {n}"
                      + (f" (did you mean {close[0]!r}?)" if close else ""))
        if line.startswith("#") and sep:
            head[key] = value.strip()
        elif line and not line.startswith("#"):
            rows.append((n, [c.strip() for c in line.split(",")]))
    kind, units = head.get("kind", "psd"), head.get("units", "")
    if kind not in ("psd", "rms"):
        raise bad(f"kind must be 'psd' or 'rms', not {kind!r}")
    if not head.get("source"):
        raise bad("a non-empty '# source:' header line is required (document, page/figure)")
    known = _PSD_UNITS if kind == "psd" else _RMS_UNITS
    if units not in known:
        raise bad(f"unknown units {units!r} for kind {kind!r}: expected "
                  + " or ".join(map(repr, known)))
    cols = ["freq", "limit"] if kind == "psd" else ["label", "lower", "upper"]
    if not rows or [c.lower() for c in rows[0][1]] != cols:
        raise bad("the table must start with the header row " + ",".join(cols))
    data = rows[1:]
    if len(data) < (2 if kind == "psd" else 1):
        raise bad("too few data rows")
    for n, cells in data:
        if len(cells) != len(cols):
            raise bad(f"line {n}: expected {len(cols)} values")
    common: dict[str, Any] = dict(
        name=head.get("name") or path.stem, units=units, source=head["source"], kind=kind,
        description=head.get("description", ""), path=str(path))
    if kind == "psd":
        freq, limit = (np.array([num(n, c[j]) for n, c in data]) for j in (0, 1))
        for (n, _), f, lim in zip(data, freq, limit, strict=True):
            if not (math.isfinite(f) and f > 0):
                raise bad(f"line {n}: frequency {f:g} Hz must be > 0")
            if not (math.isfinite(lim) and lim > 0):
                raise bad(f"line {n}: limit {lim:g} must be positive and finite")
        for i in np.nonzero(np.diff(freq) <= 0)[0][:1] + 1:
            raise bad(f"frequencies must be strictly increasing (line {data[i][0]}: "
                      f"{freq[i]:g} Hz after {freq[i - 1]:g} Hz)")
        return Criterion(freq=freq, limit=limit, **common)
    limit = np.array([[num(n, c[1]), num(n, c[2])] for n, c in data])
    for i, ((n, _), (lo, hi)) in enumerate(zip(data, limit, strict=True)):
        hi_ok = math.isfinite(hi) or (i == len(data) - 1 and hi == math.inf)
        if not (math.isfinite(lo) and lo >= 0 and hi_ok and hi > lo):
            raise bad(f"line {n}: need 0 <= lower < upper (finite except the last upper), "
                      f"got {lo:g}, {hi:g}")
    if np.any(np.diff(limit, axis=0) <= 0):
        raise bad("band limits must increase from row to row")
    try:
        fr = np.array([float(v) for v in head.get("freq_range", "").split(",")])
    except ValueError:
        fr = np.array([])
    if fr.shape != (2,) or not (0 < fr[0] < fr[1] < math.inf):
        raise bad("kind 'rms' needs '# freq_range: low, high' in Hz")
    return Criterion(freq=fr, limit=limit, labels=tuple(c[0] for _, c in data), **common)


def criterion_margin(criterion: Criterion, spectrum: Spectrum) -> dict:
    """Compare a 1-D PSD with a PSD criterion.

    The limit is interpolated log-log at the spectrum's frequencies inside the criterion's
    range [freq[0], freq[-1]]; frequencies outside it are ignored (and reported).

    window : str
        Window of the spectral estimate (:func:`psd`), default ``"hann"``.

    window : str
        Window of the spectral estimate (:func:`psd`), default ``"hann"``.

    Returns
    -------
    dict
        ``criterion``, ``units`` (the criterion's; the spectrum is converted), ``worst_ratio``
        (max psd/limit), ``worst_freq`` (Hz), ``pass`` (worst_ratio <= 1; None if no
        frequency was compared), ``n_compared``, ``freq`` and ``ratio`` (arrays over the
        compared frequencies), ``ignored_below`` / ``ignored_above`` ((fmin, fmax) of the
        ignored frequencies, Hz, or None), ``resolution`` (Hz).

    >>> c = Criterion("demo", np.array([1.0, 10.0]), np.array([1e-4, 1e-2]), "g^2/Hz",
    ...               "synthetic", "psd")
    >>> s = Spectrum(np.array([0.0, 1.0, 10.0, 20.0]), np.full(4, 1e-3), 1.0, "g^2/Hz", 4)
    >>> m = criterion_margin(c, s)
    >>> round(m["worst_ratio"], 6), m["worst_freq"], m["pass"], m["ignored_above"]
    (10.0, 1.0, False, (20.0, 20.0))
    """
    if criterion.kind != "psd":
        raise ParameterError("criterion.kind", criterion.kind, "'psd' for criterion_margin")
    if np.ndim(spectrum.psd) != 1:
        raise ParameterError("spectrum.psd.shape", np.shape(spectrum.psd),
                             "a 1-D PSD (one signal)")
    s = spectrum.to(criterion.units)
    f0, f1 = criterion.freq[0], criterion.freq[-1]
    inside = (s.freq >= f0) & (s.freq <= f1)
    f = s.freq[inside]
    lim = np.exp(np.interp(np.log(f), np.log(criterion.freq), np.log(criterion.limit)))
    ratio = s.psd[inside] / lim

    def span(mask):
        return (float(s.freq[mask].min()), float(s.freq[mask].max())) if mask.any() else None

    out = {"criterion": criterion.name, "units": criterion.units, "resolution": s.resolution,
           "n_compared": int(f.size), "freq": f, "ratio": ratio,
           "ignored_below": span(s.freq < f0), "ignored_above": span(s.freq > f1)}
    if f.size == 0:
        return out | {"worst_ratio": math.nan, "worst_freq": math.nan, "pass": None}
    k = int(np.argmax(ratio))
    return out | {"worst_ratio": float(ratio[k]), "worst_freq": float(f[k]),
                  "pass": bool(ratio[k] <= 1.0)}


# --------------------------------------------------------------------------- summary
def comfort_summary(time, car_acceleration, *, segment_length=None, criteria=None,
                    band_range=(0.25, 80.0), aw_method="spectral", window="hann"):
    """Comfort measures for each car's vertical acceleration.

    Parameters
    ----------
    time : array_like, (n_time,)
        s, uniformly sampled (to 0.1 % of the step).
    car_acceleration : array_like, (n_cars, n_time) or (n_time,)
        Car-body vertical acceleration, m/s^2. For a smooth guideway a record of an integer
        number of periods L/v avoids leakage between the lines. ``segment_length``: as in
        :func:`psd` (default: whole record).
    criteria : sequence of str, optional
        Criterion names or paths (default: every shipped criterion, :func:`list_criteria`;
        ``"iso2631"`` is an alias of ``"iso2631-comfort"``; ``"utacv"`` raises: not shipped).
    band_range : (float, float)
        Nominal third-octave centres reported, Hz (bands above fs/2 are dropped).
    aw_method : {"spectral", "filter"}
        Passed to :func:`weighted_rms` as ``method``.
    window : str
        Window of every spectral estimate (:func:`psd`); ``"boxcar"`` for a record of whole
        periods of a periodic signal (exact lines).

    Returns
    -------
    list of dict, one per car
        ``car_idx``; ``spectrum`` (Spectrum, g^2/Hz); ``band_centres`` (Hz) and
        ``band_mean_square`` (g^2); ``rms`` (m/s^2, mean removed); ``a_w`` (m/s^2) and
        ``a_w_g`` (g); ``iso_band`` and ``iso_labels``; ``sperling_wz``; ``criteria``:
        name -> :func:`criterion_margin` dict (psd criteria) or {kind, a_w, band, labels}
        (rms criteria).

    >>> t = np.arange(2000) / 100.0
    >>> out = comfort_summary(t, [0.1 * np.sin(2 * np.pi * 4.0 * t)])
    >>> round(out[0]["a_w"], 4), out[0]["iso_band"], sorted(out[0]["criteria"])
    (0.0684, 'not uncomfortable', ['iso2631-comfort'])
    """
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or t.size < 8 or not np.all(np.isfinite(t)):
        raise ParameterError("time.shape", t.shape, "a finite 1-D array of >= 8 samples")
    steps = np.diff(t)
    dt = float(np.mean(steps))
    if dt <= 0 or np.max(np.abs(steps - dt)) > 1e-3 * dt:
        raise ParameterError("time", "non-uniform sampling", "uniformly increasing times")
    acc = _as_signal("car_acceleration", car_acceleration)
    acc = acc[None, :] if acc.ndim == 1 else acc
    if acc.ndim != 2 or acc.shape[1] != t.size:
        raise ParameterError("car_acceleration.shape", acc.shape, f"(n_cars, {t.size})")
    fs = 1.0 / dt
    names = list_criteria() if criteria is None else list(criteria)
    crits = [load_criterion(c) for c in names]
    b = third_octave_bands(*band_range)
    k = b.upper <= fs / 2
    bands = Bands(b.nominal[k], b.centre[k], b.lower[k], b.upper[k])
    out = []
    for i, a in enumerate(acc):
        # one Welch estimate per car, in m/s^2 and in g (the same numbers psd(units=...) gives)
        spec_si = psd(a, fs, segment_length=segment_length, window=window, units="m/s^2")
        spec = Spectrum(spec_si.freq, spec_si.psd / GRAVITY**2, spec_si.resolution, "g^2/Hz",
                        spec_si.segment_length)
        centres, ms = band_mean_squares(spec, bands)
        a_w = (_aw_spectral(spec_si) if aw_method == "spectral" else
               weighted_rms(a, fs, method=aw_method, segment_length=segment_length,
                            window=window))
        res = {"car_idx": i, "spectrum": spec, "band_centres": centres,
               "band_mean_square": ms, "rms": float(np.std(a)), "a_w": a_w,
               "a_w_g": a_w / GRAVITY, "iso_band": iso_comfort_band(a_w),
               "iso_labels": iso_comfort_labels(a_w),
               "sperling_wz": _wz_spectral(spec_si),
               "criteria": {}}
        for c in crits:
            if c.kind == "psd":
                res["criteria"][c.name] = criterion_margin(c, spec)
            else:
                val = a_w / _RMS_UNITS[c.units]
                labs, band = _rms_labels(c, val)
                res["criteria"][c.name] = {"kind": "rms", "a_w": val, "units": c.units,
                                           "band": band, "labels": labs}
        out.append(res)
    return out
