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
from .hooks import (
    extra_rhs,
    front_position,
    front_speed,
    input_at,
    interface_force,
    shape_eval,
    table_eval,
)
from .model import INTERFACE_RIGID

__all__ = ["advance"]

# Implementation notes (speed). The state of a call is one flat vector
# ``x = [y | y' | e | q | q']`` (q slot-major), the four RK4 stage values are the rows of ``S``
# and their derivatives the rows of ``D`` (the derivative of a position is the stage's
# velocity, copied), so stage formation and the final combination are one loop each. Every
# array is read out of the model's named tuples once, before the step loop, and the step loop
# calls no function that takes an array (numba reference-counts array arguments of inlined
# functions with atomic operations: measured 3-7x slower). The hooks of the extension points
# are called only when their kind is not the default, whose arithmetic is written in place.


@njit(cache=True)
def _shapes_direct(xs, offs, unit_len, ns, span, kind, lam, amp, slam, SL, ROW, TAB, DTAB,
                   s_tn, s_tx, s_tc):
    """Shapes of every magnet at the three stage positions ``xs`` (m), evaluated in place into
    rows ``p nmag + m`` of ``TAB``/``DTAB``; the slot from the midpoint position. User modal
    data (``s_tn`` not empty: the unit's spline) are evaluated by :func:`.hooks.table_eval`."""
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
            if s_tn.size > 0:
                table_eval(xi, s_tn[0], s_tx[0], s_tc[0], kind, TAB, DTAB, row)


@njit(cache=True)
def _shapes_viaduct(xs, offs, bounds, ns, s_span, s_kind, s_lam, s_amp, s_slam, SL, ROW, TAB,
                    DTAB, s_tn, s_tx, s_tc):
    """As :func:`_shapes_direct` for a viaduct as built (``GuidewayModel.per_slot``): the unit
    from the boundaries ``bounds`` (rigid off them: slot -1), its own modal data per slot; a
    slot holding user modal data (``s_tn[slot] > 0``) has its tabulated modes evaluated from
    their splines (:func:`.hooks.table_eval`)."""
    nmag = SL.size
    last = bounds.size - 1
    for m in range(nmag):
        xm = xs[1] - offs[m]
        if xm < bounds[0] or xm >= bounds[last]:
            SL[m] = -1
            continue
        unit = np.searchsorted(bounds, xm, side="right") - 1
        sl = unit % ns
        SL[m] = sl
        for p in range(3):
            row = p * nmag + m
            ROW[p, m] = row
            xi = (xs[p] - offs[m]) - bounds[unit]
            shape_eval(xi, s_span[sl], s_kind[sl], s_lam[sl], s_amp[sl], s_slam[sl], TAB,
                       DTAB, row)
            if s_tn[sl] > 0:
                table_eval(xi, s_tn[sl], s_tx[sl], s_tc[sl], s_kind[sl], TAB, DTAB, row)


@njit(cache=True)
def _rigid_pre(k, p, i, S, x, hy, hyd, SL, ROW, TAB, DTAB, oq, oyd, nm, ng, mag_dof, v):
    """Rigid contact (``INTERFACE_RIGID``), before the vehicle rows of stage ``k``: each
    contact DOF's stage value and velocity are the guideway's at the contact, ``u`` and
    ``u' = sum q' phi + v sum q phi'`` (m, m/s); at stage 0 also the state and its record."""
    for m in range(mag_dof.size):
        d = mag_dof[m]
        sl = SL[m]
        u = 0.0
        ud = 0.0
        if sl >= 0:
            rr = ROW[p, m]
            jq = oq + sl * nm
            aux = 0.0
            for n in range(nm):
                u = u + S[k, jq + n] * TAB[rr, n]
                ud = ud + S[k, jq + ng + n] * TAB[rr, n]
                aux = aux + S[k, jq + n] * DTAB[rr, n]
            ud = ud + v * aux
        S[k, d] = u
        S[k, oyd + d] = ud
        if k == 0:
            x[d] = u
            x[oyd + d] = ud
            hy[i, d] = u
            hyd[i, d] = ud


@njit(cache=True)
def _rigid_curv_viaduct(xs, offs, bounds, ns, s_span, s_kind, s_lam, s_amp, s_slam, SL, ROW,
                        DD):
    """Rigid contact on a viaduct as built (``GuidewayModel.per_slot``): the curvatures
    ``phi_n''`` (1/m^2) of every mode of the slot each contact is on (``SL``, from
    :func:`_shapes_viaduct`) at the three stage positions, into the rows ``ROW[p, m]`` of
    ``DD``. Closed forms of the shapes of ``guideway.py`` (as ``model.mode_curvatures``):
    ``-amp (lam/L)^2 sin(lam xi/L)`` (simply supported, and the two-span unit's antisymmetric
    modes), ``amp (lam/L)^2 (-sin(lam s) - sin(lam) (a - b) / d)`` for the two-span unit's
    symmetric modes (``s = xi/L`` mirrored about the middle support, ``a = exp(lam (s - 1))``,
    ``b = exp(-lam (s + 1))``, ``d = 1 - exp(-2 lam)``; the curvature is even about it)."""
    nmag = SL.size
    for m in range(nmag):
        sl = SL[m]
        if sl < 0:
            continue
        unit = np.searchsorted(bounds, xs[1] - offs[m], side="right") - 1
        span = s_span[sl]
        for p in range(3):
            rr = ROW[p, m]
            xi = (xs[p] - offs[m]) - bounds[unit]
            for n in range(s_lam.shape[1]):
                la = s_lam[sl, n]
                k2 = (la / span) * (la / span)
                if s_kind[sl, n] == 0:
                    DD[rr, n] = -s_amp[sl, n] * k2 * math.sin(la * xi / span)
                else:
                    s = (2.0 * span - xi) / span if xi > span else xi / span
                    den = 1.0 - math.exp(-2.0 * la)
                    a = math.exp(la * (s - 1.0))
                    b = math.exp(-la * (s + 1.0))
                    DD[rr, n] = s_amp[sl, n] * k2 * (-math.sin(la * s)
                                                     - s_slam[sl, n] * (a - b) / den)


@njit(cache=True)
def _rigid_stage(k, p, S, D, F, SL, ROW, TAB, DTAB, oq, oyd, nm, ng, mag_dof, inv_ml, per_slot,
                 s_inv_ml, v, acc, wk):
    """Rigid contact (``INTERFACE_RIGID``), stage ``k``: the contact forces F (N, on the
    guideway, upward positive) from the coupled equations, solved every stage.

    For contact m of mass ``mc[m]`` (>= 0) at x_m on slot s_m: ``mc u_m'' = G_m - F_m`` with
    ``G_m`` the vehicle's force on it (its row of the vehicle model holds forces: gravity,
    suspension), and the constraint ``u_m'' = sum_n phi_n (Q_n + (1/(m L)) sum_j F_j phi_n(x_j))
    + C_m``, ``Q_n = -2 zeta w q_n' - w^2 q_n``, ``C_m = 2 v sum phi' q' + v^2 sum phi'' q +
    a sum phi' q`` (sine modes: ``phi'' = -(lam/L)^2 phi``). Hence the linear system
    ``F_m + mc_m (1/(m L)) sum_j (phi(x_m) . phi(x_j)) F_j = G_m - mc_m (phi . Q + C_m)`` (j on
    the same slot), solved by Gaussian elimination with partial pivoting; then the contact's
    acceleration u_m'' and the modal loads. Contacts off the guideway: u'' = 0, F = G.
    On a viaduct as built (``per_slot``): ``1/(m L)`` of the contact's slot (``s_inv_ml``)
    and the curvatures ``phi''`` of its row in ``DD`` (:func:`_rigid_curv_viaduct`: any unit
    type) instead of ``inv_ml`` and the sine modes' ``curv``. ``wk = (A, R, BC, FF, DD, G,
    IML, mc, curv)``: work arrays (the system, its right-hand side, the constraint terms, the
    forces, the curvatures, the Gram products ``phi(x_m) . phi(x_j)`` of contacts on one slot,
    computed once per stage, each contact's ``1/(m L)``), the contact masses (kg) and the
    series' sine-mode curvature factors ``(lam / L)^2``."""
    A, R, BC, FF, DD, G, IML, mc, curv = wk
    nmag = mag_dof.size
    for m in range(nmag):
        d = mag_dof[m]
        sl = SL[m]
        b = 0.0
        c = 0.0
        if sl >= 0:
            rr = ROW[p, m]
            jq = oq + sl * nm
            for n in range(nm):
                ph = TAB[rr, n]
                dph = DTAB[rr, n]
                qv = S[k, jq + n]
                b = b + ph * D[k, jq + ng + n]
                if per_slot:  # a viaduct as built: the curvature of the row (any unit type)
                    c = c + (2.0 * v * dph * S[k, jq + ng + n] + v * v * DD[rr, n] * qv
                             + acc * dph * qv)
                else:
                    c = c + (2.0 * v * dph * S[k, jq + ng + n] - v * v * curv[n] * ph * qv
                             + acc * dph * qv)
        BC[m] = b + c
        R[m] = D[k, oyd + d] - mc[m] * (b + c)
        iml = s_inv_ml[sl] if per_slot and sl >= 0 else inv_ml
        IML[m] = iml
        for j in range(nmag):
            A[m, j] = 1.0 if j == m else 0.0
            G[m, j] = 0.0
            if sl >= 0 and SL[j] == sl:
                r1 = ROW[p, m]
                r2 = ROW[p, j]
                g = 0.0
                for n in range(nm):
                    g = g + TAB[r1, n] * TAB[r2, n]
                G[m, j] = g
                A[m, j] = A[m, j] + mc[m] * iml * g
    # Gaussian elimination with partial pivoting, A F = R (nmag x nmag, in place)
    for col in range(nmag):
        piv = col
        for r in range(col + 1, nmag):
            if abs(A[r, col]) > abs(A[piv, col]):
                piv = r
        if piv != col:
            for j in range(nmag):
                tmp = A[col, j]
                A[col, j] = A[piv, j]
                A[piv, j] = tmp
            tmp = R[col]
            R[col] = R[piv]
            R[piv] = tmp
        for r in range(col + 1, nmag):
            f = A[r, col] / A[col, col]
            for j in range(col, nmag):
                A[r, j] = A[r, j] - f * A[col, j]
            R[r] = R[r] - f * R[col]
    for col in range(nmag - 1, -1, -1):
        acc_r = R[col]
        for j in range(col + 1, nmag):
            acc_r = acc_r - A[col, j] * FF[j]
        FF[col] = acc_r / A[col, col]
    # the contacts' accelerations (from the loads of all contacts on their slot), then the loads
    for m in range(nmag):
        d = mag_dof[m]
        sl = SL[m]
        a = BC[m]
        if sl >= 0:
            for j in range(nmag):
                if SL[j] == sl:
                    a = a + IML[m] * G[m, j] * FF[j]
        D[k, oyd + d] = a
        F[k, m] = FF[m]
    for m in range(nmag):
        sl = SL[m]
        if sl >= 0:
            t = FF[m] * IML[m]
            rr = ROW[p, m]
            jq = oq + ng + sl * nm
            for n in range(nm):
                D[k, jq + n] = D[k, jq + n] + t * TAB[rr, n]


@njit(cache=True)
def advance(model, n_steps, st, h):
    """Advance the state ``st`` (:class:`~.model.State`) in place by ``n_steps`` RK4 steps.

    ``h`` (:class:`~.model.History`, at least ``n_steps`` rows) receives the values at the
    start of each step (``ydd``, ``force`` and ``u`` those of stage 1; with probes, w, w', w''
    at each probe of each slot). Returns the number of steps completed (fewer than
    ``n_steps`` if the state became non-finite).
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
    per_slot = gw.per_slot  # a viaduct as built: per-slot modal data (model.GuidewayModel)
    s_w2 = gw.s_w2
    s_nc2 = gw.s_nc2
    s_inv_ml = gw.s_inv_ml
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
    partitioned = ctl.partitioned
    iterate = ctl.iterate
    convective = ctl.convective
    dt = ctl.dt
    half = 0.5 * dt
    w6 = dt / 6.0
    hy = h.y
    hyd = h.yd
    hydd = h.ydd
    hq = h.q
    hqd = h.qd
    hf = h.force
    hu = h.u
    he = h.e
    hpr = h.probe
    hpass = h.passes
    if hy.shape[0] < n_steps:
        raise ValueError("advance: the histories are shorter than n_steps")
    # ---- the flat state x = [y | y' | e | q | q'] and its stages
    nv = st.y.size
    ns, nm = st.q.shape
    nmag = offs.size
    ne = st.e.size
    ng = ns * nm
    oyd = nv
    oe = 2 * nv
    oq = oe + ne
    oqd = oq + ng
    N = oqd + ng
    x = np.empty(N)
    for r in range(nv):
        x[r] = st.y[r]
        x[oyd + r] = st.yd[r]
    for j in range(ne):
        x[oe + j] = st.e[j]
    for s in range(ns):
        for n in range(nm):
            x[oq + s * nm + n] = st.q[s, n]
            x[oqd + s * nm + n] = st.qd[s, n]
    S = np.zeros((4, N))            # stage values
    D = np.zeros((4, N))            # their derivatives
    U = np.zeros((4, nmag))         # guideway input under each magnet, per stage
    UD = np.zeros((4, nmag))
    F = np.zeros((4, nmag))         # force on the guideway, per stage
    Fold = np.zeros((4, nmag))
    # ---- slots and shape rows per magnet (ROW[0:3]: step start, midpoint, end)
    SL = np.full(nmag, -1, dtype=np.int64)
    RMID = np.zeros(nmag, dtype=np.int64)
    ROW = np.zeros((3, nmag), dtype=np.int64)
    use_table = sh.use
    moff = sh.moff
    two_n = sh.two_n
    h_mid0 = sh.h0 + 1
    if use_table:
        TAB = sh.phi
        DTAB = sh.dphi
    else:
        TAB = np.zeros((3 * nmag, nm))
        DTAB = np.zeros((3 * nmag, nm))
    n_rows = TAB.shape[0]
    xs = np.zeros(3)
    vs = np.zeros(3)
    # ---- rigid contact (INTERFACE_RIGID): the constraint's work arrays; the contact masses
    #      (params[:, 0], kg) and the sine modes' curvature factors (lam / L)^2
    rigid = itf_kind == INTERFACE_RIGID
    nr = nmag if rigid else 0
    RA = np.zeros((nr, nr))
    RR = np.zeros(nr)
    RBC = np.zeros(nr)
    RF = np.zeros(nr)
    rmc = np.zeros(nr)
    rcurv = np.zeros(nm if rigid else 0)
    if rigid:
        for m in range(nmag):
            rmc[m] = itf_par[m, 0]
        if not per_slot:  # the series' sine modes (per slot: _rigid_curv_viaduct's rows)
            for n in range(nm):
                rcurv[n] = (gw.lam[n] / gw.span) ** 2
    racc = mo.accel if mo.kind != 0 else 0.0
    n_itf = 0 if rigid else nmag  # the rigid contact replaces the per-magnet interface loop
    # on a viaduct as built (per_slot; maglevsim.runs.contact) the curvatures come per row
    # (_rigid_curv_viaduct) and 1/(m L) per slot
    RDD = np.zeros((3 * nmag if rigid and per_slot else 0, nm))
    # _rigid_stage's work arrays, the contact masses and the series' curvatures
    rwk = (RA, RR, RBC, RF, RDD, np.zeros((nr, nr)), np.zeros(nr), rmc, rcurv)
    fscale = 0.0
    for m in range(nmag):
        fscale = max(fscale, abs(fstat[m]))
    if fscale == 0.0:
        fscale = 1.0
    done = n_steps
    for i in range(n_steps):
        # ---- positions and speeds at the step start, midpoint, end (extension point 4)
        for p in range(3):
            xs[p] = front_position(mo.kind, mo.x0, mo.v0, mo.accel, dt, i, 0.5 * p)
            vs[p] = front_speed(mo.kind, mo.v0, mo.accel, dt, i, 0.5 * p)
        # ---- slots and shapes; the unit is decided at the midpoint
        if per_slot:
            _shapes_viaduct(xs, offs, gw.bounds, ns, gw.s_span, gw.s_kind, gw.s_lam, gw.s_amp,
                            gw.s_slam, SL, ROW, TAB, DTAB, gw.s_tn, gw.s_tx, gw.s_tc)
            if rigid:  # the constraint's curvatures phi'' per row (INTERFACE_RIGID)
                _rigid_curv_viaduct(xs, offs, gw.bounds, ns, gw.s_span, gw.s_kind, gw.s_lam,
                                    gw.s_amp, gw.s_slam, SL, ROW, RDD)
        elif use_table:
            # rows of the half-step table, tracked incrementally (no division per step)
            for m in range(nmag):
                hm = h_mid0 - moff[m] + 2 * i
                if hm < 0:
                    SL[m] = -1
                    ROW[0, m] = 0
                    ROW[1, m] = 0
                    ROW[2, m] = 0
                    continue
                if i == 0 or SL[m] < 0:
                    unit = hm // two_n
                    sl = unit % ns
                    rr = hm - unit * two_n
                else:
                    rr = RMID[m] + 2
                    sl = SL[m]
                    while rr >= two_n:
                        rr -= two_n
                        sl += 1
                        if sl == ns:
                            sl = 0
                SL[m] = sl
                RMID[m] = rr
                ka = rr - 1
                if ka < 0:
                    ka += n_rows
                ROW[0, m] = ka
                ROW[1, m] = rr
                ROW[2, m] = rr + 1
        else:
            _shapes_direct(xs, offs, gw.unit_len, ns, gw.span, gw.kind, gw.lam, gw.amp,
                           gw.slam, SL, ROW, TAB, DTAB, gw.s_tn, gw.s_tx, gw.s_tc)
        # ---- record the step start (and the probes: extension point 5)
        for r in range(nv):
            hy[i, r] = x[r]
            hyd[i, r] = x[oyd + r]
        for j in range(ne):
            he[i, j] = x[oe + j]
        for s in range(ns):
            for n in range(nm):
                hq[i, s, n] = x[oq + s * nm + n]
                hqd[i, s, n] = x[oqd + s * nm + n]
            for j in range(n_pr):
                w = 0.0
                dw = 0.0
                ddw = 0.0
                for n in range(nm):
                    qv = x[oq + s * nm + n]
                    w = w + qv * pr_phi[j, n]
                    dw = dw + qv * pr_dphi[j, n]
                    ddw = ddw + qv * pr_ddphi[j, n]
                hpr[i, s, j, 0] = w
                hpr[i, s, j, 1] = dw
                hpr[i, s, j, 2] = ddw
        # ---- a partitioned step's first pass sees the guideway frozen at the step start
        if partitioned:
            for k in range(4):
                for j in range(oq, N):
                    S[k, j] = x[j]
        passes = 0
        while True:
            passes += 1
            # monolithic: one pass, both subsystems at every stage; partitioned: the vehicle's
            # four stages (with the guideway stages of the previous pass), then the guideway's
            for half_pass in range(2 if partitioned else 1):
                do_veh = not partitioned or half_pass == 0
                do_gw = not partitioned or half_pass == 1
                lo = 0 if do_veh else oq
                hi = N if do_gw else oq
                for k in range(4):
                    c = 0.0 if k == 0 else (half if k < 3 else dt)
                    p = (k + 1) // 2
                    cv = vs[p] if convective else 0.0
                    # -- stage values: x + c (derivative of the previous stage)
                    if k == 0:
                        for j in range(lo, hi):
                            S[0, j] = x[j]
                    else:
                        for j in range(lo, hi):
                            S[k, j] = x[j] + c * D[k - 1, j]
                    if rigid:  # the contact DOFs follow the guideway (INTERFACE_RIGID)
                        _rigid_pre(k, p, i, S, x, hy, hyd, SL, ROW, TAB, DTAB, oq, oyd, nm, ng,
                                   mag_dof, vs[p])
                    # -- vehicle: y'' = A_y y + A_v y' + g (+ interface terms below)
                    if do_veh:
                        for r in range(nv):
                            D[k, r] = S[k, oyd + r]
                            acc = grav[r]
                            for j in range(ay_ptr[r], ay_ptr[r + 1]):
                                acc = acc + ay_val[j] * S[k, ay_idx[j]]
                            for j in range(av_ptr[r], av_ptr[r + 1]):
                                acc = acc + av_val[j] * S[k, oyd + av_idx[j]]
                            D[k, oyd + r] = acc
                        for j in range(ne):
                            D[k, oe + j] = 0.0
                    # -- guideway: q'' = -2 zeta w q' - w^2 q (+ modal loads below)
                    if do_gw and per_slot:
                        for s in range(ns):
                            for n in range(nm):
                                jq = oq + s * nm + n
                                D[k, jq] = S[k, oqd - oq + jq]
                                D[k, oqd - oq + jq] = (s_nc2[s, n] * S[k, oqd - oq + jq]
                                                       - s_w2[s, n] * S[k, jq])
                    elif do_gw:
                        for s in range(ns):
                            for n in range(nm):
                                jq = oq + s * nm + n
                                D[k, jq] = S[k, oqd - oq + jq]
                                D[k, oqd - oq + jq] = (nc2[n] * S[k, oqd - oq + jq]
                                                       - w2[n] * S[k, jq])
                    # -- interface: u = sum q phi + r(x), u' = sum q' phi + v (sum q phi' + r')
                    for m in range(nmag):
                        sl = SL[m]
                        if sl < 0:
                            u = 0.0
                            ud = 0.0
                        else:
                            rr = ROW[p, m]
                            jq = oq + sl * nm
                            au = 0.0
                            aud = 0.0
                            aux = 0.0
                            for n in range(nm):
                                ph = TAB[rr, n]
                                qv = S[k, jq + n]
                                au = au + qv * ph
                                aud = aud + S[k, jq + ng + n] * ph
                                aux = aux + qv * DTAB[rr, n]
                            u = au
                            ud = aud + cv * aux
                        if in_kind != 0:  # extension point 3
                            ri, dri = input_at(in_kind, in_x0, in_dx, in_r, in_dr,
                                               xs[p] - offs[m])
                            u = u + ri
                            ud = ud + vs[p] * dri
                        U[k, m] = u
                        UD[k, m] = ud
                    # -- interface terms of every magnet, in magnet order (extension points
                    #    2 and 1); linear default: F = kp (y - u) + cp (y' - u'), the magnet's
                    #    share -kp y - cp y' being in A_y, A_v
                    if rigid:
                        _rigid_stage(k, p, S, D, F, SL, ROW, TAB, DTAB, oq, oyd, nm, ng,
                                     mag_dof, inv_ml, per_slot, s_inv_ml, vs[p], racc, rwk)
                    for m in range(n_itf):
                        d = mag_dof[m]
                        yv = S[k, d]
                        ydv = S[k, oyd + d]
                        u = U[k, m]
                        ud = UD[k, m]
                        if itf_kind == 0:
                            f = kp[m] * (yv - u) + cp[m] * (ydv - ud)
                            a = kpm[m] * u + cpm[m] * ud
                        else:
                            f, a = interface_force(itf_kind, itf_par, m, kp[m], cp[m], kpm[m],
                                                   cpm[m], minv[m], yv, ydv, u, ud, S, k,
                                                   oe + m * ne_m)
                        if do_veh:
                            D[k, oyd + d] = D[k, oyd + d] + a
                            if ne_m > 0:
                                extra_rhs(ex_kind, ex_par, m, yv, ydv, u, ud, S, k,
                                          oe + m * ne_m, D)
                        if do_gw:
                            if not sees:
                                f = fstat[m]
                            F[k, m] = f
                            sl = SL[m]
                            if sl >= 0:
                                t = f * (s_inv_ml[sl] if per_slot else inv_ml)
                                rr = ROW[p, m]
                                jq = oqd + sl * nm
                                for n in range(nm):
                                    D[k, jq + n] = D[k, jq + n] + t * TAB[rr, n]
            if not iterate or passes >= ctl.max_iter:
                break
            err = 0.0
            for k in range(4):
                for m in range(nmag):
                    err = max(err, abs(F[k, m] - Fold[k, m]))
                    Fold[k, m] = F[k, m]
            if passes > 1 and err <= ctl.iter_tol * fscale:
                break
        for r in range(nv):
            hydd[i, r] = D[0, oyd + r]
        for m in range(nmag):
            hf[i, m] = F[0, m]
            hu[i, m] = U[0, m]
        hpass[i] = passes
        # ---- combine the stages: x += dt/6 (D1 + 2 D2 + 2 D3 + D4)
        for j in range(N):
            x[j] = x[j] + w6 * (D[0, j] + 2.0 * D[1, j] + 2.0 * D[2, j] + D[3, j])
        if not (math.isfinite(x[0]) and math.isfinite(x[oyd]) and math.isfinite(x[oq])
                and math.isfinite(x[oqd])):
            done = i + 1
            break
    # ---- the state back to the caller's arrays
    for r in range(nv):
        st.y[r] = x[r]
        st.yd[r] = x[oyd + r]
    for j in range(ne):
        st.e[j] = x[oe + j]
    for s in range(ns):
        for n in range(nm):
            st.q[s, n] = x[oq + s * nm + n]
            st.qd[s, n] = x[oqd + s * nm + n]
    return done
