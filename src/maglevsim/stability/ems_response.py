"""The linearised EMS system driven by a guideway irregularity: input matrices and the
harmonic frequency response.

The irregularity ``r(x)`` under magnet ``m`` enters the gap exactly as the guideway's
deflection does (:mod:`maglevsim.model.ems`, Eq. G1: ``delta = delta_ref + u - y_p`` with
``u = w + r``; :mod:`maglevsim.stability.ems`, L1 with ``Phi q`` -> ``Phi q + r``), and its time
derivative ``r'_m = v dr/dx`` enters the gap rate. So near the equilibrium

.. math:: z' = A (z - z_0) + B_r\\, r + B_{\\dot r}\\, \\dot r                       (R1)

where ``B_r`` and ``B_rdot`` (n x n_magnets) are the columns of the state matrix for the gap
and the gap rate with ``Phi`` replaced by the identity (written out by :func:`input_matrices`
from L2-L7: the force ``dF = k_F di - k_D d(delta)`` in the vehicle rows and, on a flexible
guideway, the modal rows; the controller rows through the gap error and the rate).

For a harmonic ``r(x) = a cos(2 pi x / lambda)`` passed at constant speed ``v`` the magnets,
at ``x_m = v t - s_m`` (``s_m`` their offsets behind the front magnet), see
``r_m(t) = Re(a e^{-i k s_m} e^{i w t})`` with ``k = 2 pi / lambda``, ``w = k v``; the steady
response of the stable linear system (R1) is ``Re(Z e^{i w t})`` with

.. math:: Z = (i w I - A)^{-1} (B_r + i w B_{\\dot r}) R,\\quad R_m = a e^{-i k s_m}  (R2)

(:func:`harmonic_response`): the gap deviation ``R - P Y`` (rigid guideway) and the
accelerations ``-w^2 Y``. numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .ems import LinearSystem, _law

__all__ = ["input_matrices", "harmonic_response", "HarmonicResponse"]


def input_matrices(lin: LinearSystem) -> tuple[np.ndarray, np.ndarray]:
    """``(B_r, B_rdot)``, each (n_states, n_magnets): Eq. (R1)."""
    parts = lin.parts
    nd, nq, nmag = parts.nd, parts.nq, parts.nmag
    n = lin.n_states
    mg, ct = parts.magnet, parts.controller
    ce = float(mg.coefficient)  # type: ignore[attr-defined]
    d0 = float(mg.nominal_gap)  # type: ignore[attr-defined]
    F0, i0 = lin.forces, lin.i0
    kD = 2.0 * F0 / d0
    P, Phi = parts.P, parts.Phi
    Br = np.zeros((n, nmag))
    Brd = np.zeros((n, nmag))
    V = slice(nd, 2 * nd)
    QD = slice(2 * nd + nq, 2 * nd + 2 * nq)
    k = 2 * nd + 2 * nq
    Ii = slice(k, k + nmag)
    eye = np.eye(nmag)
    # dF = -kD d(delta) with d(delta) = dr: on the magnets (up) and on the guideway (down)
    Br[V] = -np.linalg.solve(parts.M, P.T @ np.diag(kD))
    if nq:
        Br[QD] = parts.inv_mL * Phi.T @ np.diag(kD)
    gap_rate = ct.rate == "gap"  # type: ignore[attr-defined]
    if _law(ct) == "pd":
        a = ct.current_gain * d0 / (2.0 * ce)  # type: ignore[attr-defined]
        Br[Ii] = a * ct.kp * eye  # type: ignore[attr-defined]
        Brd[Ii] = (a * ct.kd if gap_rate else 0.0) * eye + np.diag(i0 / d0)  # type: ignore[attr-defined]
    else:
        S, Rf = slice(k + nmag, k + 2 * nmag), slice(k + 2 * nmag, k + 3 * nmag)
        tc, tf = ct.current_lag, ct.derivative_filter  # type: ignore[attr-defined]
        Br[Ii] = ct.kp / tc * eye  # type: ignore[attr-defined]
        Br[S] = eye
        if gap_rate:
            Brd[Rf] = eye / tf
    return Br, Brd


@dataclass(frozen=True)
class HarmonicResponse:
    """Complex amplitudes of the steady response to a harmonic irregularity (Eq. R2).

    Attributes
    ----------
    frequency : float
        ``w / (2 pi) = v / lambda``, Hz.
    state : ndarray of complex, (n_states,)
        ``Z``.
    gap : ndarray of complex, (n_magnets,)
        Gap deviation ``delta - delta0``, m.
    acceleration : ndarray of complex, (n_dof,)
        Vehicle accelerations ``-w^2 Y``, m/s^2 (rad/s^2 for pitch).
    """

    frequency: float
    state: np.ndarray
    gap: np.ndarray
    acceleration: np.ndarray


def harmonic_response(lin: LinearSystem, speed: float, amplitude: float,
                      wavelength: float) -> HarmonicResponse:
    """The steady response of ``lin`` to ``r(x) = amplitude cos(2 pi x / wavelength)`` passed
    at ``speed`` (m/s; amplitude and wavelength in m): Eq. (R2). Meaningful for a stable
    ``lin`` (every eigenvalue in the left half-plane)."""
    parts = lin.parts
    veh = parts.vehicle
    k = 2.0 * np.pi / float(wavelength)
    w = k * float(speed)
    R = float(amplitude) * np.exp(-1j * k * np.asarray(veh.magnet_offsets, dtype=float))
    Br, Brd = input_matrices(lin)
    n = lin.n_states
    Z = np.linalg.solve(1j * w * np.eye(n) - lin.A, (Br + 1j * w * Brd) @ R)
    nd, nq = parts.nd, parts.nq
    Y = Z[:nd]
    gap = R + parts.Phi @ Z[2 * nd:2 * nd + nq] - parts.P @ Y
    return HarmonicResponse(frequency=w / (2.0 * np.pi), state=Z, gap=gap,
                            acceleration=-(w**2) * Y)
