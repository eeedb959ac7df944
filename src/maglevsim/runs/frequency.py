"""Frequency-domain response of the linear vehicle to guideway irregularity, rigid guideway.

The kernel integrates ``M y'' + C y' + K y = f_g + B (k_p u + c_p du/dt)`` (the vehicle
matrices of :meth:`maglevsim.Vehicle.matrices` include the primary ``k_p``, ``c_p``; the
guideway input ``u`` of magnet m is the deflection plus the irregularity r under it, and its
total time derivative: ``solver/hooks.py::input_at``, ``interface_force``). On a rigid
guideway, magnet m at ``x_m(t) = x0 + v t - d_m`` (``d_m``: :attr:`Vehicle.magnet_offsets`)
sees ``u_m(t) = r(x0 + v t - d_m)``. For the harmonic irregularity seen by the front magnet,
``u_front(t) = exp(i w t)`` (``w = 2 pi f``), magnet m sees the same input delayed by
``d_m / v``, and the steady response ``y = Y exp(i w t)`` solves

    (K - w^2 M + i w C) Y = F,   F_m = (k_p + i w c_p) exp(-i w d_m / v)   (magnet rows) (F.1)

The acceleration response is ``H = -w^2 Y`` (m/s^2 per m of irregularity). For a random
profile of spatial PSD ``S(Omega)`` the front magnet's input has the one-sided temporal PSD

    S_t(f) = S(Omega) 2 pi / v,   Omega = 2 pi f / v      (m^2/Hz)                   (F.2)

and each DOF's acceleration PSD is ``|H(f)|^2 S_t(f)`` ((m/s^2)^2/Hz): all magnets see the
same profile, so the delays enter H coherently (interference between magnets).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError, check_positive
from ..model.roughness.profile import default_band
from ..model.roughness.spectra import Spectrum, check_band

__all__ = ["carbody_response", "carbody_acceleration_psd", "input_psd", "carbody_rms"]


def _freqs(freq) -> np.ndarray:
    try:
        f = np.atleast_1d(np.asarray(freq, dtype=float))
    except (TypeError, ValueError):
        raise ParameterError("freq", type(freq).__name__, "frequencies in Hz") from None
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ParameterError("freq", "an array with negative or non-finite values",
                             "a 1-D array of frequencies >= 0 Hz")
    return f


def _vehicle(vehicle):
    from ..model.vehicle import Vehicle

    if not isinstance(vehicle, Vehicle):
        raise ParameterError("vehicle", type(vehicle).__name__, "a maglevsim.Vehicle")
    return vehicle


def carbody_response(vehicle, freq, speed) -> np.ndarray:
    """Acceleration response of every DOF to a unit harmonic irregularity (Eq. F.1).

    Parameters
    ----------
    vehicle : Vehicle
    freq : array_like (n_freq,)
        Frequencies f, Hz (>= 0); the front magnet sees ``r = exp(i 2 pi f t)``.
    speed : float
        m/s, > 0 (the delay of magnet m is ``d_m / speed``).

    Returns
    -------
    ndarray, complex (n_dof, n_freq)
        ``H = -w^2 Y``: m/s^2 per m of irregularity (rad/s^2 per m on pitch DOFs), in DOF
        order (:attr:`Vehicle.dof_labels`). ``H = 0`` at f = 0.
    """
    veh = _vehicle(vehicle)
    f = _freqs(freq)
    v = check_positive("speed", speed, allowed="a finite number > 0 (m/s)")
    M, C, K = veh.matrices()
    mag = veh.magnet_dof
    d = veh.magnet_offsets
    kp, cp = veh.primary_stiffness, veh.primary_damping
    out = np.zeros((veh.n_dof, f.size), dtype=complex)
    for i, fi in enumerate(f):
        w = 2 * math.pi * fi
        F = np.zeros(veh.n_dof, dtype=complex)
        F[mag] = (kp + 1j * w * cp) * np.exp(-1j * w * d / v)
        Y = np.linalg.solve(K - w * w * M + 1j * w * C, F)
        out[:, i] = -w * w * Y
    return out


def input_psd(spec: Spectrum, speed, freq, band=None) -> np.ndarray:
    """One-sided temporal PSD of the irregularity under a magnet, m^2/Hz (Eq. F.2).

    ``S_t(f) = S(2 pi f / v) 2 pi / v``, zero outside the wavelength ``band`` (m) (all
    frequencies when ``band`` is None) and at f = 0.
    """
    if not isinstance(spec, Spectrum):
        raise ParameterError("spectrum", type(spec).__name__, "a Spectrum")
    f = _freqs(freq)
    v = check_positive("speed", speed, allowed="a finite number > 0 (m/s)")
    omega = 2 * math.pi * f / v
    keep = f > 0
    if band is not None:
        lo, hi = check_band(band)
        keep &= (omega >= 2 * math.pi / hi) & (omega <= 2 * math.pi / lo)
    s = np.zeros(f.size)
    s[keep] = spec.psd(omega[keep]) * (2 * math.pi / v)
    return s


def carbody_acceleration_psd(vehicle, spec: Spectrum, speed, freq, band=None,
                             dof=None) -> np.ndarray:
    """One-sided PSD of the accelerations, ``|H(f)|^2 S_t(f)``, (m/s^2)^2/Hz (Eqs. F.1-F.2).

    Parameters
    ----------
    vehicle : Vehicle
    spec : Spectrum
    speed : float
        m/s.
    freq : array_like (n_freq,)
        Hz.
    band : (float, float), optional
        Wavelength band (m); zero outside. Default :func:`default_band` (vehicle, speed), the
        band a profile generated with the default covers.
    dof : int or sequence of int, optional
        DOF indices; default the car-body heave DOFs (:attr:`Vehicle.car_dof`).

    Returns
    -------
    ndarray (n_selected_dof, n_freq)
    """
    veh = _vehicle(vehicle)
    band = default_band(veh, speed) if band is None else band
    if dof is None:
        rows = veh.car_dof
    else:
        rows = np.atleast_1d(np.asarray(dof))
        if rows.dtype.kind not in "iu" or rows.ndim != 1 or np.any(rows < 0) \
                or np.any(rows >= veh.n_dof):
            raise ParameterError("dof", dof, f"DOF indices 0 .. {veh.n_dof - 1}")
    st = input_psd(spec, speed, freq, band)
    H = carbody_response(veh, freq, speed)[rows]
    return np.abs(H) ** 2 * st


def carbody_rms(vehicle, spec: Spectrum, speed, band=None, dof=None, *, weighting=None,
                n_freq: int = 4001) -> np.ndarray:
    """R.m.s. acceleration (m/s^2) of the selected DOFs: ``sqrt(integral |W|^2 S_a df)``.

    The integral of :func:`carbody_acceleration_psd` over the band's frequencies
    ``v / lambda_max .. v / lambda_min`` by the trapezoidal rule on ``n_freq`` points equally
    spaced in log f (relative error ~ 1e-6 for smooth |H|^2 S with n_freq = 4001; resonances
    sharper than the grid need more points).

    Parameters
    ----------
    weighting : {None, "Wk", "Wb", "Wd"}
        A frequency weighting: ISO 2631-1 Wk (:func:`maglevsim.comfort.wk_response`, gives
        a_w) or EN 12299 Wb / Wd (:mod:`maglevsim.comfort.en12299`). Imports scipy.
    """
    veh = _vehicle(vehicle)
    band = default_band(veh, speed) if band is None else band
    lo, hi = check_band(band)
    v = check_positive("speed", speed, allowed="a finite number > 0 (m/s)")
    if not isinstance(n_freq, int) or n_freq < 3:
        raise ParameterError("n_freq", n_freq, "an integer >= 3")
    f = np.geomspace(v / hi, v / lo, n_freq)
    s = carbody_acceleration_psd(veh, spec, v, f, band=(lo, hi), dof=dof)
    if weighting is not None:
        if weighting == "Wk":
            from ..comfort import wk_response

            s = s * np.abs(wk_response(f)) ** 2
        elif weighting in ("Wb", "Wd"):
            from ..comfort.en12299 import weighting_response

            s = s * np.abs(weighting_response(weighting, f)) ** 2
        else:
            raise ParameterError("weighting", weighting, "None, 'Wk', 'Wb' or 'Wd'")
    return np.sqrt(np.trapezoid(s, f, axis=-1))
