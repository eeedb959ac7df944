"""Beam theory of one guideway unit: mode-shape derivatives and exact static influence lines.

Sign conventions (used by all of :mod:`maglevsim.bridge`):

* deflection ``w`` positive **upward** (as everywhere in maglevsim), slope ``w' = dw/dx``;
* bending moment ``M`` **sagging positive**. The beam-theory formula ``M = -EI w''`` holds for a
  deflection measured downward; with maglevsim's upward ``w`` it reads ``M = EI w''``;
* shear ``V = dM/dx = EI w'''`` (the textbook ``V = -EI w'''`` with downward ``w``);
* support reactions positive **upward** (the force of the support on the beam); the reaction of
  a support at ``x_k`` is the jump of the shear there, ``R_k = V(x_k+) - V(x_k-)`` (``V = 0``
  beyond the ends);
* point loads ``F`` positive upward, like ``Result.magnet_force`` (a magnet pulls the guideway
  down: ``F < 0`` at rest).

Mode shapes are those of :mod:`maglevsim.model.guideway` (paper Eqs. 21-24): ``phi = A sin(lam
x/L)``
and, for the symmetric two-span modes, ``phi = A [sin(lam s) - sin(lam) sinh(lam s)/sinh(lam)]``
with ``s = x/L`` on the left span and ``s = (2L - x)/L`` on the right one. Their derivatives
are closed forms (d/dx = sgn/L d/ds with ``sgn = -1`` on the right span).

Static influence lines are the textbook closed forms: a simply supported beam of length ``l``
under a downward point load ``P`` at ``a`` (``b = l - a``), e.g. Timoshenko & Young,
"Elements of strength of materials" (1968), Table of beam deflections::

    R_0 = P b / l,   R_l = P a / l,   M(x) = R_0 x - P <x - a>,   V(x) = R_0 - P H(x - a)
    w_down(x) = P b x (l^2 - b^2 - x^2) / (6 l EI)                  (x <= a)

and the two-span continuous beam (supports 0, L, 2L) as the simply supported beam of length
2L with the middle reaction ``R_1`` as a redundant, from ``w(L) = 0``:
``R_1 = w_down(L; P at a) / (L^3 / (6 EI))``. Under a load at midspan of one span this gives the
textbook ``R_1 = 11/16 P`` and end reactions ``13/32 P`` and ``-3/32 P``.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError, Shown
from ..model.guideway import KIND_SINE, KIND_TABLE, _sinh_ratio

__all__ = ["QUANTITIES", "shape_derivatives", "support_positions", "static_influence",
           "static_reactions", "modal_stiffness"]

#: the quantities along the unit, their derivative order and units
QUANTITIES: dict[str, tuple[int, str]] = {
    "deflection": (0, "m"),
    "slope": (1, "rad"),
    "moment": (2, "N m"),
    "shear": (3, "N"),
}


def support_positions(guideway) -> np.ndarray:
    """Positions of the unit's supports, m: ``[0, L]`` or ``[0, L, 2L]``."""
    return np.arange(guideway.n_spans + 1) * float(guideway.span_length)


def shape_derivatives(guideway, x, order: int, *, n_modes: int | None = None,
                      side: int = -1) -> np.ndarray:
    """``d^order phi_n / dx^order`` of the first ``n_modes`` modes at local positions ``x``.

    Parameters
    ----------
    guideway : Guideway
    x : array_like
        Positions within the unit, m (outside ``[0, unit_length]`` the shapes are 0).
    order : {0, 1, 2, 3}
        Derivative order (units 1, 1/m, 1/m^2, 1/m^3).
    n_modes : int, optional
        Leading modes to use (default all retained ones).
    side : {-1, +1}
        At the middle support of a two-span unit (``x == L``), the span whose one-sided value
        is returned (-1: left, +1: right); matters for the odd derivatives of symmetric modes.

    Returns
    -------
    ndarray, (n_modes, len(x))
    """
    md = guideway.modes
    if int(np.max(md.kind)) >= KIND_TABLE:  # maglevsim.model.modal_data: no closed-form derivatives
        raise ParameterError("guideway", Shown("<ModalGuideway>"), "a guideway with built-in "
                             "modes (not yet: bridge quantities of user modal data)")
    n = md.lam.size if n_modes is None else int(n_modes)
    L = float(guideway.span_length)
    x = np.atleast_1d(np.asarray(x, dtype=float))
    inside = (x >= 0.0) & (x <= guideway.unit_length)
    out = np.zeros((n, x.size))
    for i in range(n):
        k, lam, a = int(md.kind[i]), float(md.lam[i]), float(md.amp[i])
        c = a * (lam / L) ** order
        if k == KIND_SINE:
            arg = lam * x / L
            val = (np.sin(arg), np.cos(arg), -np.sin(arg), -np.cos(arg))[order]
        else:
            right = (x > L) | ((x == L) & (side > 0))
            s = np.where(right, (2 * L - x) / L, x / L)
            sh, ch = _sinh_ratio(np.asarray(lam), np.clip(s, 0.0, 1.0))
            r = np.sin(lam)
            even = (np.sin(lam * s) - r * sh, -np.sin(lam * s) - r * sh)
            odd = (np.cos(lam * s) - r * ch, -np.cos(lam * s) - r * ch)
            val = even[order // 2] if order % 2 == 0 else np.where(right, -1.0, 1.0) * odd[
                order // 2]
        out[i] = np.where(inside, c * val, 0.0)
    return out


def modal_stiffness(guideway, n_modes: int | None = None) -> np.ndarray:
    """Generalised stiffness ``m L w_n^2`` of the leading modes, N/m (Eq. 25 with Eq. 20)."""
    md = guideway.modes
    n = md.lam.size if n_modes is None else int(n_modes)
    return guideway.mass_per_length * guideway.span_length * md.freq_rad[:n] ** 2


def _simple(l: float, ei: float, x: np.ndarray, a: np.ndarray, quantity: str) -> np.ndarray:
    """Simply supported beam ``[0, l]``, unit downward load at ``a``: ``quantity`` at ``x``
    in maglevsim's signs (w up, M sagging, V = dM/dx); arrays broadcast, (n_x, n_a)."""
    x = np.asarray(x, dtype=float)[:, None]
    a = np.asarray(a, dtype=float)[None, :]
    b = l - a
    left = x <= a
    if quantity == "moment":
        return np.where(left, b * x / l, a * (l - x) / l)
    if quantity == "shear":
        return np.where(left, b / l, -a / l)
    # downward deflection and its slope; the mirrored branch for x > a
    xr = l - x
    if quantity == "deflection":
        wd = np.where(left, b * x * (l * l - b * b - x * x), a * xr * (l * l - a * a - xr * xr))
        return -wd / (6.0 * l * ei)
    if quantity == "slope":
        dl = b * (l * l - b * b - 3 * x * x)
        dr = -a * (l * l - a * a - 3 * xr * xr)
        return -np.where(left, dl, dr) / (6.0 * l * ei)
    raise ValueError(quantity)  # pragma: no cover - callers pass QUANTITIES keys


def _middle_reaction(L: float, a: np.ndarray) -> np.ndarray:
    """Two-span beam: upward middle reaction under a unit downward load at ``a`` (1)."""
    l = 2.0 * L
    # the simple beam of 2L: downward deflection at L over the flexibility at L (L^3 / 6EI)
    wd = -_simple(l, 1.0, np.array([L]), a, "deflection")[0]
    return wd / (L**3 / 6.0)


def static_influence(guideway, x, a, quantity: str) -> np.ndarray:
    """Exact static ``quantity`` at ``x`` under a unit **upward** point load at ``a``.

    Parameters
    ----------
    guideway : Guideway
    x, a : array_like
        Evaluation and load positions within the unit, m. Loads outside ``[0, unit_length]``
        give 0.
    quantity : {"deflection", "slope", "moment", "shear"}

    Returns
    -------
    ndarray, (len(x), len(a))
        Per newton of load: m/N, 1/N, m (N m/N), 1 (N/N). For a shear at the middle support of a
        two-span unit, the left-span value.
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    a = np.atleast_1d(np.asarray(a, dtype=float))
    ei = float(guideway.bending_stiffness)
    lu = float(guideway.unit_length)
    on = (a >= 0.0) & (a <= lu)
    ac = np.clip(a, 0.0, lu)
    g = _simple(lu, ei, x, ac, quantity)
    if guideway.n_spans == 2:
        L = float(guideway.span_length)
        r1 = _middle_reaction(L, ac)  # upward, per unit downward load
        g = g - _simple(lu, ei, x, np.array([L]), quantity) * r1[None, :]
    return -np.where(on[None, :], g, 0.0)  # upward load = minus the downward one


def static_reactions(guideway, a) -> np.ndarray:
    """Exact static support reactions (upward) under a unit **upward** point load at ``a``.

    Returns
    -------
    ndarray, (n_supports, len(a))
        Per newton (dimensionless); every column sums to -1 for a load on the unit.
    """
    a = np.atleast_1d(np.asarray(a, dtype=float))
    lu = float(guideway.unit_length)
    on = (a >= 0.0) & (a <= lu)
    ac = np.clip(a, 0.0, lu)
    if guideway.n_spans == 1:
        r = np.stack([(lu - ac) / lu, ac / lu])
    else:
        L = float(guideway.span_length)
        r1 = _middle_reaction(L, ac)
        # ends from the simple beam of 2L with the load and -r1 at L
        r0 = (lu - ac) / lu - 0.5 * r1
        r2 = ac / lu - 0.5 * r1
        r = np.stack([r0, r1, r2])
    return -np.where(on[None, :], r, 0.0)
