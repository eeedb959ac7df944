"""The compiled core: classical fixed-step RK4 of a declared :class:`~.model.Model`.

One call of :func:`advance` steps the vehicle and the units in the ring of slots by ``n_steps``
steps with no Python work per step. The right-hand side is DESIGN.md section 2:

* vehicle (Eqs. 1-4): ``y'' = A_y y + A_v y' + g + a_int`` with ``A_y = -M^-1 K``,
  ``A_v = -M^-1 C`` (CSR) and ``a_int`` the interface term on each magnet's DOF
  (:func:`.hooks.interface_force`);
* interface: ``u = sum_n q_n phi_n(xi) + r(x)``, ``u' = sum_n q_n' phi_n(xi) +
  v (sum_n q_n phi_n'(xi) + r'(x))`` along the moving magnet (the ``v`` terms only with the
  convective term; ``r`` from :func:`.hooks.input_at`), ``F`` from the interface hook (or the
  static loads when the scheme's guideway does not see the vehicle);
* guideway (Eq. 25): ``q_n'' = -2 zeta_n w_n q_n' - w_n^2 q_n + (1/(m L)) sum F phi_n(xi)``;
* extra states: ``e' = `` :func:`.hooks.extra_rhs`, integrated with the vehicle.

Stages: 1 at the step start, 2-3 at the midpoint, 4 at the step end; the unit each magnet is
on is decided at the midpoint, so a magnet reaching a support at a step boundary uses the
correct one-sided slope on each side of it. The shapes come from the half-step table when the
steps are aligned (:class:`~.model.ShapeTable`) or are evaluated at the stage positions.

Monolithic schemes evaluate the four stages of vehicle and guideway together. Partitioned ones
run block Gauss-Seidel passes over the RK4 stage values: the vehicle pass uses the guideway
stages of the previous pass (first pass: frozen at the step start), then the guideway pass uses
the vehicle stages just computed; ``iterate`` repeats until the stage forces change by less than
``iter_tol`` times the largest static load.

The arithmetic is plain scalar loops, separate multiplies and adds (no fastmath), so the
results do not depend on the machine's vector width.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (cache keyed on all kernel sources: before any @njit)
from .hooks import extra_rhs, front_position, front_speed, input_at, interface_force, shape_eval

__all__ = ["advance"]

# Implementation note: every array is read out of the model's named tuples once, at the top of
# :func:`advance`, and the inlined helpers below take arrays; reading a tuple's array inside the
# step loop costs an atomic reference count per access (measured: 10-40x slower).


@njit(cache=True, inline="always")
def _vehicle_rhs(grav, ay_ptr, ay_idx, ay_val, av_ptr, av_idx, av_val, Y, YD, k, AY):
    """``AY[k] = A_y Y[k] + A_v YD[k] + g`` (each row in CSR order, A_y terms first)."""
    for r in range(Y.shape[1]):
        acc = grav[r]
        for j in range(ay_ptr[r], ay_ptr[r + 1]):
            acc = acc + ay_val[j] * Y[k, ay_idx[j]]
        for j in range(av_ptr[r], av_ptr[r + 1]):
            acc = acc + av_val[j] * YD[k, av_idx[j]]
        AY[k, r] = acc


@njit(cache=True, inline="always")
def _guideway_free(nc2, w2, Q, QD, k, AQ):
    """``AQ[k] = -2 zeta w QD[k] - w^2 Q[k]`` on every slot."""
    for s in range(Q.shape[1]):
        for n in range(Q.shape[2]):
            AQ[k, s, n] = nc2[n] * QD[k, s, n] - w2[n] * Q[k, s, n]


@njit(cache=True, inline="always")
def _stage(c, x, X, A, k):
    """Stage ``k``: ``X[k] = x + c A[k - 1]`` (flat views: ``x`` (n,), ``X``, ``A`` (4, n))."""
    for j in range(x.size):
        X[k, j] = x[j] + c * A[k - 1, j]


@njit(cache=True, inline="always")
def _start(x, X):
    """Stage 1 is the state: ``X[0] = x``."""
    for j in range(x.size):
        X[0, j] = x[j]


@njit(cache=True, inline="always")
def _combine(w6, x, D):
    """``x += dt/6 (D1 + 2 D2 + 2 D3 + D4)`` (stage derivatives ``D`` (4, n), flat)."""
    for j in range(x.size):
        x[j] = x[j] + w6 * (D[0, j] + 2.0 * D[1, j] + 2.0 * D[2, j] + D[3, j])


@njit(cache=True, inline="always")
def _record(i, src, dst):
    """``dst[i] = src`` (flat views)."""
    for j in range(src.size):
        dst[i, j] = src[j]


@njit(cache=True, inline="always")
def _interface(p, k, SL, ROW, TAB, DTAB, Q, QD, cv, in_kind, in_x0, in_dx, in_r, in_dr, xs,
               vs, offs, U, UD):
    """Guideway input under every magnet at stage ``k`` (shape position ``p``) into ``U[k]``,
    ``UD[k]``: deflection plus r(x), and its total time derivative."""
    nm = Q.shape[2]
    for m in range(SL.size):
        s = SL[m]
        if s < 0:
            u = 0.0
            ud = 0.0
        else:
            r = ROW[p, m]
            au = 0.0
            aud = 0.0
            aux = 0.0
            for n in range(nm):
                ph = TAB[r, n]
                qv = Q[k, s, n]
                au = au + qv * ph
                aud = aud + QD[k, s, n] * ph
                aux = aux + qv * DTAB[r, n]
            u = au
            ud = aud + cv * aux
        if in_kind != 0:
            ri, dri = input_at(in_kind, in_x0, in_dx, in_r, in_dr, xs[p] - offs[m])
            u = u + ri
            ud = ud + vs[p] * dri
        U[k, m] = u
        UD[k, m] = ud


@njit(cache=True, inline="always")
def _track(i, h0, moff, two_n, n_rows, ns, SL, RMID, ROW):
    """Slot (``SL``, -1 off the guideway) and shape rows (``ROW[0:3]``: step start, midpoint,
    end) of every magnet for step ``i`` on the half-step table; the unit is decided from the
    midpoint. Tracked incrementally from the previous step (no division per step)."""
    h_mid = h0 + 1 + 2 * i
    for m in range(SL.size):
        hm = h_mid - moff[m]
        if hm < 0:
            SL[m] = -1
            ROW[0, m] = 0
            ROW[1, m] = 0
            ROW[2, m] = 0
            continue
        if i == 0 or SL[m] < 0:
            unit = hm // two_n
            s = unit % ns
            r = hm - unit * two_n
        else:
            r = RMID[m] + 2
            s = SL[m]
            while r >= two_n:
                r -= two_n
                s += 1
                if s == ns:
                    s = 0
        SL[m] = s
        RMID[m] = r
        ka = r - 1
        if ka < 0:
            ka += n_rows
        ROW[0, m] = ka
        ROW[1, m] = r
        ROW[2, m] = r + 1


@njit(cache=True, inline="always")
def _shapes_direct(xs, offs, unit_len, ns, span, kind, lam, amp, slam, SL, ROW, TAB, DTAB):
    """Shapes of every magnet at the three stage positions ``xs`` (m), evaluated in place into
    rows ``p nmag + m`` of ``TAB``/``DTAB``; the slot from the midpoint position."""
    nmag = SL.size
    for m in range(nmag):
        xm = xs[1] - offs[m]
        if xm < 0.0:
            SL[m] = -1
            continue
        unit = math.floor(xm / unit_len)
        SL[m] = int(unit) % ns
        for p in range(3):
            row = p * nmag + m
            ROW[p, m] = row
            xi = (xs[p] - offs[m]) - unit * unit_len
            shape_eval(xi, span, kind, lam, amp, slam, TAB, DTAB, row)


@njit(cache=True)
def advance(model, n_steps, st, h):
    """Advance the state ``st`` (:class:`~.model.State`) in place by ``n_steps`` RK4 steps.

    ``h`` (:class:`~.model.History`) receives the values at the start of each step (``ydd``,
    ``force`` and ``u`` those of stage 1; with probes, w, w', w'' at each probe of each slot).
    Returns the number of steps completed (fewer than ``n_steps`` if the state became
    non-finite).
    """
    # ---- the model, read once
    veh = model.vehicle
    gw = model.guideway
    ctl = model.controls
    sh = model.shapes
    mo = model.motion
    grav = veh.grav
    ay_ptr = veh.ay_ptr
    ay_idx = veh.ay_idx
    ay_val = veh.ay_val
    av_ptr = veh.av_ptr
    av_idx = veh.av_idx
    av_val = veh.av_val
    mag_dof = veh.mag_dof
    offs = veh.offs
    kp = veh.kp
    cp = veh.cp
    kpm = veh.kpm
    cpm = veh.cpm
    minv = veh.minv
    fstat = veh.fstat
    nc2 = gw.nc2
    w2 = gw.w2
    inv_ml = gw.inv_ml
    itf_kind = model.interface.kind
    itf_par = model.interface.params
    ex_kind = model.extra.kind
    ex_par = model.extra.params
    ne_m = model.extra.per_magnet
    in_kind = model.input.kind
    in_x0 = model.input.x0
    in_dx = model.input.dx
    in_r = model.input.r
    in_dr = model.input.dr
    n_pr = model.probes.n
    pr_phi = model.probes.phi
    pr_dphi = model.probes.dphi
    pr_ddphi = model.probes.ddphi
    sees = ctl.guideway_sees_vehicle
    dt = ctl.dt
    half = 0.5 * dt
    w6 = dt / 6.0
    y = st.y
    yd = st.yd
    q = st.q
    qd = st.qd
    e = st.e
    nv = y.size
    ns, nm = q.shape
    nmag = offs.size
    ne = e.size
    q1 = q.reshape(ns * nm)         # flat views for the stage sums
    qd1 = qd.reshape(ns * nm)
    hy = h.y
    hyd = h.yd
    hydd = h.ydd
    if h.y.shape[0] < n_steps:
        raise ValueError("advance: the histories are shorter than n_steps")
    hq = h.q.reshape((h.q.shape[0], ns * nm))
    hqd = h.qd.reshape((h.qd.shape[0], ns * nm))
    hf = h.force
    hu = h.u
    he = h.e
    hpr = h.probe
    hpass = h.passes
    # ---- stage values and derivatives, stage k at index k
    Y = np.zeros((4, nv))
    YD = np.zeros((4, nv))
    AY = np.zeros((4, nv))
    E = np.zeros((4, ne))
    AE = np.zeros((4, ne))
    Q = np.zeros((4, ns, nm))
    QD = np.zeros((4, ns, nm))
    AQ = np.zeros((4, ns, nm))
    Q2 = Q.reshape((4, ns * nm))
    QD2 = QD.reshape((4, ns * nm))
    AQ2 = AQ.reshape((4, ns * nm))
    U = np.zeros((4, nmag))
    UD = np.zeros((4, nmag))
    F = np.zeros((4, nmag))
    Fold = np.zeros((4, nmag))
    # ---- slots and shape rows per magnet
    SL = np.full(nmag, -1, dtype=np.int64)
    RMID = np.zeros(nmag, dtype=np.int64)
    ROW = np.zeros((3, nmag), dtype=np.int64)
    use_table = sh.use
    moff = sh.moff
    if use_table:
        TAB = sh.phi
        DTAB = sh.dphi
    else:
        TAB = np.zeros((3 * nmag, nm))
        DTAB = np.zeros((3 * nmag, nm))
    xs = np.zeros(3)
    vs = np.zeros(3)
    cvs = np.zeros(4)
    fscale = 0.0
    for m in range(nmag):
        fscale = max(fscale, abs(fstat[m]))
    if fscale == 0.0:
        fscale = 1.0
    for i in range(n_steps):
        # ---- positions, speeds, slots and shapes of the step
        for p in range(3):
            xs[p] = front_position(mo.kind, mo.x0, mo.v0, mo.accel, dt, i, 0.5 * p)
            vs[p] = front_speed(mo.kind, mo.v0, mo.accel, dt, i, 0.5 * p)
        if use_table:
            _track(i, sh.h0, moff, sh.two_n, TAB.shape[0], ns, SL, RMID, ROW)
        else:
            _shapes_direct(xs, offs, gw.unit_len, ns, gw.span, gw.kind, gw.lam, gw.amp,
                           gw.slam, SL, ROW, TAB, DTAB)
        for k in range(4):
            cvs[k] = vs[(k + 1) // 2] if ctl.convective else 0.0
        # ---- record the step start
        _record(i, y, hy)
        _record(i, yd, hyd)
        _record(i, q1, hq)
        _record(i, qd1, hqd)
        _record(i, e, he)
        for s in range(ns):
            for j in range(n_pr):
                w = 0.0
                dw = 0.0
                ddw = 0.0
                for n in range(nm):
                    qv = q[s, n]
                    w = w + qv * pr_phi[j, n]
                    dw = dw + qv * pr_dphi[j, n]
                    ddw = ddw + qv * pr_ddphi[j, n]
                hpr[i, s, j, 0] = w
                hpr[i, s, j, 1] = dw
                hpr[i, s, j, 2] = ddw
        # ---- stages: pass 1 of a partitioned step sees the guideway frozen at the step start
        partitioned = ctl.partitioned
        if partitioned:
            for k in range(4):
                for j in range(ns * nm):
                    Q2[k, j] = q1[j]
                    QD2[k, j] = qd1[j]
        passes = 0
        while True:
            passes += 1
            # a monolithic step is one pass doing both subsystems at every stage; a
            # partitioned pass does the vehicle's four stages, then the guideway's
            for half_pass in range(2 if partitioned else 1):
                do_veh = not partitioned or half_pass == 0
                do_gw = not partitioned or half_pass == 1
                for k in range(4):
                    c = 0.0 if k == 0 else (half if k < 3 else dt)
                    p = (k + 1) // 2
                    if do_veh:
                        if k == 0:
                            _start(y, Y)
                            _start(yd, YD)
                            _start(e, E)
                        else:
                            _stage(c, y, Y, YD, k)
                            _stage(c, yd, YD, AY, k)
                            _stage(c, e, E, AE, k)
                        _vehicle_rhs(grav, ay_ptr, ay_idx, ay_val, av_ptr, av_idx, av_val, Y,
                                     YD, k, AY)
                        for j in range(ne):
                            AE[k, j] = 0.0
                    if do_gw:
                        if k == 0:
                            _start(q1, Q2)
                            _start(qd1, QD2)
                        else:
                            _stage(c, q1, Q2, QD2, k)
                            _stage(c, qd1, QD2, AQ2, k)
                        _guideway_free(nc2, w2, Q, QD, k, AQ)
                    _interface(p, k, SL, ROW, TAB, DTAB, Q, QD, cvs[k], in_kind, in_x0, in_dx,
                               in_r, in_dr, xs, vs, offs, U, UD)
                    # interface terms of every magnet, in magnet order
                    for m in range(nmag):
                        d = mag_dof[m]
                        f, a = interface_force(itf_kind, itf_par, m, kp[m], cp[m], kpm[m],
                                               cpm[m], minv[m], Y[k, d], YD[k, d], U[k, m],
                                               UD[k, m], E, k, m * ne_m)
                        if do_veh:
                            AY[k, d] = AY[k, d] + a
                            if ne_m > 0:
                                extra_rhs(ex_kind, ex_par, m, Y[k, d], YD[k, d], U[k, m],
                                          UD[k, m], E, k, m * ne_m, AE)
                        if do_gw:
                            if not sees:
                                f = fstat[m]
                            F[k, m] = f
                            s = SL[m]
                            if s >= 0:
                                t = f * inv_ml
                                r = ROW[p, m]
                                for n in range(nm):
                                    AQ[k, s, n] = AQ[k, s, n] + t * TAB[r, n]
            if not ctl.iterate or passes >= ctl.max_iter:
                break
            err = 0.0
            for k in range(4):
                for m in range(nmag):
                    err = max(err, abs(F[k, m] - Fold[k, m]))
                    Fold[k, m] = F[k, m]
            if passes > 1 and err <= ctl.iter_tol * fscale:
                break
        for r in range(nv):
            hydd[i, r] = AY[0, r]
        for m in range(nmag):
            hf[i, m] = F[0, m]
            hu[i, m] = U[0, m]
        hpass[i] = passes
        # ---- combine the stages
        _combine(w6, y, YD)
        _combine(w6, yd, AY)
        _combine(w6, e, AE)
        _combine(w6, q1, QD2)
        _combine(w6, qd1, AQ2)
        if not (math.isfinite(y[0]) and math.isfinite(yd[0]) and math.isfinite(q[0, 0])
                and math.isfinite(qd[0, 0])):
            return i + 1
    return n_steps
