"""Comfort measures of an acceleration signal: ISO 2631-1 Wk weighting and a_w, Sperling's Wz.

* ISO 2631-1:1997 frequency weighting Wk (analogue, Annex A, and a digital version), the
  weighted r.m.s. a_w and the comfort labels of its Annex C.
* Sperling's ride index Wz (vertical), one documented spectral variant (:func:`sperling_wz`).

numpy and scipy only; accelerations in m/s^2, time the last axis.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import signal as _sig

from ..errors import ParameterError, check_choice, check_positive
from .criteria import Criterion, load_criterion
from .spectra import Spectrum, _as_signal, psd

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


