"""Growth (or decay) rate and frequency of a self-excited or decaying vibration from a history.

:func:`fit_growth` fits ``x(t) = c + A exp(sigma t) cos(omega t + phi)`` (or, for a real
dominant root, ``c + A exp(sigma t)``) to a recorded history by least squares
(``scipy.optimize.curve_fit``), starting from the spectral peak (``omega``) and the slope of
the log-envelope (``sigma``, Hilbert transform). ``sigma + i omega`` is then the dominant
eigenvalue the linear analysis predicts (:mod:`maglevsim.ems`: hover at standstill).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["GrowthFit", "fit_growth"]


class GrowthFit(NamedTuple):
    """``sigma`` (1/s, > 0: growing), ``omega`` (rad/s, 0: a real root), ``frequency``
    (Hz), amplitude ``A`` (units of x), offset ``c`` and the rms residual relative to the rms
    of ``x - c``."""

    sigma: float
    omega: float
    frequency: float
    amplitude: float
    offset: float
    residual: float


def fit_growth(t: np.ndarray, x: np.ndarray, *, oscillatory: bool | None = None,
               offset: float | None = None) -> GrowthFit:
    """Fit the dominant exponential (and oscillation) of ``x(t)``.

    Parameters
    ----------
    t, x : ndarray
        Times (s, equally spaced) and values; pass the window where one root dominates
        (after the faster transients have died).
    oscillatory : bool, optional
        Fit a complex pair (True) or a real root (False); default: the spectral peak decides
        (a peak away from 0 Hz: a pair).
    offset : float, optional
        The known equilibrium value (e.g. the nominal gap); fitted when not given.

    Returns
    -------
    GrowthFit
    """
    from scipy.optimize import curve_fit
    from scipy.signal import hilbert

    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.shape != x.shape or t.size < 8:
        raise ValueError("fit_growth: t and x must be 1-D of equal length >= 8")
    tt = t - t[0]
    c0 = float(np.median(x)) if offset is None else float(offset)
    d = x - c0
    dt = tt[1] - tt[0]
    spec = np.abs(np.fft.rfft(d * np.hanning(d.size), n=8 * d.size))
    freqs = np.fft.rfftfreq(8 * d.size, dt)
    k = int(np.argmax(spec))
    w0 = 2 * np.pi * freqs[k]
    if oscillatory is None:
        oscillatory = k > 2
    if oscillatory:
        env = np.abs(hilbert(d))
        core = slice(d.size // 10, d.size - d.size // 10)  # the transform's ends ring
        s0 = float(np.polyfit(tt[core], np.log(np.maximum(env[core], 1e-300)), 1)[0])
        a0 = float(env[core][0] * np.exp(-s0 * tt[core][0]))
        phi0 = float(np.angle(hilbert(d)[core][0]) - w0 * tt[core][0])

        def model(tv, a, s, w, p, c):
            return c + a * np.exp(s * tv) * np.cos(w * tv + p)

        p0 = [a0, s0, w0, phi0, c0]
    else:
        s0 = float(np.polyfit(tt, np.log(np.maximum(np.abs(d), 1e-300)), 1)[0])
        a0 = float(d[0])

        def model(tv, a, s, w, p, c):
            return c + a * np.exp(s * tv)

        p0 = [a0, s0, 0.0, 0.0, c0]
    free = [0, 1, 2, 3, 4] if oscillatory else [0, 1, 4]
    if offset is not None:
        free.remove(4)

    def partial(tv, *args):
        full = list(p0)
        for i, v in zip(free, args, strict=True):
            full[i] = v
        return model(tv, *full)

    best, _ = curve_fit(partial, tt, x, p0=[p0[i] for i in free], maxfev=20000)
    full = list(p0)
    for i, v in zip(free, best, strict=True):
        full[i] = v
    a, s, w, _, c = full
    res = x - model(tt, *full)
    rel = float(np.sqrt(np.mean(res**2)) / max(np.sqrt(np.mean((x - c) ** 2)), 1e-300))
    amp = float(a * np.exp(-s * t[0]))  # referred to t = 0
    return GrowthFit(float(s), float(abs(w)), float(abs(w)) / (2 * np.pi), amp, float(c), rel)
