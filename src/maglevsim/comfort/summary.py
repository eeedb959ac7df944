"""The ride comfort of a run's car-body accelerations in one table per car."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..model.vehicle import GRAVITY
from .criteria import _RMS_UNITS, criterion_margin, list_criteria, load_criterion
from .measures import (
    _aw_spectral,
    _rms_labels,
    _wz_spectral,
    iso_comfort_band,
    iso_comfort_labels,
    weighted_rms,
)
from .spectra import Bands, Spectrum, _as_signal, band_mean_squares, psd, third_octave_bands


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
