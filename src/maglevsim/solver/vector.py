"""The optional accelerated path: the passive model stepped with explicit 4-wide vectors.

Selected by ``SolverSettings(kernel="auto")`` (the default) when a run uses no extension point
(linear interface, no extra states, smooth guideway, constant speed, no probes), or by
``kernel="vector"``; otherwise the scalar core :mod:`.rk4` runs. Both give the same bits: a
test runs the golden cases through each (``docs/architecture.md``, "Kernel speed", has the
measurement that keeps this path). :func:`advance_model` takes the same :class:`~.model.Model`,
:class:`~.model.State` and :class:`~.model.History` as :func:`.rk4.advance`.

Classical fixed-step RK4.

One call advances the vehicle and the guideway units held in the ring of slots by ``n_steps``
steps, with no Python-level work per step. The right-hand side is that of DESIGN.md section 2:

* vehicle:  ``y'' = A_y y + A_v y' + g_vec + (k_p u + c_p u') / m_p`` on magnet rows,
  with ``A_y = -M^-1 K`` and ``A_v = -M^-1 C`` in CSR form (K, C include k_p, c_p);
* interface: ``u = sum_n q_n phi_n(xi)``, ``u' = sum_n q_n' phi_n(xi) + v sum_n q_n phi_n'(xi)``
  (total derivative along the moving magnet; ``conv_v = v`` or 0), and
  ``F = k_p (y_p - u) + c_p (y_p' - u')`` (or the static loads, uncoupled);
* guideway: ``q_n'' = -2 zeta_n w_n q_n' - w_n^2 q_n + (1/(m L)) sum F phi_n(xi)`` (Eq. 25).

The unit a magnet is on is decided at the step's midpoint, so a magnet that reaches a support
exactly at a step boundary (the usual case: the driver aligns steps with the magnet spacing) uses
the correct one-sided slope on each side of it.

Schemes (integer codes, see :mod:`maglevsim.solver.schemes`): 0 coupled, 1 uncoupled,
2 staggered (one Gauss-Seidel pass on the RK4 stage values, the guideway lagging one step),
3 iterated (passes repeated until the stage interface forces converge; at convergence the
stages are those of the coupled RK4).

Implementation notes (speed). The arithmetic is that of the plain scalar loops, operation for
operation and in the same order (separate multiplies and adds: no FMA, no reassociation, no
fastmath), so the results are bit-for-bit those of the straightforward implementation; only
the data layout and the instruction selection differ:

* Explicit 4-wide vectors (:class:`Vec4Type`, an LLVM ``<4 x double>``, built from numba
  intrinsics: :func:`vload`, :func:`vstore`, :func:`vbcast`, ...). Lane-wise ``+ - *`` round
  exactly like scalar code, so a vector holds 4 independent scalar computations.
* Work arrays are flat and padded with entries that stay exactly zero: ``x = [y | y']``, each
  half ``nvp`` long (a multiple of 4, at least one padding entry), ``z = [q | q']`` with q
  slot-major, each slot ``nmp`` modes (a multiple of 4), plus an all-zero slot read by magnets
  off the guideway. Loads and stores go through intrinsics without negative-index checks.
* Vehicle DOFs are permuted inside the kernel: magnet m's DOF at position m (when the magnets'
  DOFs are distinct), so magnet quantities are whole aligned vectors. ``A_y y + A_v y'`` runs
  4 rows per vector, each block dense over its rows' columns in CSR column order (zeros add
  exact zeros).
* Interface: one lane per magnet; lane m accumulates ``sum_n q_n phi_n`` over n in order, the
  modal coordinates of a block's slot broadcast to its lanes (blended for a block on two
  slots). The shapes are needed modes x magnets: each step, the rows of the shape table (modes
  contiguous, :meth:`System.shape_table`) of the midpoint and step end are transposed in
  registers into that layout (the step start reuses the previous step end).
* Guideway force terms ``F phi_n / (m L)``: per run of magnets on one slot, in magnet order,
  4 modes per vector with the sums kept in registers.
* Slots, rows and the slot layout of the lanes are updated incrementally, the latter only when
  a magnet changes unit.
* RK4 (coupled / uncoupled): the four stages run in one loop over two stage buffers; the sums
  ``k1 + 2 k2 + 2 k3 + k4`` are accumulated stage by stage (the same additions in the same
  order as the final combination), the guideway's free-vibration term computed with the stage
  values.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (cache keyed on all kernel sources: before any @njit)
from .layout import (
    _ceil4,
    _copy,
    _lane_slots,
    _shapes_direct,
    _track_table,
    _transpose,
)
from .simd import VW, ld, st, vbcast, vload, vselect, vset, vstore

COUPLED, UNCOUPLED, STAGGERED, ITERATED = 0, 1, 2, 3

@njit(cache=True, inline="always")
def _vehicle_blocks(ay_ptr, ay_idx, ay_val, av_ptr, av_idx, av_val, nv, nvp, grav, pos):
    """``[A_y | A_v]`` (acting on ``x = [y | y']``, y' at offset ``nvp``) in blocks of 4 rows
    for the vector lanes, each block dense over the union of its rows' columns.

    The kernel stores DOF r at position ``pos[r]`` of x and of the accelerations; block b
    computes the rows at positions ``4 b .. 4 b + 3`` (padding positions ``>= nv`` are always
    zero). Its term t is ``val[4 (start[b] + t) + j] * x[col[start[b] + t]]`` (lane j, ``col``
    a position), ``start[b + 1] - start[b]`` terms in increasing (original) column order, so
    that every row adds its nonzeros in CSR order (the A_y terms, then the A_v terms), the
    zeros in between adding exact zeros. ``g0[4 b + j]`` is the row's gravity term.
    """
    nb = nvp // VW
    ncol = 2 * nvp
    dof = np.full(nvp, -1, dtype=np.int64)
    for r in range(nv):
        dof[pos[r]] = r
    A = np.zeros((nv, ncol))
    has = np.zeros((nv, ncol), dtype=np.bool_)
    for r in range(nv):
        for k in range(ay_ptr[r], ay_ptr[r + 1]):
            A[r, ay_idx[k]] = ay_val[k]
            has[r, ay_idx[k]] = True
        for k in range(av_ptr[r], av_ptr[r + 1]):
            A[r, nvp + av_idx[k]] = av_val[k]
            has[r, nvp + av_idx[k]] = True
    start = np.zeros(nb + 1, dtype=np.int64)
    cols = np.zeros(nb * ncol, dtype=np.int64)
    nt = 0
    for b in range(nb):
        for c in range(ncol):
            for j in range(VW):
                r = dof[VW * b + j]
                if r >= 0 and has[r, c]:
                    cols[nt] = c
                    nt += 1
                    break
        start[b + 1] = nt
    val = np.zeros(VW * nt)
    g0 = np.zeros(VW * nb)
    col = np.empty(nt, dtype=np.int64)
    for b in range(nb):
        for j in range(VW):
            r = dof[VW * b + j]
            if r >= 0:
                g0[VW * b + j] = grav[r]
                for t in range(start[b], start[b + 1]):
                    val[VW * t + j] = A[r, cols[t]]
    for t in range(nt):
        c = cols[t]
        col[t] = pos[c] if c < nvp else nvp + pos[c - nvp]
    return start, col, val, g0


@njit(cache=True, inline="always")
def _vehicle_acc(X, xo, start, col, val, g0, KY, ko):
    """``KY = [A_y | A_v] X + g`` for the stage ``X = [Y | Yd]`` at offset ``xo``, 4 rows per
    vector (blocks of :func:`_vehicle_blocks`; the primary terms are added by
    :func:`_forces`)."""
    for b in range(start.size - 1):
        acc = vload(g0, VW * b)
        for t in range(ld(start, b), ld(start, b + 1)):
            acc = acc + vload(val, VW * t) * vbcast(ld(X, xo + ld(col, t)))
        vstore(KY, ko + VW * b, acc)


@njit(cache=True, inline="always")
def _guideway_free(Z, zo, ngp, nact, nc2, w2f, KQ, ko):
    """``KQ = -2 zeta w Qd - w^2 Q`` for the stage ``Z = [Q | Qd]`` at offset ``zo`` (the force
    terms are added by :func:`_forces`); ``nc2 = -2 zeta w``, ``w2f = w^2`` per entry; the
    first ``nact`` entries (the zero slot after them stays zero)."""
    for j in range(0, nact, VW):
        vstore(KQ, ko + j, vload(nc2, j) * vload(Z, zo + ngp + j)
               - vload(w2f, j) * vload(Z, zo + j))


@njit(cache=True, inline="always")
def _interface(Z, zo, ngp, nm, nmp, L, lb, lanes, loff, boff, bkind, bmask, conv_v, U, UD, uo):
    """Interface of every magnet lane: ``u = sum_n Q[s, n] phi_n``, ``u' = sum_n Qd[s, n] phi_n
    + conv_v sum_n Q[s, n] phi_n'`` (sums over n in order), into ``U``, ``UD`` at ``uo``.

    ``Z = [Q | Qd]`` at ``zo``; the shapes are ``L[lb + n lanes + m]`` (phi) and
    ``L[lb + (nmp + n) lanes + m]`` (phi'); the slots of the lanes are described by ``loff``,
    ``boff``, ``bkind``, ``bmask`` (:func:`_lane_slots`): a block of 4 lanes on one slot broadcasts
    its modal coordinates, on two it blends two broadcasts. Lanes off the guideway read the
    zero slot.
    """
    cv = vbcast(conv_v)
    nb = boff.size // 2
    for b in range(nb):
        mb = VW * b
        au = vbcast(0.0)
        aud = vbcast(0.0)
        aux = vbcast(0.0)
        kind = ld(bkind, b)
        if kind == 0:
            qo = zo + ld(boff, b)
            qdo = qo + ngp
            for n in range(nm):
                p = vload(L, lb + n * lanes + mb)
                qv = vbcast(ld(Z, qo + n))
                au = au + qv * p
                aud = aud + vbcast(ld(Z, qdo + n)) * p
                aux = aux + qv * vload(L, lb + (nmp + n) * lanes + mb)
        elif kind == 1:
            mask = vload(bmask, mb)
            qo = zo + ld(boff, b)
            qo2 = zo + ld(boff, nb + b)
            for n in range(nm):
                p = vload(L, lb + n * lanes + mb)
                qv = vselect(mask, vbcast(ld(Z, qo + n)), vbcast(ld(Z, qo2 + n)))
                qdv = vselect(mask, vbcast(ld(Z, qo + ngp + n)), vbcast(ld(Z, qo2 + ngp + n)))
                au = au + qv * p
                aud = aud + qdv * p
                aux = aux + qv * vload(L, lb + (nmp + n) * lanes + mb)
        else:
            o0 = zo + ld(loff, mb)
            o1 = zo + ld(loff, mb + 1)
            o2 = zo + ld(loff, mb + 2)
            o3 = zo + ld(loff, mb + 3)
            for n in range(nm):
                p = vload(L, lb + n * lanes + mb)
                qv = vset(ld(Z, o0 + n), ld(Z, o1 + n), ld(Z, o2 + n), ld(Z, o3 + n))
                qdv = vset(ld(Z, o0 + ngp + n), ld(Z, o1 + ngp + n), ld(Z, o2 + ngp + n),
                           ld(Z, o3 + ngp + n))
                au = au + qv * p
                aud = aud + qdv * p
                aux = aux + qv * vload(L, lb + (nmp + n) * lanes + mb)
        vstore(U, uo + mb, au)
        vstore(UD, uo + mb, aud + cv * aux)


@njit(cache=True, inline="always")
def _forces(X, xo, nvp, runs, R, rof, TP, nmp, dof, dvec, kp, cp, kpm, cpm, fstat, inv_ml,
            coupled, do_vehicle, do_guideway, U, UD, uo, F, fo, KY, kyo, KQ, kqo, T, nmag):
    """Primary terms of every magnet from its ``u``, ``u'`` (``U``, ``UD`` at ``uo``).

    With ``do_vehicle``: ``KY[d] += kpm u + cpm u'`` on its DOF d. With ``do_guideway``: the
    force ``F = kp (y_d - u) + cp (y_d' - u')`` (the static load if not ``coupled``) into
    ``F`` at ``fo`` and, on the guideway, ``KQ[s, n] += (F / (m L)) phi_n`` (row
    ``R[rof + m]`` of the padded row table ``TP``, 4 modes at a time), magnets in order
    (``runs``: see :func:`_lane_slots`). The per-magnet arithmetic runs 4 magnets per vector
    (``dof``, ``kp``, ... padded to the lanes; padding lanes have zero coefficients and the DOF
    of an always-zero entry of x; with ``dvec`` the DOFs of the 4 lanes of each block are
    consecutive, so they are read and updated as one vector); ``T`` is scratch (lanes).
    """
    vml = vbcast(inv_ml)
    for b in range(0, T.size, VW):
        u = vload(U, uo + b)
        ud = vload(UD, uo + b)
        d0 = xo + ld(dof, b)
        if do_vehicle:
            inc = vload(kpm, b) * u + vload(cpm, b) * ud
            if dvec:
                k0 = kyo + ld(dof, b)
                vstore(KY, k0, vload(KY, k0) + inc)
            else:
                vstore(T, b, inc)
        if do_guideway:
            if coupled:
                if dvec:
                    yv = vload(X, d0)
                    ydv = vload(X, d0 + nvp)
                else:
                    d1 = xo + ld(dof, b + 1)
                    d2 = xo + ld(dof, b + 2)
                    d3 = xo + ld(dof, b + 3)
                    yv = vset(ld(X, d0), ld(X, d1), ld(X, d2), ld(X, d3))
                    ydv = vset(ld(X, d0 + nvp), ld(X, d1 + nvp), ld(X, d2 + nvp),
                               ld(X, d3 + nvp))
                f = vload(kp, b) * (yv - u) + vload(cp, b) * (ydv - ud)
            else:
                f = vload(fstat, b)
            vstore(F, fo + b, f)
    if do_vehicle and not dvec:
        for m in range(nmag):
            d = kyo + ld(dof, m)
            st(KY, d, ld(KY, d) + ld(T, m))
    if do_guideway:
        for b in range(0, T.size, VW):
            vstore(T, b, vload(F, fo + b) * vml)
        # per run of magnets on one slot: the sums stay in registers, 4 modes per vector (up
        # to 16 modes in one sweep over the run, else 4 at a time)
        for r in range(ld(runs, 0)):
            lo = ld(runs, 3 * r + 1)
            hi = ld(runs, 3 * r + 2)
            ko = kqo + ld(runs, 3 * r + 3)
            if nmp <= 4 * VW:
                a0 = vload(KQ, ko)
                a1 = vload(KQ, ko + VW) if nmp > VW else a0
                a2 = vload(KQ, ko + 2 * VW) if nmp > 2 * VW else a0
                a3 = vload(KQ, ko + 3 * VW) if nmp > 3 * VW else a0
                for m in range(lo, hi):
                    fv = vbcast(ld(T, m))
                    ro = ld(R, rof + m) * nmp
                    a0 = a0 + fv * vload(TP, ro)
                    if nmp > VW:
                        a1 = a1 + fv * vload(TP, ro + VW)
                    if nmp > 2 * VW:
                        a2 = a2 + fv * vload(TP, ro + 2 * VW)
                    if nmp > 3 * VW:
                        a3 = a3 + fv * vload(TP, ro + 3 * VW)
                vstore(KQ, ko, a0)
                if nmp > VW:
                    vstore(KQ, ko + VW, a1)
                if nmp > 2 * VW:
                    vstore(KQ, ko + 2 * VW, a2)
                if nmp > 3 * VW:
                    vstore(KQ, ko + 3 * VW, a3)
            else:
                for j in range(0, nmp, VW):
                    acc = vload(KQ, ko + j)
                    for m in range(lo, hi):
                        acc = acc + vbcast(ld(T, m)) * vload(TP, ld(R, rof + m) * nmp + j)
                    vstore(KQ, ko + j, acc)


@njit(cache=True, inline="always")
def _form(c, x, xo, P, po, K, ko, X, so, S, wd, wk, first, nh, nact, free, nc2, w2f):
    """RK4 stage ``X = [x + c P_d | x_d + c K]`` (halves of length ``nh``, X at ``so``; the
    first ``nact`` entries of each half) from the previous stage ``P = [. | P_d]`` (at ``po``)
    and its acceleration ``K`` (at ``ko``).

    ``S = [sum w X_d | sum w K]`` (the RK4 sums): ``first`` starts them with ``x_d + wd X_d`` and
    ``K``, otherwise ``wd X_d`` and ``wk K`` are added. With ``free`` (guideway), ``K`` is then
    overwritten with the new stage's free-vibration term ``nc2 X_d - w2f X`` (see
    :func:`_guideway_free`).
    """
    cc = vbcast(c)
    vd = vbcast(wd)
    vk = vbcast(wk)
    for j in range(0, nact, VW):
        xd = vload(x, xo + nh + j)
        kk = vload(K, ko + j)
        xn = vload(x, xo + j) + cc * vload(P, po + nh + j)
        vstore(X, so + j, xn)
        xdn = xd + cc * kk
        vstore(X, so + nh + j, xdn)
        if first:
            vstore(S, j, xd + vd * xdn)
            vstore(S, nh + j, kk)
        else:
            vstore(S, j, vload(S, j) + vd * xdn)
            vstore(S, nh + j, vload(S, nh + j) + vk * kk)
        if free:
            vstore(K, ko + j, vload(nc2, j) * xdn - vload(w2f, j) * xn)


@njit(cache=True, inline="always")
def _stage(c, x, xo, P, po, K, ko, X, so, nh):
    """RK4 stage ``X = [x + c P_d | x_d + c K]`` without the sums (partitioned schemes)."""
    cc = vbcast(c)
    for j in range(0, nh, VW):
        vstore(X, so + j, vload(x, xo + j) + cc * vload(P, po + nh + j))
        vstore(X, so + nh + j, vload(x, xo + nh + j) + cc * vload(K, ko + j))


@njit(cache=True)
def advance_model(model, n_steps, st, h):
    """Advance the state ``st`` (:class:`~.model.State`) of a passive :class:`~.model.Model`
    in place by ``n_steps`` RK4 steps (same contract as :func:`.rk4.advance`; the extension
    points must hold their defaults).

    ``h`` (:class:`~.model.History`, first axis time) receives the values at the start of each
    step. With ``model.shapes.use`` the shapes come from its table (rows: the half-step grid
    of a unit, ``two_n + 1`` of them; columns: the modes, zero-padded to a multiple of 4), the
    front magnet being at half step ``h0`` at the start and magnet m ``moff[m]`` half steps
    behind it; otherwise they are evaluated at the float positions.
    Returns the number of steps completed (``< n_steps`` if the state became non-finite).
    """
    # ---- the model, read once (the names of the loops below)
    veh = model.vehicle
    gw = model.guideway
    ctl = model.controls
    sh = model.shapes
    mo = model.motion
    if not ctl.guideway_sees_vehicle:
        scheme = UNCOUPLED
    elif not ctl.partitioned:
        scheme = COUPLED
    elif ctl.iterate:
        scheme = ITERATED
    else:
        scheme = STAGGERED
    dt = ctl.dt
    x_front0 = mo.x0
    v = mo.v0
    conv_v = mo.v0 if ctl.convective else 0.0
    y, yd, q, qd = st.y, st.yd, st.q, st.qd
    offs, unit_len, span, inv_ml = veh.offs, gw.unit_len, gw.span, gw.inv_ml
    kind, lam, amp, slam, w2, gw_nc2 = gw.kind, gw.lam, gw.amp, gw.slam, gw.w2, gw.nc2
    ay_ptr, ay_idx, ay_val = veh.ay_ptr, veh.ay_idx, veh.ay_val
    av_ptr, av_idx, av_val = veh.av_ptr, veh.av_idx, veh.av_val
    grav, mag_dof, fstat = veh.grav, veh.mag_dof, veh.fstat
    kp, cp, kpm, cpm = veh.kp, veh.cp, veh.kpm, veh.cpm
    iter_tol, max_iter = ctl.iter_tol, ctl.max_iter
    use_table, h0, moff, two_n, tab_phi, tab_dphi = (sh.use, sh.h0, sh.moff, sh.two_n, sh.phi,
                                                     sh.dphi)
    h_y, h_yd, h_ydd, h_q, h_qd = h.y, h.yd, h.ydd, h.q, h.qd
    h_f, h_u, h_iter = h.force, h.u, h.passes
    nv = y.size
    ns, nm = q.shape
    nmag = offs.size
    nvp = _ceil4(nv + 1)            # padded vehicle half (>= 1 zero entry): x = [y | yd]
    nmp = _ceil4(nm)                # padded modes per slot
    ngp = (ns + 1) * nmp            # padded guideway half (slots + the zero slot): z = [q | qd]
    ng4 = ns * nmp                  # its active part (the zero slot stays zero)
    lanes = _ceil4(max(nmag, 1))    # magnet lanes
    nx = 2 * nvp
    nz = 2 * ngp
    # ---- vehicle DOF positions: magnet m's DOF at position m when the magnets' DOFs are
    # distinct (their X / KY entries are then whole aligned vectors), the others after
    pos = np.full(nvp, -1, dtype=np.int64)
    distinct = True
    for m in range(nmag):
        if pos[mag_dof[m]] >= 0:
            distinct = False
        pos[mag_dof[m]] = m
    if distinct:
        p = nmag
        for r in range(nv):
            if pos[r] < 0:
                pos[r] = p
                p += 1
    else:
        for r in range(nv):
            pos[r] = r
    for r in range(nv, nvp):
        pos[r] = r
    p0 = pos[0]
    # runs of DOFs stored consecutively (for the history copies): r0, position, length
    pruns = np.zeros(3 * nv, dtype=np.int64)
    npr = 0
    r = 0
    while r < nv:
        r1 = r + 1
        while r1 < nv and pos[r1] == pos[r1 - 1] + 1:
            r1 += 1
        pruns[3 * npr] = r
        pruns[3 * npr + 1] = pos[r]
        pruns[3 * npr + 2] = r1 - r
        npr += 1
        r = r1
    # ---- working state (padding stays zero)
    XB = np.zeros(3 * nx)           # state (at 0) and two stage buffers (at nx, 2 nx)
    ZB = np.zeros(3 * nz)
    for r in range(nv):
        XB[pos[r]] = y[r]
        XB[nvp + pos[r]] = yd[r]
    for s in range(ns):
        for n in range(nm):
            ZB[s * nmp + n] = q[s, n]
            ZB[ngp + s * nmp + n] = qd[s, n]
    nc2 = np.zeros(ngp)
    w2f = np.zeros(ngp)
    for s in range(ns):
        for n in range(nm):
            nc2[s * nmp + n] = gw_nc2[n]
            w2f[s * nmp + n] = w2[n]
    vstart, vcol, vval, vg0 = _vehicle_blocks(ay_ptr, ay_idx, ay_val, av_ptr, av_idx, av_val,
                                              nv, nvp, grav, pos)
    # ---- shapes: row tables (modes padded to nmp), transposed per step into lanes buffers
    if use_table:
        if tab_phi.shape[1] == nmp:
            TP = tab_phi
            TD = tab_dphi
        else:
            TP = np.zeros((tab_phi.shape[0], nmp))
            TD = np.zeros((tab_phi.shape[0], nmp))
            TP[:, :nm] = tab_phi[:, :nm]
            TD[:, :nm] = tab_dphi[:, :nm]
    else:
        TP = np.zeros((3 * lanes, nmp))
        TD = np.zeros((3 * lanes, nmp))
    n_rows = TP.shape[0]
    lrow = 2 * nmp * lanes          # one stage position: phi then phi', each nmp x lanes
    LB = np.zeros(3 * lrow)         # three positions, a ring: offsets la, lm, lb
    la = 0
    lm = lrow
    lb = 2 * lrow
    RL = np.zeros(3 * lanes, dtype=np.int64)  # table rows per lane: positions a, m, b
    h_mid0 = h0 + 1
    SL = np.full(nmag, -1, dtype=np.int64)
    RMID = np.zeros(nmag, dtype=np.int64)
    # per-magnet coefficients padded to the lanes (padding: no stiffness, DOF of a zero entry)
    dofp = np.full(lanes, nv, dtype=np.int64)
    kpp = np.zeros(lanes)
    cpp = np.zeros(lanes)
    kpmp = np.zeros(lanes)
    cpmp = np.zeros(lanes)
    fstp = np.zeros(lanes)
    for m in range(nmag):
        dofp[m] = pos[mag_dof[m]]
        kpp[m] = kp[m]
        cpp[m] = cp[m]
        kpmp[m] = kpm[m]
        cpmp[m] = cpm[m]
        fstp[m] = fstat[m]
    dvec = distinct and nmag > 0    # magnet m's DOF at position m: vector access
    T = np.zeros(lanes)
    loff = np.zeros(lanes, dtype=np.int64)
    boff = np.zeros(2 * (lanes // VW), dtype=np.int64)
    bkind = np.zeros(lanes // VW, dtype=np.int64)
    bmask = np.zeros(lanes)
    runs = np.zeros(3 * nmag + 1, dtype=np.int64)
    coupled = scheme != UNCOUPLED
    half = 0.5 * dt
    w6 = dt / 6.0
    vw6 = vbcast(w6)
    mono = scheme == COUPLED or scheme == UNCOUPLED
    if mono:
        # monolithic RK4: stage values ping-pong between two buffers, the RK4 sums
        # (k1 + 2 k2 + 2 k3 + k4) accumulated as the stages go
        KY = np.zeros(nvp)
        KQ = np.zeros(ngp)
        SX = np.zeros(nx)
        SZ = np.zeros(nz)
        U = np.zeros(lanes)
        UD = np.zeros(lanes)
        F = np.zeros(lanes)
    else:
        # partitioned: all four stages kept, stage k at offset k * length
        Xs = np.zeros(4 * nx)
        Zs = np.zeros(4 * nz)
        KYs = np.zeros(4 * nvp)
        KQs = np.zeros(4 * ngp)
        Us = np.zeros(4 * lanes)
        UDs = np.zeros(4 * lanes)
        Fs = np.zeros(4 * lanes)
        Fold = np.zeros(4 * lanes)
        fscale = 0.0
        for m in range(nmag):
            fscale = max(fscale, abs(fstat[m]))
        if fscale == 0.0:
            fscale = 1.0
    for i in range(n_steps):
        # ---- slots and shapes of the step: stage 1 at a, stages 2-3 at m, stage 4 at b
        changed = True
        same = False
        if use_table:
            changed, same = _track_table(i, h_mid0, moff, two_n, ns, n_rows, RMID, SL, RL,
                                         lanes)
        else:
            xa = x_front0 + v * dt * i
            xm = x_front0 + v * dt * (i + 0.5)
            xb = x_front0 + v * dt * (i + 1)
            _shapes_direct(xa, xm, offs, unit_len, ns, kind, lam, amp, slam, span, 0, lanes,
                           TP, TD, SL, RL)
            _shapes_direct(xm, xm, offs, unit_len, ns, kind, lam, amp, slam, span, 1, lanes,
                           TP, TD, SL, RL)
            _shapes_direct(xb, xm, offs, unit_len, ns, kind, lam, amp, slam, span, 2, lanes,
                           TP, TD, SL, RL)
        if changed:
            _lane_slots(SL, ns, nmp, loff, boff, bkind, bmask, runs)
        if same:
            # the step start is the previous step end: reuse its shapes
            o = la
            la = lb
            lb = o
        else:
            _transpose(TP, TD, RL, 0, nm, nmp, lanes, LB, la)
        _transpose(TP, TD, RL, lanes, nm, nmp, lanes, LB, lm)
        _transpose(TP, TD, RL, 2 * lanes, nm, nmp, lanes, LB, lb)
        # ---- record (values at the step start; ydd, force, u after stage 1)
        for j in range(npr):
            r0 = i * nv + pruns[3 * j]
            _copy(h_y, r0, XB, pruns[3 * j + 1], pruns[3 * j + 2])
            _copy(h_yd, r0, XB, nvp + pruns[3 * j + 1], pruns[3 * j + 2])
        for s in range(ns):
            _copy(h_q, (i * ns + s) * nm, ZB, s * nmp, nm)
            _copy(h_qd, (i * ns + s) * nm, ZB, ngp + s * nmp, nm)
        if mono:
            # stages 1-4 (step start, midpoint twice, step end); stage k's values are at
            # offset xk / zk of XB / ZB (stage 1: the state, at 0), the derivative of stage k
            # replaces that of stage k - 1 in KY / KQ
            xk = 0
            zk = 0
            for k in range(4):
                if k == 0:
                    lk = la
                    rk = 0
                else:
                    c = half if k < 3 else dt
                    xn = nx if k != 2 else 2 * nx
                    zn = nz if k != 2 else 2 * nz
                    _form(c, XB, 0, XB, xk, KY, 0, XB, xn, SX, 2.0 if k < 3 else 1.0, 2.0,
                          k == 1, nvp, nvp, False, nc2, w2f)
                    _form(c, ZB, 0, ZB, zk, KQ, 0, ZB, zn, SZ, 2.0 if k < 3 else 1.0, 2.0,
                          k == 1, ngp, ng4, True, nc2, w2f)
                    xk = xn
                    zk = zn
                    lk = lm if k < 3 else lb
                    rk = lanes if k < 3 else 2 * lanes
                _vehicle_acc(XB, xk, vstart, vcol, vval, vg0, KY, 0)
                if k == 0:
                    _guideway_free(ZB, 0, ngp, ng4, nc2, w2f, KQ, 0)
                _interface(ZB, zk, ngp, nm, nmp, LB, lk, lanes, loff, boff, bkind, bmask, conv_v,
                           U, UD, 0)
                _forces(XB, xk, nvp, runs, RL, rk, TP, nmp, dofp, dvec, kpp, cpp, kpmp, cpmp,
                        fstp, inv_ml, coupled, True, True, U, UD, 0, F, 0, KY, 0, KQ, 0, T, nmag)
                if k == 0:
                    for j in range(npr):
                        _copy(h_ydd, i * nv + pruns[3 * j], KY, pruns[3 * j + 1],
                              pruns[3 * j + 2])
                    _copy(h_f, i * nmag, F, 0, nmag)
                    _copy(h_u, i * nmag, U, 0, nmag)
            # ---- combine stages: x += dt/6 (k1 + 2 k2 + 2 k3 + k4)
            for j in range(0, nvp, VW):
                vstore(XB, j, vload(XB, j) + vw6 * vload(SX, j))
                vstore(XB, nvp + j, vload(XB, nvp + j)
                       + vw6 * (vload(SX, nvp + j) + vload(KY, j)))
            for j in range(0, ng4, VW):
                vstore(ZB, j, vload(ZB, j) + vw6 * vload(SZ, j))
                vstore(ZB, ngp + j, vload(ZB, ngp + j)
                       + vw6 * (vload(SZ, ngp + j) + vload(KQ, j)))
            passes = 1
        else:
            # ---- partitioned: Gauss-Seidel passes on the RK4 stage values
            for k in range(4):
                for j in range(nz):
                    Zs[k * nz + j] = ZB[j]
            passes = 0
            while True:
                passes += 1
                # vehicle pass with the guideway stage values Zs
                for k in range(4):
                    if k == 0:
                        lk = la
                        rk = 0
                        for j in range(nx):
                            Xs[j] = XB[j]
                    else:
                        lk = lm if k < 3 else lb
                        rk = lanes if k < 3 else 2 * lanes
                        _stage(half if k < 3 else dt, XB, 0, Xs, (k - 1) * nx, KYs,
                               (k - 1) * nvp, Xs, k * nx, nvp)
                    _vehicle_acc(Xs, k * nx, vstart, vcol, vval, vg0, KYs, k * nvp)
                    _interface(Zs, k * nz, ngp, nm, nmp, LB, lk, lanes, loff, boff, bkind, bmask,
                               conv_v, Us, UDs, k * lanes)
                    _forces(Xs, k * nx, nvp, runs, RL, rk, TP, nmp, dofp, dvec, kpp, cpp, kpmp,
                            cpmp, fstp, inv_ml, True, True, False, Us, UDs, k * lanes, Fs,
                            k * lanes, KYs, k * nvp, KQs, k * ngp, T, nmag)
                # guideway pass with the vehicle stage values just computed
                for k in range(4):
                    if k == 0:
                        lk = la
                        rk = 0
                        for j in range(nz):
                            Zs[j] = ZB[j]
                    else:
                        lk = lm if k < 3 else lb
                        rk = lanes if k < 3 else 2 * lanes
                        _stage(half if k < 3 else dt, ZB, 0, Zs, (k - 1) * nz, KQs,
                               (k - 1) * ngp, Zs, k * nz, ngp)
                    _guideway_free(Zs, k * nz, ngp, ng4, nc2, w2f, KQs, k * ngp)
                    _interface(Zs, k * nz, ngp, nm, nmp, LB, lk, lanes, loff, boff, bkind, bmask,
                               conv_v, Us, UDs, k * lanes)
                    _forces(Xs, k * nx, nvp, runs, RL, rk, TP, nmp, dofp, dvec, kpp, cpp, kpmp,
                            cpmp, fstp, inv_ml, True, False, True, Us, UDs, k * lanes, Fs,
                            k * lanes, KYs, k * nvp, KQs, k * ngp, T, nmag)
                if scheme == STAGGERED or passes >= max_iter:
                    break
                err = 0.0
                for k in range(4):
                    for m in range(nmag):
                        j = k * lanes + m
                        err = max(err, abs(Fs[j] - Fold[j]))
                        Fold[j] = Fs[j]
                if passes > 1 and err <= iter_tol * fscale:
                    break
            # (stage 1 of either subsystem sees the other at the step start in every pass,
            # so KYs[0] is already the acceleration at the step start)
            for r in range(nv):
                h_ydd[i, r] = KYs[pos[r]]
            for m in range(nmag):
                h_f[i, m] = Fs[m]
                h_u[i, m] = Us[m]
            # ---- combine stages
            for r in range(nvp):
                XB[r] += w6 * (Xs[nvp + r] + 2.0 * Xs[nx + nvp + r] + 2.0 * Xs[2 * nx + nvp + r]
                               + Xs[3 * nx + nvp + r])
                XB[nvp + r] += w6 * (KYs[r] + 2.0 * KYs[nvp + r] + 2.0 * KYs[2 * nvp + r]
                                     + KYs[3 * nvp + r])
            for j in range(ngp):
                ZB[j] += w6 * (Zs[ngp + j] + 2.0 * Zs[nz + ngp + j] + 2.0 * Zs[2 * nz + ngp + j]
                               + Zs[3 * nz + ngp + j])
                ZB[ngp + j] += w6 * (KQs[j] + 2.0 * KQs[ngp + j] + 2.0 * KQs[2 * ngp + j]
                                     + KQs[3 * ngp + j])
        h_iter[i] = passes
        if not (math.isfinite(XB[p0]) and math.isfinite(XB[nvp + p0]) and math.isfinite(ZB[0])
                and math.isfinite(ZB[ngp])):
            _store(XB, ZB, nvp, nmp, ngp, pos, y, yd, q, qd)
            return i + 1
    _store(XB, ZB, nvp, nmp, ngp, pos, y, yd, q, qd)
    return n_steps


@njit(cache=True, inline="always")
def _store(xs, zs, nvp, nmp, ngp, pos, y, yd, q, qd):
    """Copy the working state ``[y | yd]``, ``[q | qd]`` back to the caller's arrays."""
    ns, nm = q.shape
    for r in range(y.size):
        y[r] = xs[pos[r]]
        yd[r] = xs[nvp + pos[r]]
    for s in range(ns):
        for n in range(nm):
            q[s, n] = zs[s * nmp + n]
            qd[s, n] = zs[ngp + s * nmp + n]

