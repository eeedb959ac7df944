"""Plain NumPy reference of :func:`maglevsim.solver.rk4.advance` (schemes 0 and 1).

Same scheme as the compiled kernel, written the way a NumPy user would write it: a Python loop
over the steps, everything inside a step vectorised over magnets and modes, dense matrices.

* State: the vehicle's ``y, yd`` (n_vehicle,) and the guideway's ``q, qd`` (n_slots, n_modes),
  packed into one flat vector ``z = [y, yd, q, qd]`` for the RK4 stage arithmetic and unpacked
  into the caller's arrays at the end (they are modified in place).
* Vehicle: ``y'' = [-M^-1 K | -M^-1 C] [y; yd] + M^-1 f_g`` (dense), plus
  ``(k_p u + c_p u') / m_p`` on the magnet rows.
* Shapes: kind 0 ``A sin(lam xi / L)``, kind 1 the two-span symmetric mode mirrored about
  ``xi = L``; the unit (slot) of each magnet is decided from its position at the step's midpoint,
  and the shapes are evaluated at the step start, midpoint and end (RK4 stages 1, 2-3, 4). The
  shape tables depend on the positions only, so they are computed for a block of steps at once
  and stored as interface matrices ``B`` (n_slots n_modes, n_magnets), ``B[(s, n), m] =
  phi_n(xi_m)`` if magnet m is on slot s: then ``u = B^T q``, ``u' = B^T q' + v D^T q`` and the
  modal forces are ``B F / (m L)``.
* Guideway: ``q'' = -2 zeta w q' - w^2 q + B F / (m L)`` with ``F = k_p (y_p - u) +
  c_p (y_p' - u')`` (scheme 0, coupled) or the static loads (scheme 1, uncoupled).

Histories are not recorded (the benchmark compares final states).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["advance_numpy", "NumpyModel"]

#: bytes allowed for one block of precomputed interface matrices (B and D for 3 positions)
_BLOCK_BYTES = 8 * 2**20


class NumpyModel:
    """Dense arrays of a :class:`maglevsim.solver.System` for the NumPy stepper."""

    def __init__(self, system) -> None:
        gw = system.guideway
        M, C, K = system.M, system.C, system.K
        self.nv = system.n_vehicle
        self.ns = system.n_slots
        self.nm = system.n_modes
        self.ng = self.ns * self.nm
        self.nmag = system.offs.size
        # dense -M^-1 K and -M^-1 C side by side: y'' = A [y; yd] + grav (+ primary terms)
        self.A = np.hstack([-np.linalg.solve(M, K), -np.linalg.solve(M, C)])
        self.grav = np.asarray(system.vehicle_model.grav, dtype=float)
        self.mag = np.asarray(system.mag_dof, dtype=np.int64)
        self.kp = np.asarray(system.kp, dtype=float)
        self.cp = np.asarray(system.cp, dtype=float)
        self.kpm = np.asarray(system.vehicle_model.kpm, dtype=float)
        self.cpm = np.asarray(system.vehicle_model.cpm, dtype=float)
        self.fstat = np.asarray(system.vehicle_model.fstat, dtype=float)
        self.offs = np.asarray(system.offs, dtype=float)
        self.unit_len = float(gw.unit_length)
        self.span = float(gw.span_length)
        self.inv_ml = float(system.inv_ml)
        # modal damping and stiffness, repeated over the slots (flat guideway layout)
        self.c2 = np.tile(system.c2, self.ns)
        self.w2 = np.tile(system.w2, self.ns)
        kind = np.asarray(system.guideway_model.kind)
        lam = np.asarray(system.guideway_model.lam, dtype=float)
        amp = np.asarray(system.guideway_model.amp, dtype=float)
        slam = np.asarray(system.guideway_model.slam, dtype=float)
        self.sine = np.flatnonzero(kind == 0)
        self.sym = np.flatnonzero(kind == 1)
        if self.sine.size + self.sym.size != self.nm:
            raise ValueError(f"unknown mode kind in {kind!r}")
        self.lam_s, self.amp_s = lam[self.sine], amp[self.sine]
        self.dcoef_s = amp[self.sine] * lam[self.sine] / self.span
        self.lam_y, self.amp_y, self.slam_y = lam[self.sym], amp[self.sym], slam[self.sym]
        self.dcoef_y = amp[self.sym] * lam[self.sym] / self.span
        self.den_y = 1.0 - np.exp(-2.0 * self.lam_y)

    # ------------------------------------------------------------------ shapes
    def shapes(self, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Shapes and slopes of all modes at local positions ``xi`` (any shape), last axis modes."""
        phi = np.empty(xi.shape + (self.nm,))
        dphi = np.empty_like(phi)
        x = xi[..., None]
        if self.sine.size:
            arg = self.lam_s * x / self.span
            phi[..., self.sine] = self.amp_s * np.sin(arg)
            dphi[..., self.sine] = self.dcoef_s * np.cos(arg)
        if self.sym.size:
            right = x > self.span
            s = np.where(right, (2.0 * self.span - x) / self.span, x / self.span)
            sgn = np.where(right, -1.0, 1.0)
            la = self.lam_y
            a = np.exp(la * (s - 1.0))
            b = np.exp(-la * (s + 1.0))
            ls = la * s
            phi[..., self.sym] = self.amp_y * (np.sin(ls) - self.slam_y * (a - b) / self.den_y)
            dphi[..., self.sym] = (sgn * self.dcoef_y) * (np.cos(ls)
                                                          - self.slam_y * (a + b) / self.den_y)
        return phi, dphi

    def interface_block(self, x_front0: float, vdt: float, i0: int, i1: int
                        ) -> tuple[np.ndarray, np.ndarray]:
        """Interface matrices ``B, D`` for steps ``i0 .. i1 - 1``, (n, 3, n_g, n_magnets).

        Position index 0: step start, 1: midpoint, 2: step end.
        """
        nb = i1 - i0
        i = np.arange(i0, i1, dtype=float)
        X = x_front0 + vdt * np.stack([i, i + 0.5, i + 1.0], axis=1)  # (nb, 3)
        xm = X[:, 1:2] - self.offs  # (nb, nmag) midpoint positions on the series of units
        on = xm >= 0.0
        unit = np.floor(xm / self.unit_len)
        slot = np.where(on, unit, 0.0).astype(np.int64) % self.ns
        xi = (X[:, :, None] - self.offs) - unit[:, None, :] * self.unit_len  # (nb, 3, nmag)
        xi = np.where(on[:, None, :], xi, 0.0)  # off the guideway: any finite value
        phi, dphi = self.shapes(xi)  # (nb, 3, nmag, nm)
        w = on[:, None, :, None]
        phi = np.where(w, phi, 0.0)
        dphi = np.where(w, dphi, 0.0)
        # scatter into (nb, nmag, ns, 3, nm), then to (nb, 3, ns * nm, nmag)
        bi = np.arange(nb)[:, None]
        mi = np.arange(self.nmag)[None, :]
        out = []
        for tab in (phi, dphi):
            T = np.zeros((nb, self.nmag, self.ns, 3, self.nm))
            T[bi, mi, slot] = tab.transpose(0, 2, 1, 3)
            out.append(np.ascontiguousarray(
                T.transpose(0, 3, 2, 4, 1).reshape(nb, 3, self.ng, self.nmag)))
        return out[0], out[1]

    # ------------------------------------------------------------------ right-hand side
    def rhs(self, z: np.ndarray, B: np.ndarray, D: np.ndarray, conv_v: float,
            coupled: bool) -> np.ndarray:
        """``dz/dt`` of the flat state ``z = [y, yd, q, qd]`` with interface matrices B, D."""
        nv, ng = self.nv, self.ng
        yy = z[:2 * nv]
        qq = z[2 * nv:].reshape(2, ng)  # rows q, qd
        UU = qq @ B  # rows: u_q = B^T q, u_qd = B^T qd
        U = UU[0]
        UD = UU[1] + conv_v * (qq[0] @ D)
        acc = self.A @ yy + self.grav
        acc[self.mag] += self.kpm * U + self.cpm * UD
        if coupled:
            F = self.kp * (yy[self.mag] - U) + self.cp * (yy[nv + self.mag] - UD)
        else:
            F = self.fstat
        kq = -self.c2 * qq[1] - self.w2 * qq[0] + B @ (F * self.inv_ml)
        return np.concatenate((yy[nv:], acc, qq[1], kq))


def advance_numpy(scheme: int, n_steps: int, dt: float, x_front0: float, v: float,
                  conv_v: float, y: np.ndarray, yd: np.ndarray, q: np.ndarray, qd: np.ndarray,
                  system, model: NumpyModel | None = None) -> int:
    """Advance ``(y, yd, q, qd)`` in place by ``n_steps`` classical RK4 steps of ``dt``.

    Same arguments and meaning as :func:`maglevsim.solver.rk4.advance` up to the state
    arrays, with the parameters taken from ``system`` (a :class:`maglevsim.solver.System`);
    ``model`` may pass a prebuilt :class:`NumpyModel` of it. Only scheme 0 (coupled) and
    1 (uncoupled). Returns the number of steps completed (``< n_steps`` if the state became
    non-finite, tested as in the kernel).
    """
    if scheme not in (0, 1):
        raise ValueError(f"scheme {scheme!r}: only 0 (coupled) and 1 (uncoupled) are implemented")
    mdl = model if model is not None else NumpyModel(system)
    nv, ng = mdl.nv, mdl.ng
    if q.shape != (mdl.ns, mdl.nm) or qd.shape != q.shape or y.size != nv or yd.size != nv:
        raise ValueError("state arrays do not match the system")
    coupled = scheme == 0
    z = np.concatenate((y, yd, q.ravel(), qd.ravel())).astype(float)
    half = 0.5 * dt
    w6 = dt / 6.0
    vdt = v * dt
    i_q, i_qd = 2 * nv, 2 * nv + ng
    block = max(1, _BLOCK_BYTES // (2 * 3 * ng * mdl.nmag * 8))
    rhs = mdl.rhs
    done = n_steps
    for i0 in range(0, n_steps, block):
        i1 = min(n_steps, i0 + block)
        Bs, Ds = mdl.interface_block(x_front0, vdt, i0, i1)
        for j in range(i1 - i0):
            Bj, Dj = Bs[j], Ds[j]
            k1 = rhs(z, Bj[0], Dj[0], conv_v, coupled)
            k2 = rhs(z + half * k1, Bj[1], Dj[1], conv_v, coupled)
            k3 = rhs(z + half * k2, Bj[1], Dj[1], conv_v, coupled)
            k4 = rhs(z + dt * k3, Bj[2], Dj[2], conv_v, coupled)
            z += w6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if not (math.isfinite(z[0]) and math.isfinite(z[nv]) and math.isfinite(z[i_q])
                    and math.isfinite(z[i_qd])):
                done = i0 + j + 1
                break
        else:
            continue
        break
    y[:] = z[:nv]
    yd[:] = z[nv:2 * nv]
    q[...] = z[i_q:i_qd].reshape(q.shape)
    qd[...] = z[i_qd:].reshape(qd.shape)
    return done
