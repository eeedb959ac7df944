"""The record at a support instant on the span a magnet is **leaving** (the left-hand limit).

The compiled cores (:mod:`.rk4`, :mod:`.vector`) record at every step start the values of RK4's
stage 1, and the unit a magnet is on is decided at the step's midpoint. At a step start where a
magnet is exactly on a support (a unit boundary) its recorded guideway input ``u``, interface
force ``F`` and acceleration ``y''`` are therefore those of the span it **enters** (the
right-hand limit). At a pinned support ``u = 0`` on either side, but the slope ``w'`` (so the
convective part ``v w'`` of ``u'``, a damper's force and the magnet's acceleration) jumps.
Peer codes record the left-hand limit, the span the magnet is leaving.

:func:`record_leaving` rewrites, after a kernel call, only those samples of a
:class:`~.model.History`: for every magnet exactly on a support at a step start it evaluates
the stage-1 interface of the kernel (the same formulas and order of operations as
:func:`.rk4.advance`) from the recorded state with the shapes of the **leaving** unit at its end
(``xi = L_u``):

* ``u = sum_n q_n phi_n(L_u) + r(x)``, ``u' = sum_n q_n' phi_n(L_u) + v (sum_n q_n
  phi_n'(L_u) + r'(x))`` (the ``v`` term with the convective term only);
* ``F`` and the magnet's acceleration from the interface (linear default: ``F = k_p (y - u) +
  c_p (y' - u')``, ``y'' = (A_y y + A_v y' + g)_d + (k_p u + c_p u') / m_p``; other kinds by
  :func:`.hooks.interface_force`); ``F`` is the static load when the scheme's guideway does not
  see the vehicle.

A magnet entering the first unit from the rigid approach records the rigid side (``u = u' =
0`` but for the irregularity ``r``); one leaving the last unit of a viaduct onto the rigid exit
records that unit's end. Nothing else changes: the states (y, y', q, q', extra states) and the
other samples are the kernel's bits, and so are the car bodies' accelerations (they do not
depend on ``u``). The support instants are found from the alignment without scanning the steps:
the half-step table's row index (``ShapeTable``), or the positions of the unit boundaries in the
call (shapes evaluated in place, or a viaduct as built); a step start is on a support when it
lies within ``1e-9`` of a step's travel of it (the drivers put the crossings on step
boundaries to round-off, with the same tolerance: :mod:`.single_pass`).

The leaving unit's state at the instant is the recorded ``q, q'`` of its slot, except at the
first step of a call, where the driver may have released the unit (its slot zeroed, perhaps
reloaded) just before: the driver then passes the state of every slot at that instant as it
was before the release (``q0``, ``qd0``) and, for a viaduct, the slots' modal data then
(``gw0``). The rigid contact (``INTERFACE_RIGID``) is not rewritten: its contact DOF *is* the
guideway's state (``maglevsim.model.contact`` records its own leaving instant).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (cache keyed on all kernel sources: before any @njit)
from .hooks import (
    front_position,
    front_speed,
    input_at,
    interface_force,
    shape_eval,
    table_eval,
)
from .model import INTERFACE_RIGID, GuidewayModel, History, Model

__all__ = ["record_leaving", "advance", "apply", "snapshot", "ON_SUPPORT_TOL"]

#: a step start lies on a support within this fraction of a step's travel (single_pass's)
ON_SUPPORT_TOL = 1e-9


@njit(cache=True)
def record_leaving(model, n, h, q0, qd0, gw0):
    """Rewrite the samples of ``h`` (its first ``n`` steps) where a magnet is exactly on a
    support, on the span it is leaving (module docstring). ``q0, qd0`` (n_slots, n_modes):
    every slot's state at the first step as the driver held it before any release there;
    ``gw0``: the slots' modal data then (a viaduct as built; else ``model.guideway``).
    Returns the number of samples rewritten.

    Two passes: the support instants (step i, magnet m, the unit left or -1 for the rigid
    approach, its local position and the table row of its end), then their records."""
    veh = model.vehicle
    gw = model.guideway
    sh = model.shapes
    mo = model.motion
    ctl = model.controls
    inp = model.input
    offs = veh.offs
    nmag = offs.size
    ns = h.q.shape[1]
    nm = h.q.shape[2]
    if model.interface.kind == INTERFACE_RIGID or n <= 0:
        return 0
    dt = ctl.dt
    table = sh.use and not gw.per_slot
    # ---- pass 1: the instants
    cap = 16
    EI = np.empty(cap, dtype=np.int64)
    EM = np.empty(cap, dtype=np.int64)
    EU = np.empty(cap, dtype=np.int64)
    EX = np.empty(cap)
    ne = 0
    last_b = gw.bounds.size - 1
    two_n = sh.two_n
    for m in range(nmag):
        s0 = 0
        tol = 0.0
        if table:
            # step i starts at half step h0 - moff + 2 i of the magnet's travel: on a support
            # when that is a multiple of two_n (row 0 of the unit entered)
            s0 = sh.h0 - sh.moff[m]
            if two_n % 2 == 0:
                if s0 % 2 != 0:
                    continue  # the magnet's step starts are half a step off the supports
                per = two_n // 2
                r = s0 % two_n
                i = 0 if r == 0 else (two_n - r) // 2
            else:  # (an odd unit length in half steps: not the drivers' grids)
                per = two_n
                i = 0
                while i < min(n, two_n) and (s0 + 2 * i) % two_n != 0:
                    i += 1
            j0 = 0
            j1 = 0
        else:
            per = 1
            i = n
            # the unit boundaries the magnet's step starts reach in this call
            xa = front_position(mo.kind, mo.x0, mo.v0, mo.accel, dt, 0, 0.0) - offs[m]
            xb = front_position(mo.kind, mo.x0, mo.v0, mo.accel, dt, n - 1, 0.0) - offs[m]
            tol = ON_SUPPORT_TOL * abs(front_position(mo.kind, mo.x0, mo.v0, mo.accel, dt, 0,
                                                      1.0) - mo.x0)
            if gw.per_slot:
                j0 = 0
                while j0 <= last_b and gw.bounds[j0] < xa - tol:
                    j0 += 1
                j1 = j0
                while j1 <= last_b and gw.bounds[j1] <= xb + tol:
                    j1 += 1
            else:
                j0 = max(0, int(math.ceil((xa - tol) / gw.unit_len)))
                j1 = int(math.floor((xb + tol) / gw.unit_len)) + 1
        while i < n:  # the table's instants
            hs = s0 + 2 * i
            if hs >= 0:
                if ne == EI.size:
                    EI, EM, EU, EX = _grow(EI, EM, EU, EX)
                EI[ne] = i
                EM[ne] = m
                EU[ne] = hs // two_n - 1  # the unit left; -1: the rigid approach
                EX[ne] = 0.0
                ne += 1
            i += per
        for j in range(j0, j1):  # the positions' instants
            xj = gw.bounds[j] if gw.per_slot else j * gw.unit_len
            # the step whose start is nearest (x0 + v0 t + a t^2 / 2 inverted), and its
            # neighbours
            dd = xj + offs[m] - mo.x0
            if mo.kind == 0 or mo.accel == 0.0:
                tt = dd / mo.v0
            else:
                tt = 2.0 * dd / (mo.v0 + math.sqrt(max(mo.v0 * mo.v0 + 2.0 * mo.accel * dd,
                                                       0.0)))
            ic = int(math.floor(tt / dt + 0.5))
            for k in range(max(0, ic - 1), min(n, ic + 2)):
                xs0 = front_position(mo.kind, mo.x0, mo.v0, mo.accel, dt, k, 0.0) - offs[m]
                if abs(xs0 - xj) > tol:
                    continue
                xmid = front_position(mo.kind, mo.x0, mo.v0, mo.accel, dt, k, 0.5) - offs[m]
                if gw.per_slot:  # the unit the kernel took (bounds), or the rigid exit
                    ent = last_b
                    if xmid < gw.bounds[0]:
                        ent = -1
                    elif xmid < gw.bounds[last_b]:
                        ent = 0
                        while gw.bounds[ent + 1] <= xmid:
                            ent += 1
                    xi = xs0 - gw.bounds[j - 1] if j >= 1 else 0.0
                else:
                    ent = int(math.floor(xmid / gw.unit_len)) if xmid >= 0.0 else -1
                    xi = xs0 - (j - 1) * gw.unit_len
                if ent == j:
                    if ne == EI.size:
                        EI, EM, EU, EX = _grow(EI, EM, EU, EX)
                    EI[ne] = k
                    EM[ne] = m
                    EU[ne] = j - 1
                    EX[ne] = xi
                    ne += 1
                break
    # ---- pass 2: the stage-1 interface of each on the unit left (the kernel's formulas)
    PH = np.zeros((1, nm))
    DPH = np.zeros((1, nm))
    for e in range(ne):
        i = EI[e]
        m = EM[e]
        unit = EU[e]
        d = veh.mag_dof[m]
        x0 = front_position(mo.kind, mo.x0, mo.v0, mo.accel, dt, i, 0.0)
        v = front_speed(mo.kind, mo.v0, mo.accel, dt, i, 0.0)
        cv = v if ctl.convective else 0.0
        u = 0.0
        ud = 0.0
        if unit >= 0:
            sl = unit % ns
            g = gw0 if i == 0 else gw
            if table:
                TAB = sh.phi
                DTAB = sh.dphi
                rr = sh.two_n  # xi = L_u
            else:
                if g.per_slot:
                    span, kd, lam, amp, slam = (g.s_span[sl], g.s_kind[sl], g.s_lam[sl],
                                                g.s_amp[sl], g.s_slam[sl])
                else:
                    span, kd, lam, amp, slam = g.span, g.kind, g.lam, g.amp, g.slam
                shape_eval(EX[e], span, kd, lam, amp, slam, PH, DPH, 0)
                # user modal data: the spline, as the kernel's shapes (rk4._shapes_*)
                if g.per_slot and g.s_tn.size > 0 and g.s_tn[sl] > 0:
                    table_eval(EX[e], g.s_tn[sl], g.s_tx[sl], g.s_tc[sl], kd, PH, DPH, 0)
                elif not g.per_slot and g.s_tn.size > 0:
                    table_eval(EX[e], g.s_tn[0], g.s_tx[0], g.s_tc[0], kd, PH, DPH, 0)
                TAB = PH
                DTAB = DPH
                rr = 0
            au = 0.0
            aud = 0.0
            aux = 0.0
            for nn in range(nm):
                ph = TAB[rr, nn]
                qv = q0[sl, nn] if i == 0 else h.q[i, sl, nn]
                qdv = qd0[sl, nn] if i == 0 else h.qd[i, sl, nn]
                au = au + qv * ph
                aud = aud + qdv * ph
                aux = aux + qv * DTAB[rr, nn]
            u = au
            ud = aud + cv * aux
        if inp.kind != 0:
            ri, dri = input_at(inp.kind, inp.x0, inp.dx, inp.r, inp.dr, x0 - offs[m])
            u = u + ri
            ud = ud + v * dri
        yv = h.y[i, d]
        ydv = h.yd[i, d]
        kind = model.interface.kind
        if kind == 0:
            f = veh.kp[m] * (yv - u) + veh.cp[m] * (ydv - ud)
            a = veh.kpm[m] * u + veh.cpm[m] * ud
        else:
            f, a = interface_force(kind, model.interface.params, m, veh.kp[m], veh.cp[m],
                                   veh.kpm[m], veh.cpm[m], veh.minv[m], yv, ydv, u, ud, h.e, i,
                                   m * model.extra.per_magnet)
        if not ctl.guideway_sees_vehicle:
            f = veh.fstat[m]
        acc = veh.grav[d]
        for j in range(veh.ay_ptr[d], veh.ay_ptr[d + 1]):
            acc = acc + veh.ay_val[j] * h.y[i, veh.ay_idx[j]]
        for j in range(veh.av_ptr[d], veh.av_ptr[d + 1]):
            acc = acc + veh.av_val[j] * h.yd[i, veh.av_idx[j]]
        h.ydd[i, d] = acc + a
        h.force[i, m] = f
        h.u[i, m] = u
    return ne


@njit(cache=True)
def _grow(EI, EM, EU, EX):
    """The event arrays, twice as long."""
    k = EI.size
    a = np.empty(2 * k, dtype=np.int64)
    b = np.empty(2 * k, dtype=np.int64)
    c = np.empty(2 * k, dtype=np.int64)
    x = np.empty(2 * k)
    a[:k] = EI
    b[:k] = EM
    c[:k] = EU
    x[:k] = EX
    return a, b, c, x


def advance(kernel, model: Model, n_steps: int, st, h: History,
            q0: np.ndarray | None = None, qd0: np.ndarray | None = None,
            gw0: GuidewayModel | None = None) -> int:
    """Run ``kernel`` (:func:`.rk4.advance` or :func:`.vector.advance_model`, as
    ``steady.select_kernel`` picks it), then record the support instants of the steps done on
    the leaving span (:func:`apply`).

    ``q0, qd0`` (n_slots, n_modes): every slot's state at the call's start as the driver held
    it before any release there (default: the state the kernel started from); ``gw0``: the
    slots' modal data then (default: the model's).

    The record is a second compiled call rather than a wrapper around the kernel in one: a
    compiled wrapper would save its dispatch (~20 us per call, measured) but re-optimises the
    linked kernel when it is first compiled (+12 s of CPU on a cold cache, measured: 43 s
    instead of 31 s for the default run)."""
    done = int(kernel(model, n_steps, st, h))
    apply(model, done, h, q0, qd0, gw0)
    return done


def apply(model: Model, n: int, h: History, q0: np.ndarray | None = None,
          qd0: np.ndarray | None = None, gw0: GuidewayModel | None = None) -> int:
    """:func:`record_leaving` after a kernel call that filled ``n`` steps of ``h`` (``q0``,
    ``qd0`` default: its first recorded step, the state the call started from; ``gw0``: the
    model's guideway). Returns the number of samples rewritten."""
    if n <= 0:
        return 0
    q0 = h.q[0] if q0 is None else np.ascontiguousarray(q0, dtype=np.float64)
    qd0 = h.qd[0] if qd0 is None else np.ascontiguousarray(qd0, dtype=np.float64)
    return int(record_leaving(model, int(n), h, q0, qd0, model.guideway if gw0 is None else gw0))


def snapshot(gm: GuidewayModel) -> GuidewayModel:
    """A copy of a per-slot ``gm``'s slot data (``load_slot`` writes them in place), for the
    first step of a call whose start reloads a slot; ``gm`` itself for identical units."""
    if not gm.per_slot:
        return gm
    return gm._replace(**{k: getattr(gm, k).copy() for k in (
        "s_span", "s_inv_ml", "s_kind", "s_lam", "s_amp", "s_slam", "s_w2", "s_nc2", "s_tn",
        "s_tx", "s_tc")})
