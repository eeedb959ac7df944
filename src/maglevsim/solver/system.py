"""A vehicle on a guideway as the solver sees it: its kernel models, shape tables and the
frozen-position state matrix of the stability check."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..model.guideway import KIND_TABLE, Guideway
from ..model.vehicle import GRAVITY, Vehicle
from .model import ShapeTable, guideway_model, vehicle_model

#: longest shape table (rows) kept; beyond it the shapes are evaluated at each stage
MAX_TABLE_ROWS = 4_000_000
#: a position counts as on the half-step grid within this fraction of a half step
ALIGN_TOL = 1e-6


def slots_needed(vehicle: Vehicle, guideway: Guideway) -> int:
    """Units that must be held at once: the loaded ones, ``1 + ceil(D / L_u)``.

    A unit is released at the first unit boundary after the rear magnet has left it; the front
    magnet enters a new unit exactly at each boundary, so ``1 + ceil(D / L_u)`` slots never
    collide (D: front-to-rear magnet distance, L_u: unit length).
    """
    return 1 + units_behind(vehicle, guideway)


def units_behind(vehicle: Vehicle, guideway: Guideway) -> int:
    """``ceil(D / L_u)`` with a tolerance for round-off."""
    r = vehicle.length_loaded / guideway.unit_length
    return int(math.ceil(r - 1e-9))


@functools.lru_cache(maxsize=8)
def _half_step_table(guideway: Guideway, two_n: int) -> tuple[np.ndarray, np.ndarray]:
    """Shapes and slopes of ``guideway``'s modes on ``two_n + 1`` equally spaced points of a
    unit, shape ``(two_n + 1, padded modes)``: columns padded with zeros to a multiple of 4
    (the vector kernel reads 4 modes at a time; the scalar core reads the first n_modes).
    Shared by every run on the same guideway and grid (read-only)."""
    n = guideway.n_modes
    phi, dphi = guideway.shapes(np.arange(two_n + 1) * (guideway.unit_length / two_n))
    tab = np.zeros((2, two_n + 1, -(-n // 4) * 4))
    tab[0, :, :n] = phi.T
    tab[1, :, :n] = dphi.T
    return tab[0], tab[1]


@dataclass
class System:
    """One vehicle on one guideway held in ``n_slots`` slots (all SI).

    ``vehicle_model`` and ``guideway_model`` are the kernel containers (:mod:`.model`).
    """

    vehicle: Vehicle
    guideway: Guideway
    n_slots: int

    def __post_init__(self) -> None:
        veh, gw = self.vehicle, self.guideway
        M, C, K = veh.matrices()
        # what frozen_matrix (the stability check) reads
        self.mag_dof = veh.magnet_dof.astype(np.int64)
        nmag = veh.n_magnets_total
        self.kp = np.full(nmag, veh.primary_stiffness)
        self.cp = np.full(nmag, veh.primary_damping)
        self.offs = veh.magnet_offsets.astype(float)
        md = gw.modes
        self.w2 = md.freq_rad**2
        self.c2 = 2.0 * md.damping_ratio * md.freq_rad
        self.inv_ml = 1.0 / (gw.mass_per_length * gw.span_length)
        self.M, self.C, self.K = M, C, K
        self.vehicle_model = vehicle_model(veh)
        self.guideway_model = guideway_model(gw, self.n_slots)
        self._grids: dict = {}    # (dt, speed) -> alignment of the unit and the offsets
        self.models: dict = {}    # default (passive) models by their controls, reused

    @property
    def n_vehicle(self) -> int:
        return self.vehicle.n_dof

    @property
    def n_modes(self) -> int:
        return self.guideway.n_modes

    def shape_table(self, dt: float, speed: float, x_front0: float) -> ShapeTable:
        """The :class:`~.model.ShapeTable` of a kernel call.

        When the front position, every magnet offset and the unit length are whole numbers of
        half steps ``v dt / 2`` (the aligned steps :func:`choose_step` prefers), every stage
        position of every magnet lies on that grid: the shapes are tabulated once on it, by
        :meth:`Guideway.shapes`, and looked up in the kernel. Otherwise the kernel evaluates
        them at each stage (``use`` is False).

        The table holds the front magnet's start and the magnet offsets in half steps, the
        unit length in half steps, and the shapes and slopes on the grid, shape
        ``(two_n + 1, padded modes)`` (zero columns up to a multiple of 4).
        """
        half = 0.5 * speed * dt
        gw = self.guideway
        grid = self._grids.get((dt, speed))
        if grid is None:  # the unit and the magnet offsets on the half-step grid, once
            u = gw.unit_length / half
            m = np.asarray(self.offs, dtype=float) / half
            ok = (abs(u - round(u)) < ALIGN_TOL and bool(np.all(np.abs(m - np.rint(m))
                                                                < ALIGN_TOL)))
            moff = np.ascontiguousarray(np.rint(m), dtype=np.int64)
            grid = self._grids[(dt, speed)] = (ok and round(u) <= MAX_TABLE_ROWS, int(round(u)),
                                               moff)
        ok, two_n, moff = grid
        h = x_front0 / half
        if not ok or abs(h - round(h)) >= ALIGN_TOL:
            if int(np.max(gw.modes.kind)) >= KIND_TABLE:  # user modal data: a table only
                raise ParameterError("dt", dt, "a step aligned with the unit and the magnet "
                                     "offsets (not yet: shapes of user modal data off the "
                                     "half-step grid)")
            empty = np.zeros((1, self.n_modes))
            return ShapeTable(False, 0, np.zeros(self.offs.size, dtype=np.int64), 1, empty,
                              empty)
        h0 = round(h)
        return ShapeTable(True, int(h0), moff, two_n, *_half_step_table(gw, two_n))

    def frozen_matrix(self, x_front: float, speed: float, convective: bool = True,
                      coupled: bool = True) -> np.ndarray:
        """State matrix of the linear system with the magnets frozen at their positions.

        The front magnet is at ``x_front`` (m) on the series of units. Used for the RK4
        stability check; the time-varying system's eigenvalues move with the positions.
        Returns a square matrix of size ``2 (n_vehicle + n_slots n_modes)``.
        """
        gw = self.guideway
        nv, nm, ns = self.n_vehicle, self.n_modes, self.n_slots
        ng = ns * nm
        n = nv + ng
        Kf = np.zeros((n, n))
        Cf = np.zeros((n, n))
        Mi = np.zeros(n)
        Kf[:nv, :nv] = self.K
        Cf[:nv, :nv] = self.C
        Mi[:nv] = 1.0 / np.diag(self.M)
        Mi[nv:] = self.inv_ml
        modal_k = self.w2 / self.inv_ml
        modal_c = self.c2 / self.inv_ml
        Kf[nv:, nv:] = np.diag(np.tile(modal_k, ns))
        Cf[nv:, nv:] = np.diag(np.tile(modal_c, ns))
        v_conv = speed if convective else 0.0
        for m, d in enumerate(self.offs):
            x = x_front - d
            if x < 0:
                continue
            unit = int(math.floor(x / gw.unit_length))
            slot = unit % ns
            phi, dphi = gw.shapes(x - unit * gw.unit_length)
            phi, dphi = phi[:, 0], dphi[:, 0]
            g = nv + slot * nm + np.arange(nm)
            p = self.mag_dof[m]
            kp, cp = self.kp[m], self.cp[m]
            # vehicle row: -kp (y_p - u) - cp (y_p' - u'), with u' = phi.q' + v dphi.q
            Kf[p, g] += -kp * phi - cp * v_conv * dphi
            Cf[p, g] += -cp * phi
            if coupled:
                # guideway rows: -phi F = -phi [kp (y_p - u) + cp (y_p' - u')]
                Kf[np.ix_(g, [p])] += -kp * phi[:, None]
                Cf[np.ix_(g, [p])] += -cp * phi[:, None]
                Kf[np.ix_(g, g)] += kp * np.outer(phi, phi) + cp * v_conv * np.outer(phi, dphi)
                Cf[np.ix_(g, g)] += cp * np.outer(phi, phi)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Mi[:, None] * Kf
        A[n:, n:] = -Mi[:, None] * Cf
        return A


__all__ = ["System", "slots_needed", "units_behind", "GRAVITY"]
