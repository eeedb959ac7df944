"""The vehicle: M cars x N magnets on primary and secondary suspensions (paper Eqs. 1-4, 11-12).

The matrices are assembled from the dimensional equations (DESIGN.md section 2), element by
element, not copied from the paper's nondimensional Eq. 12 (which carries typos: a stray factor 2
in K21, ``alpha_k = k_v / c_s``, missing ``1/N`` on the intercar terms).

Degrees of freedom, all vertical displacements positive upward (m), pitch positive nose-up (rad):

* heave only (the paper's model, default): ``[y_s1 .. y_sM, y_p11 .. y_p1N, .., y_pMN]``
* with pitch: ``[y_s1 .. y_sM, th_1 .. th_M, y_p11 .. y_pMN]``

Equations of motion (heave only, DESIGN.md section 2)::

    m_s y_si'' = - sum_j [k_s (y_si - y_pij) + c_s (y_si' - y_pij')]
                 - sum_(k = i +- 1) [k_v (y_si - y_sk) + c_v (y_si' - y_sk')] - m_s g
    m_p y_pij'' = k_s (y_si - y_pij) + c_s (y_si' - y_pij') - F_ij - m_p g
    F_ij = k_p (y_pij - u_ij) + c_p (y_pij' - du_ij/dt)

which, with the primary spring's ground side moved to the right-hand side, reads
``M y'' + C y' + K y = f_g + B_k u + B_c u'`` (:meth:`Vehicle.matrices`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import ParameterError
from . import params

__all__ = ["Vehicle", "GRAVITY"]

GRAVITY = 9.81
"""Acceleration of gravity used throughout, m/s^2 (the paper's value is not stated)."""


@dataclass(frozen=True)
class Vehicle:
    """A train of ``n_cars`` rigid car bodies, each on ``n_magnets`` magnets.

    Parameters
    ----------
    n_cars : int
        Number of cars M (>= 1).
    n_magnets : int
        Number of magnets N per car (>= 1).
    car_length : float
        Car length l, m.
    car_body_mass : float
        Car-body mass m_s, kg.
    magnet_mass : float
        Mass m_p of one magnet, kg.
    primary_stiffness, primary_damping : float
        Magnetic (primary) suspension k_p (N/m) and c_p (N s/m), per magnet.
    secondary_stiffness, secondary_damping : float
        Secondary suspension k_s (N/m) and c_s (N s/m), per magnet.
    intercar_stiffness, intercar_damping : float
        k_v (N/m) and c_v (N s/m) between adjacent cars (centres in heave-only, ends with pitch).
    magnet_positions : tuple of float, optional
        Distance of each magnet's centre behind its car's front, m, each in ``[0, car_length]``,
        no two equal (two magnets cannot share a point). Default: spread evenly,
        ``(j - 1/2) l / N``.
    pitch : bool
        Add the pitch of each car body (not in the paper's equations). Default False.
    pitch_inertia : float, optional
        Car-body pitch inertia J_s, kg m^2; default that of a uniform body, ``m_s l^2 / 12``.
    car_gap : float
        Distance between the rear of one car and the front of the next, m (default 0).
    """

    car_body_mass: float
    magnet_mass: float
    primary_stiffness: float
    primary_damping: float
    secondary_stiffness: float
    secondary_damping: float
    intercar_stiffness: float = 0.0
    intercar_damping: float = 0.0
    n_cars: int = 1
    n_magnets: int = 1
    car_length: float = 25.0
    magnet_positions: tuple[float, ...] | None = None
    pitch: bool = False
    pitch_inertia: float | None = None
    car_gap: float = 0.0
    _positions: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # types and ranges: the table maglevsim.model.params.VEHICLE; here only what relates fields
        params.check_fields(self, params.VEHICLE)
        if self.magnet_positions is None:
            n, l = self.n_magnets, self.car_length
            pos = tuple((j + 0.5) * l / n for j in range(n))
        else:
            pos = self.magnet_positions  # a tuple of floats (check_fields)
            if len(pos) != self.n_magnets:
                raise ParameterError("magnet_positions", list(pos),
                                     f"one position per magnet (n_magnets={self.n_magnets})")
            for p in pos:
                if p < 0.0 or p > self.car_length:
                    raise ParameterError("magnet_positions", list(pos),
                                         f"positions in [0, car_length={self.car_length:g}] m")
            if len(set(pos)) != len(pos):
                raise ParameterError("magnet_positions", list(pos),
                                     "distinct positions, one per magnet (two magnets cannot "
                                     "share a point)")
        object.__setattr__(self, "_positions", pos)

    # ------------------------------------------------------------------ layout
    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom, ``M (1 + pitch) + M N``."""
        return self.n_cars * (2 if self.pitch else 1) + self.n_cars * self.n_magnets

    @property
    def positions_in_car(self) -> np.ndarray:
        """Magnet distances behind the front of their car, m, shape (n_magnets,)."""
        return np.array(self._positions)

    @property
    def car_dof(self) -> np.ndarray:
        """Indices of the car-body heave DOFs, shape (n_cars,)."""
        return np.arange(self.n_cars)

    @property
    def pitch_dof(self) -> np.ndarray:
        """Indices of the pitch DOFs, shape (n_cars,) (empty without pitch)."""
        if not self.pitch:
            return np.arange(0)
        return np.arange(self.n_cars, 2 * self.n_cars)

    @property
    def magnet_dof(self) -> np.ndarray:
        """Indices of the magnet DOFs, car-major, shape (n_cars * n_magnets,)."""
        start = self.n_cars * (2 if self.pitch else 1)
        return np.arange(start, start + self.n_cars * self.n_magnets)

    @property
    def dof_labels(self) -> list[str]:
        """Labels ``car{i}`` / ``pitch{i}`` / ``magnet{i}.{j}`` (1-based) in DOF order."""
        labels = [f"car{i + 1}" for i in range(self.n_cars)]
        if self.pitch:
            labels += [f"pitch{i + 1}" for i in range(self.n_cars)]
        labels += [f"magnet{i + 1}.{j + 1}" for i in range(self.n_cars)
                   for j in range(self.n_magnets)]
        return labels

    @property
    def n_magnets_total(self) -> int:
        """M N."""
        return self.n_cars * self.n_magnets

    @property
    def magnet_offsets(self) -> np.ndarray:
        """Distance d_ij of each magnet behind the vehicle's front magnet, m, shape (M N,).

        Magnet (i, j) is at ``x_ij(t) = x_0 + v t - d_ij`` (DESIGN.md section 2).
        """
        pitch = self.car_length + self.car_gap
        d = np.array([i * pitch + p for i in range(self.n_cars) for p in self._positions])
        return d - d.min()

    @property
    def length_loaded(self) -> float:
        """Distance from the front magnet to the rear magnet, m."""
        return float(self.magnet_offsets.max())

    @property
    def total_mass(self) -> float:
        """Mass of the whole vehicle, kg."""
        return self.n_cars * (self.car_body_mass + self.n_magnets * self.magnet_mass)

    @property
    def weight(self) -> float:
        """Weight W of the whole vehicle, N."""
        return self.total_mass * GRAVITY

    @property
    def _inertia(self) -> float:
        if self.pitch_inertia is not None:
            return float(self.pitch_inertia)
        return self.car_body_mass * self.car_length**2 / 12.0

    # ------------------------------------------------------------------ matrices
    def _attach(self, car: int, lever: float) -> np.ndarray:
        """Row vector: displacement of the car-body point ``lever`` m ahead of its centre."""
        e = np.zeros(self.n_dof)
        e[car] = 1.0
        if self.pitch:
            e[self.n_cars + car] = lever
        return e

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mass, damping and stiffness matrices ``(M, C, K)``, each (n_dof, n_dof).

        K and C include the primary suspension's own terms (``k_p``, ``c_p`` on each magnet's
        diagonal); the guideway then enters only through the right-hand side (Eq. 11).
        Assembled once per vehicle; each call returns fresh copies.
        """
        m, c, k = self._matrices
        return m.copy(), c.copy(), k.copy()

    @cached_property
    def _matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = self.n_dof
        M = np.zeros((n, n))
        K = np.zeros((n, n))
        C = np.zeros((n, n))
        M[self.car_dof, self.car_dof] = self.car_body_mass
        if self.pitch:
            M[self.pitch_dof, self.pitch_dof] = self._inertia
        mag = self.magnet_dof
        M[mag, mag] = self.magnet_mass
        half = 0.5 * self.car_length
        levers = half - self.positions_in_car  # ahead of the car centre
        for i in range(self.n_cars):
            for j in range(self.n_magnets):
                e = self._attach(i, levers[j])
                e[mag[i * self.n_magnets + j]] -= 1.0
                K += self.secondary_stiffness * np.outer(e, e)
                C += self.secondary_damping * np.outer(e, e)
        for i in range(self.n_cars - 1):
            if self.pitch:
                e = self._attach(i, -half) - self._attach(i + 1, half)
            else:
                e = self._attach(i, 0.0) - self._attach(i + 1, 0.0)
            K += self.intercar_stiffness * np.outer(e, e)
            C += self.intercar_damping * np.outer(e, e)
        K[mag, mag] += self.primary_stiffness
        C[mag, mag] += self.primary_damping
        return M, C, K

    def gravity_load(self) -> np.ndarray:
        """Gravity load vector f_g, N (``-m g`` on heave DOFs, 0 on pitch), shape (n_dof,)."""
        f = np.zeros(self.n_dof)
        f[self.car_dof] = -self.car_body_mass * GRAVITY
        f[self.magnet_dof] = -self.magnet_mass * GRAVITY
        return f

    def static_equilibrium(self) -> np.ndarray:
        """Displacements at rest on a rigid guideway, ``K y = f_g``, m, shape (n_dof,)."""
        _, _, K = self.matrices()
        return np.linalg.solve(K, self.gravity_load())

    def static_magnet_forces(self) -> np.ndarray:
        """Force F_ij of each magnet on a rigid guideway at rest, N (negative: downward), (M N,).

        Heave only with equal magnets this is ``-(m_s / N + m_p) g`` for every magnet.
        """
        y = self.static_equilibrium()
        return self.primary_stiffness * y[self.magnet_dof]

    def uncoupled_frequencies(self) -> dict[str, float]:
        """The paper's Eq. 5: ``omega_p``, ``zeta_p``, ``omega_s``, ``zeta_s`` (rad/s, -)."""
        wp = np.sqrt(self.primary_stiffness / self.magnet_mass)
        ws = np.sqrt(self.n_magnets * self.secondary_stiffness / self.car_body_mass)
        return {
            "omega_p": float(wp),
            "zeta_p": float(self.primary_damping / (2 * self.magnet_mass * wp)),
            "omega_s": float(ws),
            "zeta_s": float(self.n_magnets * self.secondary_damping
                            / (2 * self.car_body_mass * ws)),
        }

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the vehicle on a rigid guideway, rad/s (complex), shape (2 n_dof,)."""
        M, C, K = self.matrices()
        n = self.n_dof
        Minv = np.diag(1.0 / np.diag(M))
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
        return np.linalg.eigvals(A)
