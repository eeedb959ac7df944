"""The guideway: a series of identical Bernoulli-Euler units by modal superposition.

Paper Eqs. 13-26, corrected as in DESIGN.md section 3. A unit is a simply supported single span
(length L) or a two-span continuous beam (length 2L, supports at 0, L, 2L). Deflection of a unit,
positive upward (m)::

    w(x, t) = sum_n q_n(t) phi_n(x),      integral_unit phi_n^2 dx = L            (Eq. 20)
    q_n'' + 2 zeta_n w_n q_n' + w_n^2 q_n = (1 / (m L)) sum_magnets F_ij phi_n(x_ij)   (Eq. 25)
    w_n = (lambda_n / L)^2 sqrt(EI / m)                                        (Eq. 26)

Mode shapes:

* single span: ``phi_n = sqrt(2) sin(n pi x / L)`` (Eq. 21);
* two-span, antisymmetric: ``phi = sin(k pi x / L)`` on [0, 2L] (Eq. 22);
* two-span, symmetric: ``phi = A [sin(lam s) - (sin lam / sinh lam) sinh(lam s)]`` with
  ``s = x / L`` on [0, L] and ``s = (2L - x) / L`` on [L, 2L], ``tan lam = tanh lam`` (Eqs. 23-24;
  the paper's first root 3.39 is a slip for 3.9266), A from the normalisation.

All modes of a unit are ordered by frequency.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import check_int
from . import params
from .params import DAMPING_MODELS, SPAN_TYPES

__all__ = ["Guideway", "ModalBasis", "tan_tanh_roots", "SPAN_TYPES", "DAMPING_MODELS"]

# mode kinds understood by the compiled kernels (solver/hooks.py shape_eval, solver/model.py)
KIND_SINE = 0  # A sin(lam x / L) over the whole unit
KIND_SYMMETRIC = 1  # two-span symmetric mode, mirrored about x = L
# user modal data (maglevsim.model.modal_data): the half-step table, or the slot's spline
KIND_TABLE = 2
#                where shapes are evaluated in place (single passages, accelerating motions)


def tan_tanh_roots(n: int) -> np.ndarray:
    """First ``n`` positive roots of ``tan(lam) = tanh(lam)`` (Eq. 24).

    >>> np.round(tan_tanh_roots(4), 6)
    array([ 3.926602,  7.068583, 10.210176, 13.351769])
    """
    check_int("n", n, 1)

    def f(lam: float) -> float:
        return np.sin(lam) - np.cos(lam) * np.tanh(lam)

    from scipy.optimize import brentq  # here: scipy.optimize takes 0.4 s to import

    return np.array([brentq(f, k * np.pi + 0.1, k * np.pi + 1.5, xtol=1e-15, rtol=1e-15)
                     for k in range(1, n + 1)])


def _rayleigh_coefficients(freqs, ratios) -> tuple[float, float]:
    """``(a0, a1)`` of ``zeta(w) = a0 / (2 w) + a1 w / 2`` through two (f, zeta) pairs."""
    w1, w2 = (2 * np.pi * float(f) for f in freqs)
    z1, z2 = (float(z) for z in ratios)
    a = np.array([[0.5 / w1, 0.5 * w1], [0.5 / w2, 0.5 * w2]])
    a0, a1 = np.linalg.solve(a, np.array([z1, z2]))
    return float(a0), float(a1)


def _extra_damping(gw, w: np.ndarray) -> np.ndarray:
    """zeta_n of the Rayleigh and table models at the circular frequencies ``w``."""
    if gw.damping_model == "table":
        return np.array(gw.damping_table[:w.size], dtype=float)
    a0, a1 = _rayleigh_coefficients(gw.rayleigh_frequencies, gw.rayleigh_ratios)
    return a0 / (2.0 * w) + a1 * w / 2.0


def _check_damping(gw) -> None:
    """The fields of the Rayleigh and table models go with their model, and give zeta in
    [0, 1) for every retained mode (a ParameterError naming the field otherwise)."""
    from ..errors import ParameterError

    model = gw.damping_model
    for name, owner in (("rayleigh_frequencies", "rayleigh"), ("rayleigh_ratios", "rayleigh"),
                        ("damping_table", "table")):
        value = getattr(gw, name)
        if value is not None and model != owner:
            raise ParameterError(name, list(value), f"no value unless damping_model = "
                                 f"{owner!r} (it is {model!r})")
        if value is None and model == owner:
            raise ParameterError(name, None, params.GUIDEWAY[name].allowed
                                 + f" (required by damping_model = {owner!r})")
    if model == "table":
        tab = gw.damping_table
        if len(tab) < gw.n_modes:
            raise ParameterError("damping_table", list(tab), f"at least n_modes = "
                                 f"{gw.n_modes} values (one per retained mode)")
        for i, z in enumerate(tab):
            if not 0.0 <= z < 1.0:
                raise ParameterError(f"damping_table[{i}]", z, "a damping ratio in [0, 1)")
    if model == "rayleigh":
        f, z = gw.rayleigh_frequencies, gw.rayleigh_ratios
        if len(f) != 2 or f[0] <= 0 or f[1] <= 0 or f[0] == f[1]:
            raise ParameterError("rayleigh_frequencies", list(f),
                                 params.GUIDEWAY["rayleigh_frequencies"].allowed)
        if len(z) != 2 or not all(0.0 <= r < 1.0 for r in z):
            raise ParameterError("rayleigh_ratios", list(z),
                                 params.GUIDEWAY["rayleigh_ratios"].allowed)
        zeta = gw.modes.damping_ratio
        bad = np.flatnonzero((zeta < 0) | (zeta >= 1))
        if bad.size:
            n = int(bad[0])
            raise ParameterError("rayleigh_ratios", list(z), f"ratios that give every retained "
                                 f"mode a damping ratio in [0, 1): mode {n + 1} "
                                 f"({gw.modes.freq[n]:.4g} Hz) gets {zeta[n]:.4g}")


def _sinh_ratio(lam: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sinh(lam s) / sinh(lam)`` and ``cosh(lam s) / sinh(lam)`` without overflow (s <= ~1)."""
    den = 1.0 - np.exp(-2.0 * lam)
    a = np.exp(lam * (s - 1.0))
    b = np.exp(-lam * (s + 1.0))
    return (a - b) / den, (a + b) / den


@dataclass(frozen=True)
class ModalBasis:
    """Frequencies and shape descriptors of a unit's retained modes, ordered by frequency.

    Attributes
    ----------
    kind : ndarray of int, (n_modes,)
        ``0``: ``A sin(lam x / L)``; ``1``: two-span symmetric mode.
    lam : ndarray, (n_modes,)
        Eigenvalue lambda_n (dimensionless, referred to the span length L).
    amp : ndarray, (n_modes,)
        Normalising amplitude A, so that integral over the unit of phi^2 = L.
    freq_rad : ndarray, (n_modes,)
        Circular frequencies w_n, rad/s.
    damping_ratio : ndarray, (n_modes,)
        Modal damping ratios zeta_n.
    """

    kind: np.ndarray
    lam: np.ndarray
    amp: np.ndarray
    freq_rad: np.ndarray
    damping_ratio: np.ndarray

    @property
    def freq(self) -> np.ndarray:
        """Natural frequencies, Hz."""
        return self.freq_rad / (2 * np.pi)


@dataclass(frozen=True)
class Guideway:
    """A series of identical guideway units.

    Parameters
    ----------
    span_type : {"single", "two-span"}
        Simply supported single span (unit length L) or two-span continuous beam (2L).
    span_length : float
        Span length L, m.
    bending_stiffness : float
        EI, N m^2.
    mass_per_length : float
        m, kg/m.
    n_modes : int
        Number of retained modes per unit (>= 1, default 10).
    damping_ratio : float
        Modal damping ratio (default 0.03). With ``damping_model="viscous"`` it is the ratio of
        the first mode, and ``zeta_n = zeta_1 w_1 / w_n`` (constant viscous C, Eq. 26).
    damping_model : {"modal", "viscous", "rayleigh", "table"}
        Constant zeta for every mode (default, Table 1), the paper's constant viscous C,
        Rayleigh damping ``C = a0 M + a1 K`` (``zeta_n = a0 / (2 w_n) + a1 w_n / 2``, a0 and a1
        from ``rayleigh_ratios`` at ``rayleigh_frequencies``; e.g. Chopra, "Dynamics of
        structures", section 11.4) or the per-mode ``damping_table``; ``damping_ratio`` is not
        used by the last two.
    rayleigh_frequencies : tuple of float, optional
        Two distinct frequencies f_i, Hz (``damping_model="rayleigh"`` only).
    rayleigh_ratios : tuple of float, optional
        The damping ratios zeta_i at them, each in [0, 1).
    damping_table : tuple of float, optional
        Damping ratio of each retained mode in frequency order (at least ``n_modes`` values,
        the first ``n_modes`` used; ``damping_model="table"`` only).
    """

    span_length: float
    bending_stiffness: float
    mass_per_length: float
    span_type: str = "single"
    n_modes: int = 10
    damping_ratio: float = 0.03
    damping_model: str = "modal"
    rayleigh_frequencies: tuple[float, ...] | None = None
    rayleigh_ratios: tuple[float, ...] | None = None
    damping_table: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        params.check_fields(self, params.GUIDEWAY)  # the table maglevsim.model.params.GUIDEWAY
        _check_damping(self)

    # ------------------------------------------------------------------ scalars
    @property
    def unit_length(self) -> float:
        """Length of one unit, m (L or 2L)."""
        return self.span_length * (2.0 if self.span_type == "two-span" else 1.0)

    @property
    def n_spans(self) -> int:
        """Spans per unit (1 or 2)."""
        return 2 if self.span_type == "two-span" else 1

    @property
    def critical_speed(self) -> float:
        """First critical speed ``v_c = (pi / L) sqrt(EI / m)``, m/s (``= 2 f_1 L``)."""
        return float(np.pi / self.span_length
                     * np.sqrt(self.bending_stiffness / self.mass_per_length))

    @property
    def first_frequency_rad(self) -> float:
        """Fundamental frequency of a single span, ``(pi / L)^2 sqrt(EI / m)``, rad/s."""
        return float((np.pi / self.span_length) ** 2
                     * np.sqrt(self.bending_stiffness / self.mass_per_length))

    def static_midspan_deflection(self, weight: float) -> float:
        """``y_m = W L^3 / (48 EI)``: midspan deflection of one simple span under ``weight`` (m).

        The paper normalises deflections of single and two-span guideways alike by it.
        """
        return weight * self.span_length**3 / (48.0 * self.bending_stiffness)

    @property
    def observation_points(self) -> np.ndarray:
        """Default observation points xi = x / L: midspan of each span of the unit."""
        return np.arange(self.n_spans) + 0.5

    # ------------------------------------------------------------------ modes
    @cached_property
    def modes(self) -> ModalBasis:
        """The retained modes, ordered by frequency."""
        n = self.n_modes
        if self.span_type == "single":
            kind = np.full(n, KIND_SINE)
            lam = np.pi * np.arange(1, n + 1)
            amp = np.full(n, np.sqrt(2.0))
        else:
            anti = np.pi * np.arange(1, n + 1)
            sym = tan_tanh_roots(n)
            lam_all = np.concatenate([anti, sym])
            kind_all = np.concatenate([np.full(n, KIND_SINE), np.full(n, KIND_SYMMETRIC)])
            order = np.argsort(lam_all, kind="stable")[:n]
            lam, kind = lam_all[order], kind_all[order]
            amp = np.ones(n)
            for i in np.flatnonzero(kind == KIND_SYMMETRIC):
                amp[i] = 1.0 / np.sqrt(self._symmetric_norm(lam[i]))
        w = (lam / self.span_length) ** 2 * np.sqrt(self.bending_stiffness / self.mass_per_length)
        if self.damping_model == "modal":
            zeta = np.full(n, float(self.damping_ratio))
        elif self.damping_model == "viscous":
            zeta = self.damping_ratio * w[0] / w
        else:
            zeta = _extra_damping(self, w)
        return ModalBasis(kind=kind.astype(np.int64), lam=lam, amp=amp, freq_rad=w,
                          damping_ratio=zeta)

    @staticmethod
    def _symmetric_norm(lam: float) -> float:
        """``(1/L) integral_0^2L (sin lam s - r sinh lam s)^2 dx`` for the unit-amplitude mode."""
        s = np.linspace(0.0, 1.0, 4001)
        sh, _ = _sinh_ratio(np.asarray(lam), s)
        f = (np.sin(lam * s) - np.sin(lam) * sh) ** 2
        from scipy.integrate import simpson

        return 2.0 * float(simpson(f, x=s))

    def shapes(self, x: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Mode shapes and their slopes at positions ``x`` within a unit.

        Parameters
        ----------
        x : array_like, m
            Positions measured from the unit's start, in ``[0, unit_length]``.

        Returns
        -------
        phi : ndarray, (n_modes, len(x))
            Shapes (dimensionless).
        dphi : ndarray, (n_modes, len(x))
            Slopes d phi / dx, 1/m.
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        md = self.modes
        L = self.span_length
        phi = np.empty((md.lam.size, x.size))
        dphi = np.empty_like(phi)
        for i, (k, lam, a) in enumerate(zip(md.kind, md.lam, md.amp, strict=True)):
            if k == KIND_SINE:
                phi[i] = a * np.sin(lam * x / L)
                dphi[i] = a * lam / L * np.cos(lam * x / L)
            else:
                right = x > L
                s = np.where(right, (2 * L - x) / L, x / L)
                sgn = np.where(right, -1.0, 1.0)
                sh, ch = _sinh_ratio(np.asarray(lam), s)
                phi[i] = a * (np.sin(lam * s) - np.sin(lam) * sh)
                dphi[i] = sgn * a * lam / L * (np.cos(lam * s) - np.sin(lam) * ch)
        return phi, dphi

    def deflection(self, q: np.ndarray, x: np.ndarray | float) -> np.ndarray:
        """Deflection ``w(x) = sum_n q_n phi_n(x)`` (Eq. 20), m.

        Parameters
        ----------
        q : ndarray, (n_modes,) or (n_modes, n_time)
            Modal coordinates, m.
        x : array_like, m
            Positions within the unit.

        Returns
        -------
        ndarray, (len(x),) or (len(x), n_time)
        """
        phi, _ = self.shapes(x)
        return phi.T @ np.asarray(q)

    def static_deflection(self, x: np.ndarray | float, load_at: float, force: float) -> np.ndarray:
        """Static deflection of a unit under one point force by the modal series, m.

        ``w(x) = sum_n F phi_n(a) phi_n(x) / (m L w_n^2)``; ``force`` upward positive, N.
        """
        md = self.modes
        pa, _ = self.shapes(load_at)
        px, _ = self.shapes(x)
        k_modal = self.mass_per_length * self.span_length * md.freq_rad**2
        return (px.T @ (force * pa[:, 0] / k_modal))
