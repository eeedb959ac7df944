"""The kernel's extension points: small numba functions inlined into :mod:`.rk4`.

Each takes its container from :mod:`.model` and dispatches on its ``kind``; ``kind = 0`` is
the no-op default (the passive Cai-Chen model, unchanged bit for bit). A new model adds a kind
code in :mod:`.model`, a branch here and a test; the RK4 core does not change. What each hook
must return, in which units, is written in ``docs/architecture.md`` ("The kernel contract").
"""

from __future__ import annotations

import math

from numba import njit

from . import _cache  # noqa: F401  (cache keyed on all kernel sources: before any @njit)

__all__ = ["front_position", "front_speed", "input_at", "interface_force", "extra_rhs",
           "shape_eval", "table_eval", "ems_law", "ems_outputs"]


# ------------------------------------------------------------------ 4: motion x(t)
# Hooks take their container's fields (unpacked once per kernel call: reading an array from a
# named tuple inside the step loop would cost a reference count each time).
@njit(cache=True, inline="always")
def front_position(kind, x0, v0, accel, dt, i, frac):
    """Front magnet's position (m) at ``t = dt (i + frac)`` of the call (:class:`.Motion`)."""
    if kind == 0:
        return x0 + v0 * dt * (i + frac)
    t = dt * (i + frac)
    return x0 + v0 * t + 0.5 * accel * t * t


@njit(cache=True, inline="always")
def front_speed(kind, v0, accel, dt, i, frac):
    """Speed (m/s) at ``t = dt (i + frac)`` of the call (:class:`.Motion`)."""
    if kind == 0:
        return v0
    return v0 + accel * (dt * (i + frac))


# ------------------------------------------------------------------ 3: guideway input r(x)
@njit(cache=True, inline="always")
def input_at(kind, x0, dx, r, dr, x):
    """``(r, r')`` (m, 1) of the guideway input (:class:`.GuidewayInput`) at ``x`` (m); zero
    outside the sampled range."""
    if kind == 0:
        return 0.0, 0.0
    s = (x - x0) / dx
    j = int(math.floor(s))
    if j < 0 or j >= r.size - 1:
        return 0.0, 0.0
    w = s - j
    return (1.0 - w) * r[j] + w * r[j + 1], (1.0 - w) * dr[j] + w * dr[j + 1]


# ------------------------------------------------------------------ 2: interface force
@njit(cache=True, inline="always")
def interface_force(kind, params, m, kp, cp, kpm, cpm, minv, yv, ydv, u, ud, S, k, eo):
    """Force of magnet ``m`` on the guideway (N, upward positive) and the acceleration it
    adds to the magnet's DOF (m/s^2) (:class:`.Interface`).

    ``kp, cp, kpm, cpm, minv``: the magnet's primary constants (N/m, N s/m, 1/s^2, 1/s, 1/kg);
    ``yv, ydv``: its displacement and velocity; ``u, ud``: the guideway input under it
    (deflection plus r, and their total time derivative); ``S[k, eo:]``: its extra states at
    stage ``k`` (``S``: the stage values of the flat state).
    Linear default: ``F = k_p (y - u) + c_p (y' - u')``; its vehicle part ``-k_p y - c_p y'`` is
    in the vehicle matrices, so the magnet gets ``(k_p u + c_p u') / m_p`` here.
    """
    if kind == 0:
        return kp * (yv - u) + cp * (ydv - ud), kpm * u + cpm * ud
    if kind == 2:  # EMS magnet (ems/magnet.py Eqs. G1, M1): params[m] = C_e, delta_ref
        gap = max(params[m, 1] + u - yv, 1e-6 * params[m, 2])  # floor: see ems_law
        cur = S[k, eo]
        fm = params[m, 0] * (cur / gap) * (cur / gap)
        return -fm, fm * minv
    f = kp * (yv - u) + cp * (ydv - ud)
    return f, -f * minv


# ------------------------------------------------------------------ 1: extra vehicle states
@njit(cache=True, inline="always")
def extra_rhs(kind, params, m, yv, ydv, u, ud, S, k, eo, D):
    """Derivatives of magnet ``m``'s extra states ``S[k, eo : eo + per_magnet]`` at stage ``k``
    into ``D[k, eo:]``
    (:class:`.ExtraStates`).

    Gap integral: ``d/dt e = (y - u) - params[m, 0]``, the deviation of the gap from its
    static value (m; e in m s), the state a controller's integral term needs.
    """
    if kind == 1:
        D[k, eo] = (yv - u) - params[m, 0]
    elif kind == 2:
        # EMS coil and controller (ems/magnet.py Eqs. M2, C1-C4); states: current i (A),
        # gap-error integral (m s), filtered rate (m/s), electrical input energy (J),
        # resistive loss (J), time at the current limit (s), time at the voltage limit (s)
        gap = max(params[m, 1] + u - yv, 1e-6 * params[m, 2])  # floor: see ems_law
        rate = ud - ydv
        cur = S[k, eo]
        volt, dz, drf, isat, usat = ems_law(params, m, gap, rate, ydv, cur, S[k, eo + 1],
                                            S[k, eo + 2])
        ce = params[m, 0]
        D[k, eo] = (volt - params[m, 4] * cur + 2.0 * ce * cur / (gap * gap) * rate) \
            * gap / (2.0 * ce)
        D[k, eo + 1] = dz
        D[k, eo + 2] = drf
        D[k, eo + 3] = volt * cur
        D[k, eo + 4] = params[m, 4] * cur * cur
        D[k, eo + 5] = isat
        D[k, eo + 6] = usat


#: columns of an EMS magnet's parameter row (``ems.control.EMS_PARAMS`` names them)
_CE, _GREF, _D0, _I0, _R, _IMAX, _UMAX, _LAW, _KP, _KD, _RSEL, _KI_LOOP, _KI, _TF, _TC, _AW = (
    range(16))


@njit(cache=True, inline="always")
def ems_law(params, m, gap, rate, ydv, cur, z, rf):
    """The gap controller of EMS magnet ``m`` (ems/magnet.py Eqs. C1-C4).

    ``gap`` (m), ``rate = delta'`` (m/s), ``ydv`` the magnet's velocity (m/s), ``cur`` the
    current (A), ``z`` the gap-error integral (m s), ``rf`` the filtered rate (m/s).
    Returns the coil voltage (V, clipped to ``+-voltage_max``), the derivatives of ``z`` and
    ``rf``, and 1.0 / 0.0 flags: current reference at a limit, voltage at a limit.

    The hooks floor the gap at ``1e-6 delta0`` in the force and coil formulas: the run ends
    at ``gap_min`` (an event), so the floor only keeps the arithmetic finite (no division
    by zero) for the few steps of a chunk computed past the event.
    """
    p = params[m]
    err = gap - p[_D0]
    fb = rate if p[_RSEL] == 0.0 else -ydv
    ce = p[_CE]
    imax = p[_IMAX]
    umax = p[_UMAX]
    if p[_LAW] == 0.0:  # "pd": i_ref = i0 + kp e + kd rate; u = R i + k_I (i_ref - i)
        raw = p[_I0] + p[_KP] * err + p[_KD] * fb
        iref = min(max(raw, 0.0), imax)
        volt = p[_R] * cur + p[_KI_LOOP] * (iref - cur)
        dz = 0.0
        drf = 0.0
    else:  # "pid": i_ref = i0 + kp e + ki z + kd rf; current lag T_c by the voltage
        raw = p[_I0] + p[_KP] * err + p[_KI] * z + p[_KD] * rf
        iref = min(max(raw, 0.0), imax)
        volt = (p[_R] * cur - 2.0 * ce * cur / (gap * gap) * rate
                + (2.0 * ce / gap) * (iref - cur) / p[_TC])
        drf = (fb - rf) / p[_TF]
        dz = err
    isat = 1.0 if (raw > imax or raw < 0.0) else 0.0
    usat = 0.0
    if volt > umax:
        volt = umax
        usat = 1.0
    elif volt < -umax:
        volt = -umax
        usat = 1.0
    if p[_LAW] != 0.0 and p[_AW] != 0.0:
        # anti-windup: no integration while the output is held at a limit in the direction
        # the error pushes it (ki > 0: a positive error raises the current and the voltage)
        if (err > 0.0 and (raw > imax or usat * volt > 0.0)) or \
                (err < 0.0 and (raw < 0.0 or usat * volt < 0.0)):
            dz = 0.0
    return volt, dz, drf, isat, usat


@njit(cache=True)
def ems_outputs(params, mag_dof, y, yd, u, ud, e, per_magnet, out):
    """Gap (m), gap rate (m/s), current (A), voltage (V) and force (N) of every EMS magnet at
    every recorded step into ``out`` (n, nmag, 5), with the kernel's own formulas.

    ``y, yd`` (n, nv), ``u, ud`` (n, nmag): the guideway input under each magnet and its rate,
    ``e`` (n, nmag * per_magnet) the extra states.
    """
    for t in range(y.shape[0]):
        for m in range(mag_dof.size):
            d = mag_dof[m]
            gap = params[m, _GREF] + u[t, m] - y[t, d]
            gf = max(gap, 1e-6 * params[m, _D0])
            rate = ud[t, m] - yd[t, d]
            eo = m * per_magnet
            cur = e[t, eo]
            volt, _, _, _, _ = ems_law(params, m, gf, rate, yd[t, d], cur, e[t, eo + 1],
                                       e[t, eo + 2])
            out[t, m, 0] = gap
            out[t, m, 1] = rate
            out[t, m, 2] = cur
            out[t, m, 3] = volt
            out[t, m, 4] = params[m, _CE] * (cur / gf) * (cur / gf)


# ------------------------------------------------------------------ mode shapes
@njit(cache=True, inline="always")
def shape_eval(xi, span, kind, lam, amp, slam, phi, dphi, row):
    """Shapes (1) and slopes (1/m) of all modes at local position ``xi`` (m) of a unit into
    row ``row`` of ``phi`` and ``dphi`` (simply supported sines, or the symmetric modes of the
    two-span unit: ``guideway.py``)."""
    for n in range(lam.size):
        if kind[n] == 0:
            arg = lam[n] * xi / span
            phi[row, n] = amp[n] * math.sin(arg)
            dphi[row, n] = amp[n] * lam[n] / span * math.cos(arg)
        elif kind[n] == 2:  # guideway.KIND_TABLE: user modal data, set by table_eval
            pass
        else:
            if xi > span:
                s = (2.0 * span - xi) / span
                sgn = -1.0
            else:
                s = xi / span
                sgn = 1.0
            la = lam[n]
            den = 1.0 - math.exp(-2.0 * la)
            a = math.exp(la * (s - 1.0))
            b = math.exp(-la * (s + 1.0))
            phi[row, n] = amp[n] * (math.sin(la * s) - slam[n] * (a - b) / den)
            dphi[row, n] = sgn * amp[n] * la / span * (math.cos(la * s) - slam[n] * (a + b) / den)


@njit(cache=True, inline="always")
def table_eval(xi, nk, tx, tc, kind, phi, dphi, row):
    """Shapes (1) and slopes (1/m) of the tabulated modes (``kind == 2``,
    ``guideway.KIND_TABLE``: user modal data) at local position ``xi`` (m) into row ``row`` of
    ``phi`` and ``dphi``; the other modes are left as :func:`shape_eval` set them.

    The shapes are the natural cubic splines of :mod:`maglevsim.model.modal_data`, given by their
    ``nk`` knots ``tx`` (m) and coefficients ``tc`` (4, >= nk - 1, n_modes)
    (:meth:`maglevsim.model.modal_data.ModalGuideway.spline_coefficients`): on the piece
    ``tx[k] <= xi < tx[k + 1]`` (found by bisection; before the first knot or after the last
    the end piece is continued, as scipy's spline does), ``d = xi - tx[k]``,
    ``phi = ((c0 d + c1) d + c2) d + c3`` and ``phi' = (3 c0 d + 2 c1) d + c2``."""
    lo = 0
    hi = nk - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if tx[mid] <= xi:
            lo = mid
        else:
            hi = mid
    d = xi - tx[lo]
    for n in range(kind.size):
        if kind[n] == 2:
            c0 = tc[0, lo, n]
            c1 = tc[1, lo, n]
            c2 = tc[2, lo, n]
            phi[row, n] = ((c0 * d + c1) * d + c2) * d + tc[3, lo, n]
            dphi[row, n] = (3.0 * c0 * d + 2.0 * c1) * d + c2
