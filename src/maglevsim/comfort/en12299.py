"""EN 12299 ride comfort: the mean comfort index N_MV (simplified method), Wb and Wd.

Stands alone (numpy and scipy, through :mod:`maglevsim.comfort`). Accelerations in m/s^2, time
on the last axis.

The index (EN 12299:2009, "Railway applications - Ride comfort for passengers - Measurement
and evaluation", mean comfort, simplified method; as summarised by Kufver, Persson and
Wingren, "Certain aspects of the CEN standard for the evaluation of ride comfort for rail
passengers", Computers in Railways XII, WIT Press (2010), pp. 605-614)::

    N_MV = 6 sqrt((a_XP95^Wd)^2 + (a_YP95^Wd)^2 + (a_ZP95^Wb)^2)                     (E.1)

where ``a_iP95^W`` is the 95th percentile of the r.m.s. values, over consecutive 5-s windows,
of the floor acceleration in direction i (X longitudinal, Y lateral, Z vertical) weighted
with W (Wd horizontal, Wb vertical); the standard evaluates 5 minutes (60 windows).
Comfort scale: N_MV < 1 very comfortable, 1 <= N_MV < 2 comfortable, 2 <= N_MV < 4 medium,
4 <= N_MV < 5 uncomfortable, N_MV >= 5 very uncomfortable (:data:`NMV_BANDS`).

**This model is vertical only** (1-D vertical vehicle): the X and Y accelerations are not
computed, so :func:`mean_comfort` with only ``acc_z`` evaluates (E.1) with a_XP95 = a_YP95 = 0,
``N_MV,z = 6 a_ZP95^Wb``, a *lower bound* of the full index (the missing terms are >= 0); the
result says so (``vertical_only``). Give ``acc_x``, ``acc_y`` when they are known.

Frequency weightings (ISO 8041:2005 / ISO 2631-4:2001 definitions, used by EN 12299): each is
the product of a band-limiting high-pass and low-pass (second-order Butterworth, f1, f2), an
acceleration-velocity transition and an upward step (built as :mod:`maglevsim.comfort` builds
Wk, the same four sections), times a gain K::

    H_h = s^2 / (s^2 + sqrt2 w1 s + w1^2),   H_l = w2^2 / (s^2 + sqrt2 w2 s + w2^2)
    H_t = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)
    H_s = (w5 / w6)^2 (1 + s / (Q5 w5) + s^2 / w5^2) / (1 + s / (Q6 w6) + s^2 / w6^2)   (E.2)
    W = K H_h H_l H_t H_s,   w_i = 2 pi f_i

Wb: f1 = 0.4, f2 = 100, f3 = f4 = 16 Hz, Q4 = 0.55, f5 = 2.5 Hz, Q5 = 0.9, f6 = 4 Hz,
Q6 = 0.95, K = 1.024 (so that the low-frequency plateau K (f5/f6)^2 is 0.4); Wd: f1 = 0.4,
f2 = 100, f3 = f4 = 2 Hz, Q4 = 0.63, no upward step, K = 1. Sources: ISO 8041:2005 (table of
weighting parameters), ISO 2631-4:2001 (Wb), ISO 2631-1:1997 Annex A (Wd), BS 6841:1987
(the same Wb frequencies and Q values), as implemented in public code citing Rimell et al.,
"Design of digital filters for frequency weightings required for risk assessments of workers
exposed to vibration", Industrial Health 45 (2007) 512-519 (the standards themselves could not
be read here). Checked against the design-goal factors and phases of ISO 8041-1:2017 Annex B,
Tables B.1 (Wb) and B.3 (Wd), 0.1-398 Hz, as transcribed in public test data: equal to the
printed 4 figures and to 0.05 degree (``tests/test_en12299.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, brief, check_choice, check_nonnegative, check_positive
from .measures import _sections_sos
from .spectra import _as_signal

__all__ = ["WB_PARAMETERS", "WD_PARAMETERS", "WEIGHTINGS", "NMV_BANDS", "weighting_response",
           "weighting_magnitude", "weighting_filter", "weighted", "window_rms", "p95",
           "nmv", "nmv_band", "ComfortIndex", "mean_comfort"]

#: Wb (vertical, EN 12299 / ISO 2631-4 / ISO 8041): Hz, Q and the gain K (module docstring)
WB_PARAMETERS = {"f1": 0.4, "f2": 100.0, "f3": 16.0, "f4": 16.0, "Q4": 0.55,
                 "f5": 2.5, "Q5": 0.9, "f6": 4.0, "Q6": 0.95, "K": 1.024}
#: Wd (horizontal, EN 12299 / ISO 2631-1 / ISO 8041): no upward step
WD_PARAMETERS = {"f1": 0.4, "f2": 100.0, "f3": 2.0, "f4": 2.0, "Q4": 0.63, "K": 1.0}
WEIGHTINGS = {"Wb": WB_PARAMETERS, "Wd": WD_PARAMETERS}

#: EN 12299 comfort scale of N_MV: (label, lower, upper), lower inclusive
NMV_BANDS = (("very comfortable", 0.0, 1.0), ("comfortable", 1.0, 2.0),
             ("medium", 2.0, 4.0), ("uncomfortable", 4.0, 5.0),
             ("very uncomfortable", 5.0, math.inf))

#: the length of one r.m.s. window of EN 12299, s
WINDOW = 5.0


def _sections(name: str):
    """Analogue sections (b, a, characteristic frequency Hz) of Eq. E.2, s in rad/s; the gain
    K is folded into the first section."""
    p = WEIGHTINGS[check_choice("weighting", name, WEIGHTINGS)]
    w1, w2, w3, w4 = (2 * np.pi * p[k] for k in ("f1", "f2", "f3", "f4"))
    r2 = math.sqrt(2.0)
    secs = [
        ([p["K"], 0.0, 0.0], [1.0, r2 * w1, w1**2], p["f1"]),
        ([w2**2], [1.0, r2 * w2, w2**2], p["f2"]),
        ([w4**2 / w3, w4**2], [1.0, w4 / p["Q4"], w4**2], p["f4"]),
    ]
    if "f5" in p:
        w5, w6 = 2 * np.pi * p["f5"], 2 * np.pi * p["f6"]
        secs.append(([1.0, w5 / p["Q5"], w5**2], [1.0, w6 / p["Q6"], w6**2],
                     math.sqrt(p["f5"] * p["f6"])))
    return secs


def weighting_response(name: str, freq) -> np.ndarray:
    """Analogue weighting W(i 2 pi f) of Eq. E.2 (complex, dimensionless); ``name`` "Wb" or
    "Wd", ``freq`` in Hz.

    >>> [round(float(weighting_magnitude("Wd", f)), 3) for f in (1.0, 2.0, 8.0)]
    [1.011, 0.89, 0.253]
    """
    secs = _sections(name)
    s = 2j * np.pi * np.asarray(freq, dtype=float)
    h = np.ones_like(s)
    for b, a, _ in secs:
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h


def weighting_magnitude(name: str, freq) -> np.ndarray:
    """|W(f)| of :func:`weighting_response`."""
    return np.abs(weighting_response(name, freq))


def weighting_filter(name: str, fs) -> np.ndarray:
    """Digital weighting as second-order sections (``scipy.signal.sosfilt``): each analogue
    section by the bilinear transform prewarped at its own corner (the method of
    :func:`maglevsim.comfort.wk_filter`, whose accuracy statement applies: magnitude within 1 %
    of the analogue for f <= fs/20). ``fs`` in Hz."""
    fs = check_positive("fs", fs)
    return _sections_sos(_sections(name), fs)


def weighted(acc, fs, weighting: str, *, method: str = "filter") -> np.ndarray:
    """The frequency-weighted acceleration, m/s^2, same shape as ``acc``.

    ``method="filter"``: :func:`weighting_filter` in time (zero initial state: the 0.4 Hz
    high-pass has a transient of a few seconds). ``method="fft"``: the record's DFT times the
    analogue W at each bin (exact analogue weighting of the record taken as periodic: right for
    records holding whole periods, and as a reference).
    """
    from scipy import signal as _sig

    x = _as_signal("acc", acc)
    fs = check_positive("fs", fs)
    method = check_choice("method", method, ("filter", "fft"))
    if method == "filter":
        return _sig.sosfilt(weighting_filter(weighting, fs), x, axis=-1)
    n = x.shape[-1]
    f = np.fft.rfftfreq(n, 1.0 / fs)
    return np.fft.irfft(np.fft.rfft(x, axis=-1) * weighting_response(weighting, f), n=n,
                        axis=-1)


def window_rms(x, fs, window: float = WINDOW) -> np.ndarray:
    """R.m.s. over consecutive non-overlapping windows of ``window`` s (EN 12299: 5 s), shape
    (..., n_windows); an incomplete last window is dropped. ``window * fs`` is rounded to
    whole samples."""
    a = _as_signal("x", x)
    fs = check_positive("fs", fs)
    window = check_positive("window", window, allowed="a finite number > 0 (s)")
    m = int(round(window * fs))
    n = a.shape[-1] // m
    if m < 1 or n < 1:
        raise ParameterError("window", window,
                             f"a window of at least 1 sample and at most the record "
                             f"({a.shape[-1] / fs:g} s)")
    blocks = a[..., : n * m].reshape(a.shape[:-1] + (n, m))
    return np.sqrt(np.mean(blocks**2, axis=-1))


def p95(values) -> float | np.ndarray:
    """95th percentile over the last axis, linear interpolation between order statistics
    (``numpy.percentile``, method "linear": the (n - 1) 0.95-th value, 0-based).

    >>> float(p95(np.arange(1.0, 21.0)))
    19.05
    """
    v = np.asarray(values, dtype=float)
    if v.ndim == 0 or v.shape[-1] < 1 or not np.all(np.isfinite(v)):
        raise ParameterError("values", "an empty or non-finite array",
                             "at least one finite r.m.s. value")
    out = np.percentile(v, 95.0, axis=-1)
    return float(out) if np.ndim(out) == 0 else out


def nmv(a_xp95, a_yp95, a_zp95):
    """N_MV of Eq. E.1 from the three 95th percentiles (m/s^2).

    >>> round(float(nmv(0.0, 0.0, 0.1)), 6)
    0.6
    """
    vals = []
    for name, v in (("a_xp95", a_xp95), ("a_yp95", a_yp95), ("a_zp95", a_zp95)):
        a = np.asarray(v, dtype=float)
        if not np.all(np.isfinite(a)) or np.any(a < 0):
            raise ParameterError(name, brief(v), "r.m.s. values >= 0 (m/s^2)")
        vals.append(a)
    out = 6.0 * np.sqrt(vals[0] ** 2 + vals[1] ** 2 + vals[2] ** 2)
    return float(out) if out.ndim == 0 else out


def nmv_band(n_mv) -> str:
    """The EN 12299 comfort label of an N_MV value (:data:`NMV_BANDS`).

    >>> nmv_band(0.5), nmv_band(1.0), nmv_band(4.5), nmv_band(7.0)
    ('very comfortable', 'comfortable', 'uncomfortable', 'very uncomfortable')
    """
    x = check_nonnegative("N_MV", n_mv)
    for label, lo, hi in NMV_BANDS:
        if lo <= x < hi:
            return label
    return NMV_BANDS[-1][0]


@dataclass(frozen=True)
class ComfortIndex:
    """The EN 12299 mean comfort result of :func:`mean_comfort`.

    ``n_mv`` (Eq. E.1), its ``band`` label, the 95th percentiles ``a_xp95``, ``a_yp95``,
    ``a_zp95`` (m/s^2; 0.0 for a direction not given), ``n_windows`` (5-s windows used),
    ``vertical_only`` (True: only Z was given, ``n_mv`` is the lower bound 6 a_ZP95^Wb),
    ``method`` of the weighting.
    """

    n_mv: float
    band: str
    a_xp95: float
    a_yp95: float
    a_zp95: float
    n_windows: int
    vertical_only: bool
    method: str

    def as_dict(self) -> dict:
        """Plain values for JSON."""
        return dict(self.__dict__)


def mean_comfort(acc_z, fs, *, acc_x=None, acc_y=None, window: float = WINDOW,
                 discard: float = 0.0, method: str = "filter") -> ComfortIndex:
    """EN 12299 mean comfort index, simplified method (Eq. E.1), of one record.

    Parameters
    ----------
    acc_z : array_like (n_time,)
        Vertical floor acceleration, m/s^2 (weighted with Wb).
    fs : float
        Sampling frequency, Hz.
    acc_x, acc_y : array_like (n_time,), optional
        Longitudinal and lateral accelerations (Wd); absent: taken as zero (vertical-only
        lower bound, ``vertical_only=True``).
    window : float
        R.m.s. window, s (EN 12299: 5 s).
    discard : float
        Seconds dropped at the start of the *weighted* signals before windowing (the filter
        transient), s.
    method : {"filter", "fft"}
        How the weighting is applied (:func:`weighted`).
    """
    z = _as_signal("acc_z", acc_z)
    if z.ndim != 1:
        raise ParameterError("acc_z", f"an array of shape {z.shape}", "a 1-D record")
    fs = check_positive("fs", fs)
    skip = int(round(check_nonnegative("discard", discard, allowed="a finite number >= 0 (s)")
                     * fs))
    if skip >= z.size:
        raise ParameterError("discard", discard, f"less than the record ({z.size / fs:g} s)")

    def p(acc, name, w):
        if acc is None:
            return 0.0, None
        a = _as_signal(name, acc)
        if a.shape != z.shape:
            raise ParameterError(name, f"an array of shape {a.shape}",
                                 f"the shape of acc_z {z.shape}")
        r = window_rms(weighted(a, fs, w, method=method)[skip:], fs, window)
        return float(p95(r)), r.size

    az, n = p(z, "acc_z", "Wb")
    ax, _ = p(acc_x, "acc_x", "Wd")
    ay, _ = p(acc_y, "acc_y", "Wd")
    value = float(nmv(ax, ay, az))
    return ComfortIndex(value, nmv_band(value), ax, ay, az, int(n or 0),
                        acc_x is None and acc_y is None, method)
